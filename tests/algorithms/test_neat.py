"""NEAT: each operator on hand-built genomes, the configuration, determinism and checkpoints."""

from __future__ import annotations

import io
import json
from dataclasses import replace

import numpy as np
import pytest

from conevo.algorithms.neat import NEAT
from conevo.algorithms.neat_config import NEATConfig
from conevo.algorithms.neat_genome import (
    Innovations,
    UniformBuffer,
    add_link,
    add_node,
    add_sensor,
    align,
    breed,
    compatibility,
    make_genome,
    open_links,
    pack,
    reenable,
    split_candidate,
    toggle_enable,
)
from conevo.algorithms.neat_phenotype import PhenotypeCache
from conevo.algorithms.neat_reproduction import offspring_counts, survivors
from conevo.algorithms.neat_species import eligible_species, speciate, steer_threshold
from conevo.networks import GraphNets


def bred(parents, mom, dad, better=0, average=False, perturb=False, severe=False,
         keep_disabled=0.75, picked_enabled=False, gene_prob=0.0, replace_prob=0.0,
         noise="uniform", power=2.5, cap=None, clip=None, scheme="gene", rng=None):
    """The one child of :func:`breed` (the production path, one compiled call per generation)
    bred from ``parents[mom]`` and ``parents[dad]`` (``dad`` None: a copy of ``mom``)."""
    packed = pack(list(parents))
    n = parents[mom].size + (parents[dad].size if dad is not None else 0)
    arrays = breed(packed["innov"], packed["src"], packed["dst"], packed["weight"],
                   packed["enabled"], packed["start"], np.array([mom]),
                   np.array([-1 if dad is None else dad]), np.array([better]),
                   np.array([average]), np.array([perturb]), np.array([severe]),
                   keep_disabled, picked_enabled, gene_prob, replace_prob, noise == "cauchy",
                   power, np.inf if cap is None else cap, np.inf if clip is None else clip,
                   scheme == "cpp", rng.random(5 * n))
    first = parents[mom]
    return make_genome(first.num_inputs, first.num_outputs, *arrays[:5])


def crossover(a, b, fitness_a, fitness_b, average, keep_disabled, picked_enabled, rng):
    """The crossover of ``a`` and ``b`` as :func:`breed` makes it, weights unmutated."""
    better = 1 if fitness_a > fitness_b else (-1 if fitness_b > fitness_a else 0)
    return bred((a, b), 0, 1, better, average, keep_disabled=keep_disabled,
                picked_enabled=picked_enabled, rng=rng)


def mutate_weights(g, gene_prob, replace_prob, noise, power, noise_cap, clip, rng,
                   scheme="gene"):
    """``g``'s weights mutated as :func:`breed` mutates a child copied from one parent."""
    severe = scheme == "cpp" and rng.random() < 0.5
    return bred((g,), 0, None, perturb=True, severe=severe, gene_prob=gene_prob,
                replace_prob=replace_prob, noise=noise, power=power, cap=noise_cap, clip=clip,
                scheme=scheme, rng=rng)

# 2 sensors (0, 1), bias 2, output 3; hidden ids from 4.
P, O = 2, 1


def genome(genes, num_inputs=P, num_outputs=O):
    """A genome from ``(innov, src, dst, weight, enabled)`` tuples."""
    innov, src, dst, w, on = zip(*genes, strict=True)
    return make_genome(num_inputs, num_outputs, innov, src, dst, w, on)


def hidden_nodes(g) -> int:
    """Hidden nodes of a genome's network: those an enabled link touches."""
    ends = np.concatenate([g.src[g.enabled], g.dst[g.enabled]])
    return int(np.unique(ends[ends >= g.first_hidden]).shape[0])


def xor_fitness(strategy: NEAT) -> np.ndarray:
    from conevo.benchmarks.xor import evaluate_nets

    return evaluate_nets(strategy.ask().nets)[0]


# --- configuration -----------------------------------------------------------------------------

