"""CONE-2: team assembly, credit, growth by mutated copies, checkpoints (decisions G)."""

import json
from dataclasses import replace

import numpy as np
import pytest

from conevo.algorithms.cone2 import CONE2, CONE2Config, credit_neurons, grow
from conevo.algorithms.esp import ESP, ESPConfig
from conevo.networks import DenseLayout

SMALL = dict(layout=DenseLayout(4, 3, 2), team_trials_per_generation=40)


def constant(strategy: CONE2, generations: int, value: float = 1.0) -> None:
    """Generations in which every robot scores ``value`` divided by the team size: the team
    fitness never changes, so the best team never improves after the first generation."""
    for _ in range(generations):
        shape = strategy.ask().rows.shape
        strategy.tell(np.full(shape, value / shape[1]))


def test_paper_preset_and_gene_layout():
    cfg = CONE2Config.paper()
    assert (cfg.subpop_size, cfg.team_trials_per_generation, cfg.stagnation_generations) \
        == (20, 600, 5)
    assert (cfg.max_populations, cfg.initial_populations, cfg.credit) == (10, 1, "individual")
    assert not cfg.breeding.keep_elites and not cfg.delta_on_stagnation_at_max
    assert cfg.layout.neuron_genes == 25
    cone = CONE2(cfg, seed=0)
    assert cone.populations.shape == (1, 10, 20, 25)
    assert np.abs(cone.populations).max() <= 1.0  # G1: U(-1, 1)
    biased = CONE2(CONE2Config.paper(DenseLayout(23, 10, 3, hidden_bias=True)), seed=0)
    assert biased.populations.shape[-1] == 27  # an extra input and a bias add two genes
    assert CONE2Config.paper(keep_elites=True).breeding.keep_elites
    assert CONE2Config.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg


@pytest.mark.parametrize("kwargs, field", [
    (dict(credit="mean"), "credit"),
    (dict(initial_populations=11), "initial_populations"),
    (dict(stagnation_generations=0), "stagnation_generations"),
    (dict(growth_mutation_rate=-0.1), "growth_mutation_rate"),
    (dict(subpop_size=4), "subpop_size"),
])
def test_config_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        CONE2Config.paper(**kwargs)


@pytest.mark.slow
def test_team_assembly_shapes_and_rows():
    cone = CONE2(CONE2Config.paper(initial_populations=3, **SMALL), seed=1)
    cand = cone.ask()
    assert cand.rows.shape == (40, 3) and cand.team_size == 3
    assert cand.rows.tolist() == np.arange(120).reshape(40, 3).tolist()
    assert cand.nets.size == 120 and cand.nets.w_in.shape == (120, 4, 3)
    pops = cone.populations  # [3, 3, 20, 6]
    picks = cone._picks  # [40, 3, 3]
    for t in (0, 17, 39):
        for p in range(3):
            for h in range(3):
                assert (cand.nets.w_in[t * 3 + p, :, h] == pops[p, h, picks[t, p, h], :4]).all()
    team = cand[5].networks()
    assert len(team) == 3 and team[0].activate(np.zeros(4)).shape == (2,)


def test_credit_individual_and_team():
    picks = np.array([[[0], [1]], [[0], [0]]])  # 2 trials, 2 robots, 1 sub-population of 2
    fitness = np.array([[1.0, 3.0], [5.0, 7.0]])
    ind = credit_neurons(picks, fitness, "individual", 2)
    assert ind[:, 0].tolist() == [[3.0, 0.0], [7.0, 3.0]]
    team = credit_neurons(picks, fitness, "team", 2)
    assert team[:, 0].tolist() == [[8.0, 0.0], [12.0, 4.0]]


def test_growth_only_after_z_stagnant_generations_and_counter_reset():
    cone = CONE2(CONE2Config.paper(**SMALL), seed=2)
    constant(cone, 1)  # the first generation always improves
    assert cone.stagnation == 0 and cone.best_fitness == 1.0
    constant(cone, 4)
    assert (cone.team_size, cone.stagnation) == (1, 4)
    constant(cone, 1)  # the fifth stagnant generation adds a robot, for the next generation
    assert (cone.team_size, cone.stagnation) == (2, 0)
    assert cone.ask().rows.shape == (40, 2)
    improving = CONE2(CONE2Config.paper(**SMALL), seed=2)
    for g in range(12):
        improving.tell(np.full(improving.ask().rows.shape, float(g)))
    assert improving.team_size == 1 and improving.stagnation == 0


def test_growth_caps_at_max_populations():
    cone = CONE2(CONE2Config.paper(max_populations=3, **SMALL), seed=3)
    constant(cone, 1 + 5 * 4)
    assert cone.team_size == 3 and cone.stagnation == 10


def test_new_population_is_a_mutated_copy_of_an_existing_one():
    cfg = CONE2Config.paper(initial_populations=3)
    pops = CONE2(cfg, seed=4).populations
    new = grow(np.random.default_rng(0), pops, cfg)
    same = [(new == pops[p]).mean() for p in range(3)]
    source = int(np.argmax(same))
    assert 0.93 < same[source] < 0.97  # 5 % of the genes mutated (G5, G7)
    assert max(s for p, s in enumerate(same) if p != source) < 0.01
    assert np.abs(new).max() <= 1.0
    assert np.abs(new - pops[source]).max() <= 2.0  # |delta| <= 1, then clip to [-1, 1]
    sources = {int(np.argmax([(grow(np.random.default_rng(s), pops, cfg) == pops[p]).mean()
                              for p in range(3)])) for s in range(30)}
    assert sources == {0, 1, 2}  # the source population is drawn uniformly


