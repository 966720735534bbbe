"""ESP: sub-population operators on hand-built neurons, presets, size adaptation, checkpoints."""

import json
import math

import numpy as np
import pytest

from conevo.algorithms.base import cauchy
from conevo.algorithms.esp import (
    ESP,
    Breeding,
    ESPConfig,
    add_unit,
    breed,
    burst,
    lesion,
    mates,
    mutate,
    mutate_genes,
    mutate_one_gene,
    neuron_fitness,
    one_point,
    rank,
    recombine,
    remove_unit,
)
from conevo.networks import DenseLayout


def labelled(s: int, n: int, g: int) -> np.ndarray:
    """Sub-populations whose neuron r of sub-population k has every gene = 100 k + r."""
    return (100 * np.arange(s)[:, None, None] + np.arange(n)[None, :, None]
            + np.zeros((1, 1, g)))


def test_rank_sorts_best_first_and_keeps_ties_in_order():
    neurons = labelled(2, 4, 3)
    fitness = np.array([[1.0, 3.0, 3.0, 2.0], [0.0, 0.0, 5.0, -1.0]])
    ranked = rank(neurons, fitness)
    assert ranked[0, :, 0].tolist() == [1, 2, 3, 0]
    assert ranked[1, :, 0].tolist() == [102, 100, 101, 103]


def test_gomez_mates_are_higher_ranked_and_the_best_mates_any_breeder():
    rng = np.random.default_rng(0)
    parents, mate = mates(rng, 500, 5, 5, "higher_ranked")
    assert parents.tolist() == [0, 1, 2, 3, 4]
    assert set(mate[:, 0].tolist()) == {0, 1, 2, 3, 4}  # rank 0: any breeder, itself included
    for i in range(1, 5):
        assert set(mate[:, i].tolist()) == set(range(i))  # strictly higher-ranked


def test_paper_mates_cycle_through_elites_and_never_self():
    rng = np.random.default_rng(1)
    parents, mate = mates(rng, 400, 4, 10, "random_elite")
    assert parents.tolist() == [0, 1, 2, 3, 0, 1, 2, 3, 0, 1]
    assert (mate != parents).all() and mate.min() == 0 and mate.max() == 3
    for k in range(10):
        assert set(mate[:, k].tolist()) == set(range(4)) - {parents[k]}


def test_one_point_swaps_the_head_and_the_cut_range():
    rng = np.random.default_rng(2)
    a, b = np.zeros((2000, 5)), np.ones((2000, 5))
    c1, c2 = one_point(rng, a, b, min_cut=1)
    cut = (c1 == 0).sum(axis=1)
    assert ((c1 == 0) == (np.arange(5) < cut[:, None])).all()  # head from a, tail from b
    assert (c1 + c2 == 1).all()
    assert set(cut.tolist()) == {1, 2, 3, 4}
    _, c2 = one_point(rng, a, b, min_cut=0)
    assert (c2 == 0).all(axis=1).any()  # cut 0: plain copies (Gomez's code allows it)


def test_gomez_children_land_over_the_bottom_half_and_only_they_mutate():
    ranked = labelled(3, 20, 6)
    children, start = recombine(np.random.default_rng(3), ranked, Breeding.gomez())
    assert start == 10
    assert (children[:, :10] == ranked[:, :10]).all()  # top half survives
    for i in range(5):  # breeder i writes ranks 19 - 2i and 18 - 2i
        for row in (19 - 2 * i, 18 - 2 * i):
            ranks = set((children[:, row] % 100).ravel().astype(int).tolist())
            assert ranks <= set(range(5))
            assert i in (children[:, row, 0] % 100).astype(int).tolist() \
                or i in (children[:, row, -1] % 100).astype(int).tolist()
    mutated = mutate(np.random.default_rng(4), children, start,
                     Breeding.gomez(mutation_rate=1.0))
    assert (mutated[:, :10] == children[:, :10]).all()
    assert ((mutated[:, 10:] != children[:, 10:]).sum(axis=2) == 1).all()  # one gene each


def test_paper_children_replace_everything_unless_elites_are_kept():
    ranked = labelled(2, 20, 25)
    children, start = recombine(np.random.default_rng(5), ranked, Breeding.paper())
    assert start == 0 and children.shape == ranked.shape
    assert set((children % 100).ravel().astype(int).tolist()) <= {0, 1, 2, 3}  # elites only
    heads = (children[:, 0::2, 0] % 100).astype(int)  # first child of pair k starts with e_k
    assert (heads == np.arange(10) % 4).all()
    kept, start = recombine(np.random.default_rng(5), ranked, Breeding.paper(keep_elites=True))
    assert start == 4 and (kept[:, :4] == ranked[:, :4]).all()
    assert set((kept[:, 4:] % 100).ravel().astype(int).tolist()) <= {0, 1, 2, 3}