def test_presets_carry_their_sources_values():
    paper = NEATConfig.paper()
    assert (paper.num_inputs, paper.num_outputs, paper.pop_size) == (22, 3, 600)
    assert (paper.excess_coeff, paper.disjoint_coeff, paper.weight_coeff) == (2.0, 2.0, 1.0)
    assert (paper.compatibility_threshold, paper.target_species, paper.threshold_step) == \
        (6.0, 10, 0.3)
    assert (paper.add_node_prob, paper.add_sensor_prob, paper.add_link_prob) == (0.2, 0.2, 0.2)
    assert (paper.initial_sensors, paper.weight_noise, paper.weight_clip) == (3, "cauchy", 1.0)
    s = NEATConfig.stanley2002(2, 1)
    assert (s.pop_size, s.excess_coeff, s.weight_coeff, s.compatibility_threshold) == \
        (150, 1.0, 0.4, 3.0)
    assert (s.add_node_prob, s.add_link_prob, s.interspecies_prob) == (0.03, 0.05, 0.001)
    assert s.target_species is None and s.initial_sensors is None and s.structural_exclusive
    assert (s.weight_mutate_prob, s.weight_replace_prob, s.keep_disabled_prob) == (0.8, 0.1, 0.75)
    assert s.picked_enabled and not paper.picked_enabled and s.split_choice == "oldest"
    assert (s.weight_scheme, s.elitism_by, s.toggle_enable_prob) == ("gene", "members", 0.0)
    assert NEATConfig.stanley2002_dpv() == replace(NEATConfig.stanley2002(6, 1),
                                                   weight_mutate_prob=0.9,
                                                   recurrent_link_prob=0.2)
    nv = NEATConfig.stanley2002_dpnv()   # p2nv.ne
    assert (nv.num_inputs, nv.pop_size, nv.weight_coeff, nv.compatibility_threshold) == \
        (3, 1000, 3.0, 4.0)
    assert (nv.weight_power, nv.survival_threshold, nv.add_node_prob, nv.add_link_prob) == \
        (1.8, 0.4, 0.01, 0.3)
    assert (nv.recurrent_link_prob, nv.toggle_enable_prob, nv.reenable_prob) == (0.2, 0.1, 0.05)
    assert (nv.weight_mutate_prob, nv.mutate_only_prob, nv.mate_only_prob) == (0.8, 0.25, 0.2)


@pytest.mark.parametrize("field, value", [
    ("pop_size", 1), ("pop_size", 2.5), ("add_node_prob", 1.5), ("survival_threshold", -0.1),
    ("weight_noise", "gaussian"), ("initial_sensors", 30), ("compatibility_threshold", 0.0),
    ("target_species", 0), ("split_choice", "random"), ("weight_clip", -1.0),
    ("structural_exclusive", 1), ("num_inputs", True), ("toggle_enable_prob", -0.1),
    ("reenable_prob", 2.0), ("weight_scheme", "severe"), ("elitism_by", "size"),
    ("compatibility_threshold", "4"), ("weight_power", "abc"),
])
def test_config_rejects_bad_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        replace(NEATConfig.paper(), **{field: value})


# --- alignment, distance, crossover ----------------------------------------------------------

def test_align_matches_genes_by_innovation_number():
    ia, ib = align(np.array([1, 2, 4, 5]), np.array([1, 3, 4, 6, 7]))
    pairs = list(zip(ia.tolist(), ib.tolist(), strict=True))
    assert pairs == [(0, 0), (1, -1), (-1, 1), (2, 2), (3, -1), (-1, 3), (-1, 4)]