def test_growth_in_a_run_copies_a_population_that_evolved():
    cone = CONE2(CONE2Config.paper(**SMALL), seed=5)
    constant(cone, 5)
    before = cone.populations[0]
    constant(cone, 1)  # grows: the copy is taken before this generation's breeding (G9)
    copy = cone.populations[1]
    assert 0.9 < (copy == before).mean() < 1.0


def test_best_team_has_one_row_per_robot_and_scores_the_best():
    cone = CONE2(CONE2Config.paper(initial_populations=2, **SMALL), seed=6)
    cand = cone.ask()
    fitness = np.zeros((40, 2))
    fitness[13] = [0.25, 0.5]
    cone.tell(fitness)
    best = cone.best()
    assert best.team_size == 2 and cone.best_fitness == 0.75
    assert (best.nets.w_in == cand.nets.w_in[[26, 27]]).all()


def test_delta_on_stagnation_at_max_bursts_around_the_best_team():
    cfg = CONE2Config.paper(max_populations=1, delta_on_stagnation_at_max=True, **SMALL)
    cone = CONE2(cfg, seed=7)
    constant(cone, 6)
    assert cone.stagnation == 0  # the burst reset the counter
    centre = cone._best_team[0]  # [H, G]
    spread = np.abs(cone.populations[0] - centre[:, None, :])
    assert np.median(spread) < 0.35  # every neuron is a Cauchy(0.3) perturbation of the centre


def test_one_population_is_esp_with_the_paper_operators():
    layout = DenseLayout(4, 3, 2)
    cone = CONE2(CONE2Config.paper(layout, max_populations=1, team_trials_per_generation=50),
                 seed=8)
    esp = ESP(ESPConfig.paper(layout, trials_per_generation=50), seed=8)
    for g in range(5):
        a, b = cone.ask(), esp.ask()
        assert (a.nets.w_out == b.nets.w_out).all()
        f = np.sin(np.arange(50) * (g + 1.0))
        cone.tell(f[:, None])
        esp.tell(f)
    assert (cone.populations[0] == esp.neurons).all()


def restored(cone: CONE2) -> CONE2:
    """``cone`` rebuilt from its state, the non-array part through JSON as a checkpoint file
    stores it."""
    state = cone.state_dict()
    plain = {k: v for k, v in state.items() if not isinstance(v, np.ndarray)}
    return CONE2.from_state_dict({**json.loads(json.dumps(plain)),
                                  **{k: v for k, v in state.items() if isinstance(v, np.ndarray)}})


def test_same_seed_same_run_and_checkpoint_continues_exactly():
    cfg = CONE2Config.paper(**SMALL)

    def score(cand):  # coarse, so that the best team stagnates and the team grows
        return np.round(cand.nets.w_in[:, 0, 0], 1).reshape(cand.rows.shape)

    def run(cone, generations):
        for _ in range(generations):
            cone.tell(score(cone.ask()))
        return cone

    a = run(CONE2(cfg, seed=9), 25)
    b = run(CONE2(cfg, seed=9), 11)
    b.ask()
    c = run(restored(b), 14)
    run(b, 14)
    assert a.team_size > 1  # the run grew, so the checkpoint covers growth too
    for other in (b, c):
        assert other.generation == 25 and other.team_size == a.team_size
        assert (other.populations == a.populations).all()
        assert other.best_fitness == a.best_fitness and other.stagnation == a.stagnation
    assert not np.array_equal(run(CONE2(cfg, seed=10), 25).populations, a.populations)


def test_tell_wants_one_fitness_per_robot():
    cone = CONE2(CONE2Config.paper(initial_populations=2, **SMALL), seed=0)
    with pytest.raises(ValueError, match=r"\(40, 2\)"):
        cone.tell(np.zeros(80))


def test_keep_elites_carries_each_sub_populations_best_neurons_over_unchanged():
    """ESP-style elitism (decisions P5): with ``keep_elites`` the E = 20 % best neurons of every
    sub-population of every population survive breeding as they were; without it, none does
    (every gene of every child is a cut of two elites, then mutated)."""
    for keep in (True, False):
        cone = CONE2(CONE2Config.paper(initial_populations=2, keep_elites=keep, **SMALL),
                     seed=11)
        cand = cone.ask()
        before, picks = cone.populations, cone._picks
        fitness = np.sin(np.arange(cand.rows.size)).reshape(cand.rows.shape)
        neuron_fit = credit_neurons(picks, fitness, "individual", 20)
        cone.tell(fitness)
        after = cone.populations
        for p in range(2):
            for h in range(3):
                elites = before[p, h, np.argsort(-neuron_fit[p, h], kind="stable")[:4]]
                survived = [(after[p, h] == e).all(axis=1).any() for e in elites]
                assert all(survived) if keep else not any(survived)
                if keep:
                    assert (after[p, h, :4] == elites).all()


def test_elites_and_bursts_continue_exactly_from_a_checkpoint():
    """Both ESP options on, through growth to the cap and bursts there: a checkpoint taken
    between ``ask`` and ``tell`` continues bit for bit."""
    cfg = CONE2Config.paper(max_populations=2, keep_elites=True,
                            delta_on_stagnation_at_max=True, **SMALL)
    assert CONE2Config.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg

    def run(cone, generations):
        for _ in range(generations):
            constant(cone, 1)
        return cone

    a = run(CONE2(cfg, seed=12), 20)
    b = run(CONE2(cfg, seed=12), 9)
    b.ask()
    c = run(restored(b), 11)
    assert a.team_size == 2 and a.stagnation < 5  # at the cap, bursting every 5 generations
    assert (c.populations == a.populations).all() and c.generation == 20
    no_bursts = replace(cfg, delta_on_stagnation_at_max=False)
    assert not np.array_equal(run(CONE2(no_bursts, seed=12), 20).populations, a.populations)