def test_gene_mutation_rate_cap_and_clip():
    rng = np.random.default_rng(6)
    x = rng.uniform(-1, 1, (200, 20, 25))
    y = mutate_genes(rng, x, 0.05, 0.3, 1.0, 1.0)
    changed = y != x
    assert abs(changed.mean() - 0.05) < 0.005
    assert np.abs(y).max() <= 1.0
    inside = changed & (np.abs(y) < 1.0)  # not clipped: the raw Cauchy draw, |delta| <= 1
    assert np.abs(y - x)[inside].max() <= 1.0
    z = mutate_genes(np.random.default_rng(7), np.zeros((1000, 25)), 1.0, 0.3, 10.0, None)
    assert np.abs(z).max() > 1.0 and np.abs(z).max() <= 10.0  # unclipped, capped at 10
    assert 0.25 < np.median(np.abs(z)) < 0.35  # Cauchy(0.3): median |delta| = 0.3


def test_one_gene_mutation_hits_one_gene_of_about_rate_of_the_neurons():
    rng = np.random.default_rng(8)
    x = np.zeros((20000, 8))
    y = mutate_one_gene(rng, x, 0.4, 0.3, 10.0)
    per_neuron = (y != x).sum(axis=1)
    assert set(per_neuron.tolist()) == {0, 1}
    assert abs(per_neuron.mean() - 0.4) < 0.015


def test_burst_recentres_every_neuron_on_the_best_network():
    centres = np.array([[1.0, 2.0, 3.0], [-1.0, 0.0, 5.0]])
    out = burst(np.random.default_rng(9), centres, 400, 0.3, 10.0, None)
    assert out.shape == (2, 400, 3)
    delta = out - centres[:, None, :]
    assert (delta != 0).all() and np.abs(delta).max() <= 10.0
    assert np.allclose(np.median(out, axis=1), centres, atol=0.1)
    assert np.abs(burst(np.random.default_rng(9), centres, 50, 0.3, 1.0, 1.0)).max() <= 1.0


def test_neuron_fitness_is_the_mean_over_joined_trials_and_zero_if_untested():
    picks = np.array([[0, 2], [0, 1], [1, 1]])  # 3 trials, 2 sub-populations of 3 neurons
    fitness = np.array([[6.0, 6.0], [2.0, 2.0], [10.0, 10.0]])
    fit = neuron_fitness(picks, fitness, 3)
    assert fit.tolist() == [[4.0, 10.0, 0.0], [0.0, 6.0, 6.0]]


def test_breed_leaves_its_inputs_untouched():
    rng = np.random.default_rng(10)
    x = rng.uniform(-1, 1, (3, 20, 5))
    fit = rng.random((3, 20))
    x0, f0 = x.copy(), fit.copy()
    breed(rng, x, fit, Breeding.gomez())
    assert (x == x0).all() and (fit == f0).all()


def test_lesion_remove_and_add_unit_follow_the_gene_layout():
    layout = DenseLayout(2, 3, 1, context=True)  # genes: w_in 2 | ctx 3 | w_out 1
    net = np.arange(18, dtype=float).reshape(3, 6) + 1
    les = lesion(layout, net, 1)
    assert les[1, 5] == 0.0 and (les[:, 3] == 0.0).all()  # output gene, context links from 1
    assert np.count_nonzero(les != net) == 4
    nets = layout.assemble(np.stack([net, les]))
    assert nets.w_out[1, 1, 0] == 0.0 and (nets.w_ctx[1, 1, :] == 0.0).all()
    fewer = remove_unit(layout, net, 1)
    assert fewer.tolist() == [[1, 2, 3, 5, 6], [13, 14, 15, 17, 18]]
    more = add_unit(DenseLayout(2, 2, 1, context=True), fewer, np.full((1, 6), 7.0))
    assert more.shape == (3, 6) and (more[:2, 4] == 1.0).all() and (more[2] == 7.0).all()


@pytest.mark.parametrize("kwargs, field", [
    (dict(subpop_size=1), "subpop_size"),
    (dict(trials_per_generation=0), "trials_per_generation"),
    (dict(burst_after=0), "burst_after"),
    (dict(lesion_threshold=1.5), "lesion_threshold"),
    (dict(mutation="weird"), "mutation"),
    (dict(mutation_rate=2.0), "mutation_rate"),
    (dict(keep_elites=True), "keep_elites"),
    (dict(elite_fraction=0.5), "subpop_size"),
])
def test_config_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ESPConfig.gomez(DenseLayout(3, 2, 1), **kwargs)