def test_compatibility_counts_excess_disjoint_and_weight_difference():
    a = genome([(0, 0, 3, 0.5, True), (1, 1, 3, -1.0, True), (2, 2, 3, 2.0, True),
                (5, 0, 4, 1.0, True), (6, 4, 3, 1.0, False)])
    b = genome([(0, 0, 3, 1.5, True), (1, 1, 3, -1.0, False), (3, 1, 4, 0.3, True)])
    # matching 0, 1 (W = (1.0 + 0.0) / 2); disjoint: a's 2, b's 3; excess: a's 5, 6
    assert compatibility(a, b, 1.0, 1.0, 0.4) == pytest.approx(2 + 2 + 0.4 * 0.5)
    assert compatibility(a, b, 2.0, 3.0, 1.0) == pytest.approx(4 + 6 + 0.5)
    assert compatibility(a, a, 1.0, 1.0, 1.0) == 0.0


def test_crossover_takes_disjoint_and_excess_genes_from_the_fitter_parent():
    a = genome([(0, 0, 3, 1.0, True), (1, 1, 3, 2.0, True), (4, 0, 4, 3.0, True),
                (5, 4, 3, 4.0, True)])
    b = genome([(0, 0, 3, -1.0, True), (1, 1, 3, -2.0, True), (2, 2, 3, -3.0, True)])
    rng = np.random.default_rng(0)
    for _ in range(20):
        child = crossover(a, b, 2.0, 1.0, False, 0.75, False, rng)
        assert child.innov.tolist() == [0, 1, 4, 5]
        assert set(child.weight[:2].tolist()) <= {1.0, 2.0, -1.0, -2.0}
        assert child.weight[2:].tolist() == [3.0, 4.0]
        child = crossover(a, b, 1.0, 2.0, False, 0.75, False, rng)
        assert child.innov.tolist() == [0, 1, 2]
    picked = np.array([crossover(a, b, 2.0, 1.0, False, 0.75, False, rng).weight[0]
                       for _ in range(400)])
    assert 0.4 < np.mean(picked == 1.0) < 0.6
    avg = crossover(a, b, 2.0, 1.0, True, 0.75, False, rng)
    assert avg.weight[:2].tolist() == [0.0, 0.0]


def test_crossover_on_equal_fitness_inherits_unmatched_genes_at_random():
    a = genome([(0, 0, 3, 1.0, True), (4, 0, 4, 3.0, True)])
    b = genome([(0, 0, 3, -1.0, True), (2, 2, 3, -3.0, True)])
    rng = np.random.default_rng(1)
    kids = [crossover(a, b, 1.0, 1.0, False, 0.75, False, rng).innov.tolist() for _ in range(400)]
    for innov in (2, 4):
        assert 0.4 < np.mean([innov in k for k in kids]) < 0.6
    assert all(0 in k for k in kids)


def test_crossover_keeps_disabled_genes_disabled_with_the_given_probability():
    a = genome([(0, 0, 3, 1.0, False)])
    b = genome([(0, 0, 3, 2.0, True)])
    rng = np.random.default_rng(2)
    assert not crossover(a, b, 1.0, 1.0, False, 1.0, False, rng).enabled[0]
    assert crossover(a, b, 1.0, 1.0, False, 0.0, False, rng).enabled[0]
    on = [crossover(a, b, 1.0, 1.0, False, 0.75, False, rng).enabled[0] for _ in range(800)]
    assert 0.2 < np.mean(on) < 0.3
    # NEAT C++: a random pick copies the picked gene's flag, then the 75 % rule applies
    kids = [crossover(a, b, 1.0, 1.0, False, 0.75, True, rng) for _ in range(800)]
    on = np.array([k.enabled[0] for k in kids])
    from_b = np.array([k.weight[0] == 2.0 for k in kids])
    assert not on[~from_b].any() and 0.2 < on[from_b].mean() < 0.3
    on = [crossover(a, b, 1.0, 1.0, True, 0.75, True, rng).enabled[0] for _ in range(800)]
    assert 0.2 < np.mean(on) < 0.3  # an averaged gene has no picked parent


def test_crossover_keeps_one_copy_of_a_link_found_under_two_innovations():
    a = genome([(0, 0, 3, 1.0, True), (7, 1, 3, 2.0, True)])
    b = genome([(0, 0, 3, 1.0, True), (9, 1, 3, 5.0, True)])
    child = crossover(a, b, 1.0, 1.0, False, 0.75, False, UniformBuffer(np.random.default_rng(0)))
    links = list(zip(child.src.tolist(), child.dst.tolist(), strict=True))
    assert len(links) == len(set(links))


# --- mutations ---------------------------------------------------------------------------------

def test_add_node_splits_a_link_and_reuses_innovations_within_a_generation():
    inn = Innovations(P, O)
    g = genome([(0, 0, 3, 0.7, True)])
    rng = np.random.default_rng(0)
    c1 = add_node(g, "uniform", inn, rng)
    c2 = add_node(g, "uniform", inn, rng)
    assert not c1.enabled[0] and c1.enabled[1:].all()
    new = {(int(s), int(d)): float(w) for s, d, w in zip(c1.src[1:], c1.dst[1:], c1.weight[1:],
                                                          strict=True)}
    assert new == {(0, 4): 1.0, (4, 3): 0.7}
    assert c1.innov.tolist() == c2.innov.tolist() and c1.dst.tolist() == c2.dst.tolist()
    inn.new_generation()
    c3 = add_node(g, "uniform", inn, rng)
    assert c3.innov[1] > c1.innov[-1] and int(c3.dst[1]) == 5
    assert g.enabled[0], "operators never write into their argument"


def test_oldest_split_never_splits_bias_links_and_prefers_old_genes():
    g = genome([(0, 0, 3, 1.0, True), (1, 1, 3, 1.0, True), (2, 2, 3, 1.0, True)])
    rng = np.random.default_rng(3)
    picks = [split_candidate(g, "oldest", rng) for _ in range(1000)]
    assert set(picks) <= {0, 1, None}  # gene 2 comes from the bias (node 2)
    assert 0.65 < picks.count(0) / 1000 < 0.75
    assert split_candidate(genome([(2, 2, 3, 1.0, True)]), "oldest", rng) is None


CHAIN = [(0, 0, 3, 1.0, True), (1, 1, 3, 1.0, True), (4, 0, 4, 1.0, True), (5, 4, 3, 1.0, True)]


def test_open_links_marks_cycles_and_self_loops_as_recurrent():
    src, dst, rec = open_links(genome(CHAIN))
    kind = {(int(s), int(d)): bool(r) for s, d, r in zip(src, dst, rec, strict=True)}
    assert kind == {(1, 4): False, (2, 3): False, (2, 4): False,   # feed-forward
                    (3, 3): True, (4, 4): True, (3, 4): True}      # self-loops, closes 4->3


def test_add_link_respects_the_recurrent_probability():
    g = genome(CHAIN)
    rng = np.random.default_rng(0)
    seen = {0.0: set(), 1.0: set()}
    for p in (0.0, 1.0):
        for _ in range(40):
            inn = Innovations(P, O, next_innov=10, next_node=5)
            c = add_link(g, p, 1.0, inn, rng)
            new = c.innov[~np.isin(c.innov, g.innov)]
            assert c.size == g.size + 1 and new.size == 1
            k = int(np.flatnonzero(c.innov == new[0])[0])
            link = (int(c.src[k]), int(c.dst[k]))
            assert new[0] == (inn.direct(2, 3) if link == (2, 3) else 10)
            assert abs(c.weight[k]) <= 1.0
            seen[p].add(link)
    assert seen[0.0] == {(1, 4), (2, 3), (2, 4)}
    assert seen[1.0] == {(3, 3), (4, 4), (3, 4)}
    full = genome([(0, 0, 3, 1.0, True), (1, 1, 3, 1.0, True), (2, 2, 3, 1.0, True)])
    assert add_link(full, 0.0, 1.0, Innovations(P, O), rng) is full  # only 3->3 is open