def test_presets():
    g = ESPConfig.gomez(DenseLayout(7, 10, 1), subpop_size=40)
    assert g.trials_per_generation == 400 and g.init_range == 6.0 and g.burst_after == 20
    assert g.breeding == Breeding.gomez() and not g.adapt_size
    p = ESPConfig.paper(keep_elites=True)
    assert p.layout.neuron_genes == 25 and p.subpop_size == 20
    assert p.breeding.keep_elites and p.breeding.mutation_cap == 1.0 and p.burst_after is None
    assert ESPConfig.from_dict(json.loads(json.dumps(p.to_dict()))) == p


def test_ask_assembles_one_random_neuron_per_subpopulation():
    cfg = ESPConfig.gomez(DenseLayout(3, 4, 2), subpop_size=8)
    esp = ESP(cfg, seed=0)
    cand = esp.ask()
    assert esp.ask() is cand and len(cand) == 80 and cand.team_size == 1
    assert cand.rows[:, 0].tolist() == list(range(80))
    w_in = cand.nets.w_in  # [80, 3, 4]: column h of network t is one neuron of subpop h
    for h in range(4):
        subpop_inputs = esp.neurons[h, :, :3]
        assert all(any((w_in[t, :, h] == row).all() for row in subpop_inputs) for t in range(80))


def toy_fitness(cand) -> np.ndarray:
    """A smooth task with a known optimum (all output weights 1)."""
    return 10.0 - np.abs(cand.nets.w_out - 1.0).sum(axis=(1, 2))


def run(esp: ESP, generations: int) -> ESP:
    for _ in range(generations):
        esp.tell(toy_fitness(esp.ask()))
    return esp


def test_gomez_run_improves_and_burst_and_size_adaptation_happen():
    cfg = ESPConfig.gomez(DenseLayout(3, 3, 1, context=True), subpop_size=8, burst_after=2,
                          adapt_size=True)
    esp = run(ESP(cfg, seed=1), 60)
    assert esp.best_fitness > 9.0
    assert esp.n_hidden != 3  # two fruitless bursts led to lesioning at least once
    assert esp.best().network().activate(np.zeros(3)).shape == (1,)


def test_same_seed_same_run_and_checkpoint_continues_exactly():
    cfg = ESPConfig.gomez(DenseLayout(3, 3, 1, context=True), subpop_size=8, burst_after=2,
                          adapt_size=True)
    a = run(ESP(cfg, seed=5), 40)
    b = run(ESP(cfg, seed=5), 17)
    b.ask()  # checkpoint between ask and tell, and through JSON for the non-array part
    state = b.state_dict()
    plain = {k: v for k, v in state.items() if not isinstance(v, np.ndarray)}
    restored = {**json.loads(json.dumps(plain)),
                **{k: v for k, v in state.items() if isinstance(v, np.ndarray)}}
    c = run(ESP.from_state_dict(restored), 23)
    run(b, 23)
    for other in (b, c):
        assert other.generation == a.generation == 40
        assert (other.neurons == a.neurons).all()
        assert other.best_fitness == a.best_fitness
        assert (other.ask().nets.w_in == a.ask().nets.w_in).all()
    assert not np.array_equal(run(ESP(cfg, seed=6), 40).neurons, a.neurons)


def test_checkpoint_during_a_lesion_round_continues_exactly():
    cfg = ESPConfig.gomez(DenseLayout(3, 3, 1), subpop_size=8, burst_after=2, adapt_size=True)
    a = ESP(cfg, seed=2)
    for _ in range(100):
        if a._mode == "lesion":
            break
        run(a, 1)
    assert a._mode == "lesion" and len(a.ask()) == a.n_hidden + 1
    b = ESP.from_state_dict(a.state_dict())
    run(a, 10)
    run(b, 10)
    assert (a.neurons == b.neurons).all() and a.best_fitness == b.best_fitness


def test_tell_rejects_wrong_fitness():
    esp = ESP(ESPConfig.gomez(DenseLayout(3, 2, 1), subpop_size=4), seed=0)
    with pytest.raises(ValueError, match="40 finite"):
        esp.tell(np.zeros(39))
    with pytest.raises(ValueError, match="finite"):
        esp.tell(np.full(40, np.nan))


def test_cauchy_noise_takes_the_c_library_tan_of_each_draw():
    """ESP's Cauchy noise is ``scale * tan(pi * (u - 0.5))`` with the scalar ``math.tan``, the
    same bits on every CPU (NumPy's SIMD ``tan`` of AVX-512 machines differs in a last bit)."""
    scale, cap = 0.3, 2.0
    noise = cauchy(np.random.default_rng(4), scale, cap, (50, 7))
    draws = iter(np.random.default_rng(4).random(350).tolist())
    first = [scale * math.tan(math.pi * (next(draws) - 0.5)) for _ in range(350)]
    assert noise.shape == (50, 7) and np.abs(noise).max() <= cap
    kept = [x for x in first if abs(x) <= cap]
    assert noise.ravel()[[abs(x) <= cap for x in first]].tolist() == kept