def test_add_sensor_connects_an_unused_input_to_every_output():
    inn = Innovations(5, 2)
    g = genome([(inn.direct(0, 6), 0, 6, 1.0, True), (inn.direct(5, 7), 5, 7, 1.0, True)], 5, 2)
    rng = np.random.default_rng(0)
    child = add_sensor(g, 1.0, inn, rng)
    s = int(np.setdiff1d(child.sensors(), g.sensors())[0])
    assert s in {1, 2, 3, 4}
    added = child.src == s
    assert sorted(child.dst[added].tolist()) == [6, 7]
    assert sorted(child.innov[added].tolist()) == [inn.direct(s, 6), inn.direct(s, 7)]
    assert np.all(np.abs(child.weight[added]) <= 1.0) and child.enabled.all()
    full = g
    for _ in range(4):
        full = add_sensor(full, 1.0, inn, rng)
    assert add_sensor(full, 1.0, inn, rng) is full


def test_weight_mutation_rates_noise_and_clip():
    g = genome([(i, 0, 3, 0.9, True) for i in range(2000)])
    rng = np.random.default_rng(0)
    assert np.array_equal(mutate_weights(g, 0.0, 0.0, "uniform", 2.5, None, None, rng).weight,
                          g.weight)
    w = mutate_weights(g, 0.05, 0.0, "cauchy", 0.3, 1.0, 1.0, rng).weight
    changed = w != g.weight
    assert 0.03 < changed.mean() < 0.07 and np.all(np.abs(w) <= 1.0)
    assert w.min() >= 0.9 - 1.0 - 1e-12  # noise capped at ±1, then clipped to [-1, 1]
    w = mutate_weights(g, 1.0, 1.0, "uniform", 2.5, None, 8.0, rng).weight
    assert np.all(np.abs(w) <= 2.5) and abs(w.mean()) < 0.2
    w = mutate_weights(g, 1.0, 0.0, "uniform", 20.0, None, 8.0, rng).weight
    assert np.abs(w).max() == 8.0


def test_cpp_weight_scheme_perturbs_replaces_or_keeps_by_band():
    rng = np.random.default_rng(1)
    big = genome([(i, 0, 3, 100.0, True) for i in range(1000)])
    severe, fractions, tails = 0, [], []
    for _ in range(300):
        w = mutate_weights(big, 1.0, 0.0, "uniform", 1.0, None, None, rng, scheme="cpp").weight
        kept, replaced = w == 100.0, np.abs(w) <= 1.0   # a perturbation stays within 99..101
        if kept[:801].mean() > 0.05:                     # a severe genome: 70 / 20 / 10
            severe += 1
            fractions.append((kept.mean(), replaced.mean()))
        else:       # the first 80 % all perturbed, the genes after it 50 / 20 / 30
            assert not kept[:801].any() and not replaced[:801].any()
            tails.append((kept[801:].mean(), replaced[801:].mean()))
    assert 0.4 < severe / 300 < 0.6
    assert np.mean(fractions, axis=0) == pytest.approx([0.1, 0.2], abs=0.01)
    assert np.mean(tails, axis=0) == pytest.approx([0.3, 0.2], abs=0.01)
    small = genome([(i, 0, 3, 100.0, True) for i in range(9)])   # no tail under 10 genes
    runs = [mutate_weights(small, 1.0, 0.0, "uniform", 1.0, None, None, rng,
                           scheme="cpp").weight for _ in range(400)]
    untouched = np.mean([(w == 100.0).any() for w in runs])
    assert untouched == pytest.approx(0.5 * (1 - 0.9 ** 9), abs=0.06)


def test_toggle_enable_never_cuts_a_source_off_and_reenable_takes_the_oldest():
    g = genome([(0, 0, 3, 1.0, True), (1, 1, 3, 1.0, True), (2, 0, 4, 1.0, True),
                (3, 4, 3, 1.0, False)])
    rng = np.random.default_rng(0)
    for _ in range(200):
        t = toggle_enable(g, rng)
        flipped = np.flatnonzero(t.enabled != g.enabled)
        assert flipped.size <= 1
        if flipped.size:
            k = int(flipped[0])
            assert k in (0, 2, 3)       # gene 1 is the only link out of sensor 1
        assert t.enabled[1]
    assert reenable(g).enabled.all()
    off = genome([(0, 0, 3, 1.0, False), (5, 1, 3, 1.0, False)])
    assert reenable(off).enabled.tolist() == [True, False]
    assert reenable(reenable(off)).enabled.all()
    full = genome([(0, 0, 3, 1.0, True)])
    assert reenable(full) is full


@pytest.mark.slow
def test_enable_mutations_reach_the_children():
    cfg = replace(NEATConfig.stanley2002(2, 2), pop_size=40, mutate_only_prob=1.0,
                  weight_mutate_prob=0.0, add_node_prob=0.0, add_link_prob=0.0,
                  toggle_enable_prob=1.0, elitism_min_size=100, population_dropoff_age=None)
    s = NEAT(cfg, seed=4)
    s.tell(np.ones(40))
    # every source feeds both outputs, so each child has exactly one gene switched off
    assert all(int((~g.enabled).sum()) == 1 for g in s.population)
    s = NEAT(replace(cfg, toggle_enable_prob=0.0, reenable_prob=1.0), seed=4)
    s.tell(np.ones(40))
    assert all(g.enabled.all() for g in s.population)


def test_elitism_by_offspring_copies_the_champion_of_a_small_prolific_species():
    cfg = replace(NEATConfig.stanley2002(2, 1), pop_size=40, compatibility_threshold=0.2)
    probe = NEAT(cfg, seed=1)
    sizes = np.bincount(probe.species_of)
    small = int(np.flatnonzero((sizes >= 1) & (sizes <= 5))[0])
    members = np.flatnonzero(probe.species_of == small)
    f = np.ones(40)
    f[members] = 100.0 + np.arange(members.size)   # the small species earns most offspring
    for by, copied in (("members", False), ("offspring", True)):
        s = NEAT(replace(cfg, elitism_by=by), seed=1)
        champ = s.population[int(members[-1])]
        s.tell(f)
        assert any(g is champ for g in s.population) is copied


# --- speciation and reproduction ---------------------------------------------------------------

def test_speciate_joins_the_first_close_representative_or_founds_a_species():
    rep = genome([(0, 0, 3, 0.0, True)])
    near = genome([(0, 0, 3, 0.5, True)])
    far = genome([(0, 0, 3, 0.0, True), (5, 1, 3, 0.0, True), (6, 2, 3, 0.0, True)])
    far2 = genome([(0, 0, 3, 0.1, True), (5, 1, 3, 0.0, True), (6, 2, 3, 0.0, True)])
    index = speciate([near, far, far2, near], [rep], 1.0, 1.0, 1.0, 1.0)
    assert index.tolist() == [0, 1, 1, 0]


def test_threshold_steering_moves_toward_the_target_species_count():
    assert steer_threshold(6.0, 12, 10, 0.3, 0.3) == pytest.approx(6.3)
    assert steer_threshold(6.0, 7, 10, 0.3, 0.3) == pytest.approx(5.7)
    assert steer_threshold(6.0, 10, 10, 0.3, 0.3) == 6.0
    assert steer_threshold(0.4, 1, 10, 0.3, 0.3) == 0.3


def test_the_strategy_steers_its_threshold_each_generation():
    cfg = replace(NEATConfig.paper(num_inputs=22, num_outputs=3), pop_size=40, target_species=3)
    s = NEAT(cfg, seed=0)
    assert s.species_count > 3  # random sensor sets are far apart
    assert s.compatibility_threshold == 6.0
    moved = set()
    for _ in range(6):
        before = s.compatibility_threshold
        s.tell(np.arange(40.0))
        expected = steer_threshold(before, s.species_count, 3, 0.3, 0.3)
        assert s.compatibility_threshold == pytest.approx(expected)
        moved.add(np.sign(s.compatibility_threshold - before))
    assert 1.0 in moved


def test_species_drop_off_spares_only_the_champions_species():
    eligible = eligible_species(np.array([10, 0, 0]), generation=20, dropoff_age=15,
                                champion_species=1)
    assert eligible.tolist() == [True, True, False]
    counts = offspring_counts(np.array([1.0, 1.0, 5.0]), eligible, 100)
    assert counts.tolist() == [50, 50, 0]


def test_offspring_are_shared_in_proportion_to_mean_fitness():
    counts = offspring_counts(np.array([1.0, 2.0, 1.0]), np.ones(3, bool), 150)
    assert counts.tolist() == [38, 75, 37] or counts.tolist() == [37, 75, 38]
    assert counts.sum() == 150
    assert offspring_counts(np.zeros(3), np.array([True, False, True]), 10).tolist() == [5, 0, 5]


def test_survival_threshold_keeps_at_least_one_parent():
    assert survivors(np.array([1, 4, 5, 10, 11]), 0.2).tolist() == [1, 1, 2, 3, 3]
    assert survivors(np.array([1, 2, 3]), 1.0).tolist() == [1, 2, 3]


# --- the strategy -----------------------------------------------------------------------------

@pytest.mark.slow
def test_candidates_carry_the_species_of_each_genome():
    s = NEAT(replace(NEATConfig.stanley2002(2, 1), pop_size=60, compatibility_threshold=0.5),
             seed=2)
    s.tell(np.random.default_rng(0).random(60))
    assert s.species_count > 1
    assert np.array_equal(s.ask().groups, s.species_of)


def test_ask_returns_the_population_as_one_graph_batch():
    cfg = NEATConfig.stanley2002(2, 1)
    s = NEAT(cfg, seed=0)
    cand = s.ask()
    assert len(cand) == 150 and cand.rows.tolist() == [[i] for i in range(150)]
    assert isinstance(cand.nets, GraphNets) and cand.nets.slope == 4.9
    assert cand[3].network().activate(np.array([1.0, 0.0])).shape == (1,)
    assert s.ask() is cand
    with pytest.raises(ValueError, match="tell"):
        s.best()
    with pytest.raises(ValueError, match="150 finite"):
        s.tell(np.zeros(149))


@pytest.mark.parametrize("cfg", [
    replace(NEATConfig.stanley2002(2, 1), add_node_prob=0.3, add_link_prob=0.3,
            recurrent_link_prob=0.3),
    replace(NEATConfig.paper(num_inputs=6, num_outputs=3), pop_size=100, add_node_prob=0.4,
            add_link_prob=0.5, recurrent_link_prob=0.5, toggle_enable_prob=0.3),
], ids=["xor", "three-outputs"])
def test_phenotype_cache_packs_like_from_specs(cfg):
    s = NEAT(cfg, seed=4)
    rng = np.random.default_rng(0)
    cache = PhenotypeCache(cfg.num_inputs, cfg.num_outputs, 4.9)
    for _ in range(8):
        s.tell(rng.random(cfg.pop_size))
        pop = list(s.population)
        ours = cache.nets(pop)     # with the layouts cached from the generation before
        ref = GraphNets.from_specs([g.spec() for g in pop], slope=4.9)
        for name in ("order", "n_compute", "in_start", "in_src", "in_w"):
            assert np.array_equal(getattr(ours, name), getattr(ref, name)), name
        assert ours.n_slots == ref.n_slots
    hidden = ref.n_compute - cfg.num_outputs
    assert hidden.tolist() == [hidden_nodes(g) for g in pop] and hidden.max() > 0
    links = ref.in_start[np.arange(ref.size), ref.n_compute]
    assert links.tolist() == [int(g.enabled.sum()) for g in pop]


def run_generations(s: NEAT, n: int) -> list[float]:
    best = []
    for _ in range(n):
        s.tell(xor_fitness(s))
        best.append(float(xor_fitness(s).max()))
    return best


def fingerprint(s: NEAT) -> dict:
    state = s.state_dict()
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in state.items()}


@pytest.mark.parametrize("cfg", [
    replace(NEATConfig.stanley2002(2, 1), pop_size=60, add_node_prob=0.2, add_link_prob=0.2),
    NEATConfig(num_inputs=2, num_outputs=1, pop_size=40, initial_sensors=1, target_species=4),
], ids=["stanley2002", "paper"])
@pytest.mark.slow
def test_same_seed_same_run_and_checkpoints_continue_exactly(cfg):
    a = NEAT(cfg, seed=11)
    trail_a = run_generations(a, 12)
    b = NEAT(cfg, seed=11)
    run_generations(b, 5)
    state = b.state_dict()
    arrays = {k: v for k, v in state.items() if isinstance(v, np.ndarray)}
    rest = json.loads(json.dumps({k: v for k, v in state.items() if k not in arrays}))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    buf.seek(0)
    with np.load(buf) as npz:
        restored = NEAT.from_state_dict({**rest, **{k: npz[k] for k in npz.files}})
    trail_b = run_generations(restored, 7)
    assert trail_a[5:] == trail_b
    assert fingerprint(a) == fingerprint(restored)
    assert restored.generation == a.generation == 12
    c = NEAT(cfg, seed=12)
    run_generations(c, 12)
    assert fingerprint(c) != fingerprint(a)


def test_best_is_the_best_genome_ever_told():
    s = NEAT(replace(NEATConfig.stanley2002(2, 1), pop_size=30), seed=1)
    f = np.zeros(30)
    f[7] = 5.0
    chosen = s.population[7]
    s.tell(f)
    s.tell(np.ones(30))
    best = s.best()
    assert best.rows.tolist() == [0]
    ref = GraphNets.from_specs([chosen.spec()])
    for name in ("order", "n_compute", "in_start", "in_src", "in_w"):
        assert np.array_equal(getattr(best.nets, name), getattr(ref, name)), name


def test_innovations_are_global_across_genomes_of_a_run():
    s = NEAT(replace(NEATConfig.stanley2002(2, 1), pop_size=50, add_node_prob=0.5), seed=3)
    run_generations(s, 4)
    packed = pack(list(s.population))
    seen: dict[int, tuple[int, int]] = {}
    for i, a, b in zip(packed["innov"], packed["src"], packed["dst"], strict=True):
        assert seen.setdefault(int(i), (int(a), int(b))) == (int(a), int(b))
    assert max(seen) >= (P + 1) * O


def test_uniform_buffer_draws_the_generators_stream():
    buf = UniformBuffer(np.random.default_rng(5), block=16)
    got = np.concatenate([buf.random(3), buf.random(10)])
    assert np.array_equal(got, np.random.default_rng(5).random(16)[:13])
    assert 0 <= buf.integers(7) < 7 and -2.0 <= buf.uniform(-2.0, 2.0) < 2.0


def test_delta_coding_rebuilds_the_population_from_the_two_best_champions():
    cfg = NEATConfig(num_inputs=6, num_outputs=1, pop_size=40, initial_sensors=1,
                     population_dropoff_age=1, add_link_prob=0.0, add_node_prob=0.0,
                     add_sensor_prob=0.0, target_species=None)
    s = NEAT(cfg, seed=2)
    s.tell(np.full(40, 5.0))        # sets the population record; every species breeds
    before = s.population
    species = s.species_of
    a, b = 0, int(np.flatnonzero(species != species[0])[0])
    f2 = np.zeros(40)
    f2[[a, b]] = [3.0, 2.0]         # no new record: delta coding
    s.tell(f2)
    for champ in (before[a], before[b]):
        # 20 copies with 5 % of their genes mutated: most are still exact copies
        copies = [g for g in s.population if np.array_equal(g.innov, champ.innov)
                  and np.array_equal(g.weight, champ.weight)]
        assert len(copies) >= 10 and any(g is champ for g in copies)
    assert all(np.array_equal(g.innov, before[a].innov) or np.array_equal(g.innov, before[b].innov)
               for g in s.population)
