"""Double pole balancing: physics against the equations by hand, bounds, fitness, evaluation."""

import math
from dataclasses import replace

import numpy as np
import pytest

from conevo.algorithms.base import Candidates
from conevo.algorithms.esp import ESP
from conevo.algorithms.neat import NEAT, NEATConfig
from conevo.benchmarks.pole import (
    DoublePoleNoVelocities,
    DoublePoleVelocities,
    damping_fitness,
    derivatives,
    failed,
    generalization_starts,
    rk4_step,
    sense,
    simulate,
    standard_start,
)
from conevo.networks import DenseLayout, GraphNets, GraphSpec

G, M, M1, M2, L1, L2, MUC, MUP = -9.8, 1.0, 0.1, 0.01, 0.5, 0.05, 0.0005, 0.000002


def wieland(s, force):
    """The equations of anchors.md written out independently, in plain Python."""
    sgn = int(s[1] > 0) - int(s[1] < 0)
    ft, mt = [], []
    for th, om, m, half in ((s[2], s[3], M1, L1), (s[4], s[5], M2, L2)):
        ft.append(m * half * om * om * math.sin(th)
                  + 0.75 * m * math.cos(th) * (MUP * om / (m * half) + G * math.sin(th)))
        mt.append(m * (1 - 0.75 * math.cos(th) ** 2))
    xacc = (force - MUC * sgn + sum(ft)) / (M + sum(mt))
    acc = [-0.75 * (xacc * math.cos(th) + G * math.sin(th) + MUP * om / (m * half)) / half
           for th, om, m, half in ((s[2], s[3], M1, L1), (s[4], s[5], M2, L2))]
    return [s[1], xacc, s[3], acc[0], s[5], acc[1]]


def rk4_by_hand(s, force, h=0.01):
    k1 = wieland(s, force)
    k2 = wieland([a + h / 2 * b for a, b in zip(s, k1)], force)
    k3 = wieland([a + h / 2 * b for a, b in zip(s, k2)], force)
    k4 = wieland([a + h * b for a, b in zip(s, k3)], force)
    return [a + h / 6 * (p + 2 * q + 2 * r + w) for a, p, q, r, w in zip(s, k1, k2, k3, k4)]


def test_derivatives_at_the_start_state():
    d = np.empty(6)
    derivatives(standard_start(), 0.0, d)
    # F1 = 0.75 m1 cos(0.07) g sin(0.07), m1~ = m1 (1 - 0.75 cos^2), m2~ = m2 / 4
    xacc = 0.75 * M1 * math.cos(0.07) * G * math.sin(0.07) / (
        M + M1 * (1 - 0.75 * math.cos(0.07) ** 2) + M2 / 4)
    assert d[1] == pytest.approx(xacc, rel=1e-14) and d[1] == pytest.approx(-0.0498918, rel=1e-6)
    assert d[3] == pytest.approx(-0.75 * (xacc * math.cos(0.07) + G * math.sin(0.07)) / L1,
                                 rel=1e-14)
    assert d[3] == pytest.approx(1.1028142, rel=1e-6)  # the long pole falls further
    assert d[5] == pytest.approx(-0.75 * xacc / L2, rel=1e-14)
    assert (d[0], d[2], d[4]) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("state, force", [
    ([0.0, 0.0, 0.07, 0.0, 0.0, 0.0], 10.0),
    ([0.3, -0.5, -0.1, 0.4, 0.05, -1.2], -3.7),
    ([-1.0, 0.2, 0.3, -2.0, -0.4, 3.0], 0.0),
])
def test_one_rk4_step_matches_the_equations_by_hand(state, force):
    s = np.array(state)
    rk4_step(s, force, 0.01, np.empty((5, 6)))
    assert s == pytest.approx(rk4_by_hand(state, force), rel=1e-12, abs=1e-15)


def test_failure_bounds():
    ok = np.array([2.39, 0.0, 0.62, 0.0, -0.62, 0.0])
    assert not failed(ok)
    for i, v in ((0, 2.41), (0, -2.41), (2, 0.6284), (4, -0.6284)):
        s = ok.copy()
        s[i] = v
        assert failed(s)


def test_inputs_are_scaled():
    s = np.array([2.4, 1.0, 0.26, -0.5, 0.13, 2.0])
    x = np.zeros(7)
    assert sense(s, True, x) == 6
    assert x[:6] == pytest.approx([0.5, 0.5, 0.5, -0.25, 0.25, 1.0])
    assert sense(s, False, x) == 3
    assert x[:3] == pytest.approx([0.5, 0.5, 0.25])


def test_generalization_grid_has_625_distinct_starts():
    starts = generalization_starts()
    assert starts.shape == (625, 6) and len(np.unique(starts, axis=0)) == 625
    assert (starts[:, 4:] == 0).all()
    for col, half in zip(range(4), (2.16, 1.35, 0.06283152, 0.15009752)):
        values = np.unique(starts[:, col])
        assert values == pytest.approx(np.array([0.05, 0.25, 0.5, 0.75, 0.95]) * 2 * half - half)
        assert (np.bincount(np.searchsorted(values, starts[:, col])) == 125).all()
    assert starts[1].tolist()[:4] == pytest.approx([-1.944, -1.215, -0.056548368, -0.075048760])


def test_damping_fitness():
    assert damping_fitness(np.array([50, 100, 101, 1000]), np.array([2.0, 2.0, 3.0, 0.75]),
                           1000).tolist() == pytest.approx(
        [0.005, 0.01, 0.0101 + 0.9 * 0.25, 0.1 + 0.9])


def by_hand_episode(force, max_steps):
    """Steps balanced and the last-100 jiggle of an open-loop episode, from the start state."""
    s, steps, window = standard_start().tolist(), 0, []
    for _ in range(max_steps):
        s = rk4_by_hand(rk4_by_hand(s, force), force)
        if abs(s[0]) > 2.4 or abs(s[2]) > 0.628329 or abs(s[4]) > 0.628329:
            break
        steps += 1
        window = (window + [abs(s[0]) + abs(s[1]) + abs(s[2]) + abs(s[3])])[-100:]
    return steps, sum(window)


@pytest.mark.slow
def test_zero_networks_push_nothing_dense_and_graph_alike():
    dense = DenseLayout(4, 3, 1, context=True).assemble(np.zeros((2, 3, 8)))
    graph = GraphNets.from_specs([GraphSpec(3, 1, ())])
    expected = by_hand_episode(0.0, 1000)
    assert 10 < expected[0] < 100  # the long pole falls from 0.07 rad in about 0.4 s
    for nets in (dense, graph):
        steps, jiggle = simulate(nets, False, standard_start(), 1000)
        assert steps[0] == expected[0]
        assert jiggle[0] == pytest.approx(expected[1], rel=1e-9)


def test_networks_of_the_wrong_size_are_refused():
    with pytest.raises(ValueError, match="7 inputs"):
        simulate(DenseLayout(6, 2, 1).assemble(np.zeros((1, 2, 7))), True, standard_start(), 10)
    with pytest.raises(ValueError, match="3 inputs"):
        simulate(GraphNets.from_specs([GraphSpec(6, 1, ())]), False, standard_start(), 10)


#: A linear controller (NEAT-style graph: six sensors and the bias to the output) that balances
#: both poles from the standard start for 100,000 steps.
LINEAR = (-7.1132, -0.5246, -5.4446, -3.552, 2.6257, 1.1874, 0.343)


def graph_batch(n_zero: int, n_linear: int) -> Candidates:
    specs = [GraphSpec(6, 1, ())] * n_zero + \
        [GraphSpec(6, 1, tuple((i, 7, w) for i, w in enumerate(LINEAR)))] * n_linear
    nets = GraphNets.from_specs(specs)
    return Candidates(nets, np.arange(nets.size)[:, None])


def test_dpv_counts_evaluations_up_to_the_first_solver():
    task = DoublePoleVelocities()
    ev = task.evaluate(graph_batch(3, 2))
    assert ev.solved.tolist() == [False, False, False, True, True]
    assert ev.evaluations == 4
    assert ev.fitness[3] == 100_000 and ev.fitness[0] < 100
    gen = task.winner_stats(graph_batch(3, 2)[3])["generalization"]
    assert 0 <= gen <= 625
    unsolved = task.evaluate(graph_batch(3, 0))
    assert not unsolved.solved.any() and unsolved.evaluations == 3


def test_graph_bias_scales_what_the_bias_node_feeds():
    half = GraphNets.from_specs([GraphSpec(6, 1, ((6, 7, 0.8),))])
    whole = GraphNets.from_specs([GraphSpec(6, 1, ((6, 7, 0.4),))])
    a = simulate(half, True, standard_start(), 1000, graph_bias=0.5)
    b = simulate(whole, True, standard_start(), 1000)
    assert a[0][0] == b[0][0] and a[1][0] == b[1][0]
    assert simulate(half, True, standard_start(), 1000)[0][0] != a[0][0]
    assert DoublePoleVelocities().graph_bias == 0.5
    assert DoublePoleVelocities(graph_bias=1.0).graph_bias == 1.0
    with pytest.raises(ValueError, match="graph_bias"):
        DoublePoleNoVelocities(graph_bias="half")


def test_dpnv_tests_each_species_champion_in_turn_as_neat_cpp():
    task = DoublePoleNoVelocities()
    groups = np.array([7, 7, 3, 3, 5])
    f = np.array([0.2, 0.6, 0.5, 0.1, 0.3])
    # species ranked by their best: 7 (0.6), 3 (0.5), 5 (0.3); all untested at first
    assert task.pick_champion(f, groups) == 1
    assert task.pick_champion(f, groups) == 2      # 7 tested and not improved: next species
    assert task.pick_champion(f, groups) == 4
    assert task.pick_champion(f, groups) == 1      # all tested: the best species again
    rose = f.copy()
    rose[4] = 0.35                                 # species 5 beats its record: untested
    assert task.pick_champion(rose, groups) == 4
    task.start_run()                               # a new run forgets the records
    assert task.pick_champion(f, groups) == 1
    assert task.pick_champion(f, None) == 1        # without groups: the fittest
    best = DoublePoleNoVelocities(champion="best")
    assert [best.pick_champion(f, groups) for _ in range(3)] == [1, 1, 1]
    for option, value in (("champion", "worst"), ("count", "all")):
        with pytest.raises(ValueError, match=f"task.{option}"):
            DoublePoleNoVelocities(**{option: value})


def test_dpnv_counts_up_to_the_winner_or_the_whole_generation():
    class Solves(DoublePoleNoVelocities):
        """Every network balances every episode; network 2 damps best."""

        def simulate(self, nets, starts, max_steps, net_of):
            return np.full(len(net_of), max_steps), np.array([5.0, 4, 1, 3, 2])[net_of]

    nets = GraphNets.from_specs([GraphSpec(3, 1, ())] * 5)
    cands = Candidates(nets, np.arange(5)[:, None], np.array([0, 0, 1, 1, 1]))
    ev = Solves().evaluate(cands)
    assert ev.solved.tolist() == [False, False, True, False, False]
    assert ev.info["champion"] == 2 and ev.evaluations == 3
    assert Solves(count="generation").evaluate(cands).evaluations == 5


def test_dpnv_checks_the_champion_and_counts_the_whole_generation():
    task = DoublePoleNoVelocities()
    layout = task.esp_config().layout
    rng = np.random.default_rng(0)
    nets = layout.assemble(rng.uniform(-1, 1, (30, layout.n_hidden, layout.neuron_genes)))
    ev = task.evaluate(Candidates(nets, np.arange(30)[:, None]))
    assert ev.evaluations == 30 and not ev.solved.any()
    assert ev.info["champion"] == int(np.argmax(ev.fitness))
    assert ev.info["champion_steps"] < 100_000 and ev.info["generalization"] is None
    assert (ev.fitness > 0).all() and (ev.fitness <= 1.1).all()


def test_make_strategy_gives_the_presets_with_overrides():
    dpv, dpnv = DoublePoleVelocities(), DoublePoleNoVelocities()
    esp = dpv.make_strategy("esp", 0)
    assert isinstance(esp, ESP) and esp.config.layout.n_inputs == 7
    assert len(esp.ask()) == esp.config.trials_per_generation
    cfg = dpnv.esp_config()
    assert cfg.layout.context and cfg.layout.n_inputs == 4
    bigger = dpv.esp_config(subpop_size=40, mutation_rate=0.2)
    assert (bigger.trials_per_generation, bigger.breeding.mutation_rate) == (400, 0.2)
    assert dpv.neat_config() == NEATConfig.stanley2002_dpv(6, 1)
    assert dpnv.neat_config(weight_power=2.5) == replace(NEATConfig.stanley2002_dpnv(3, 1),
                                                         weight_power=2.5)
    assert isinstance(dpnv.make_strategy("neat", 0, {"pop_size": 50}), NEAT)
    with pytest.raises(ValueError, match="unknown algorithm"):
        dpv.make_strategy("cmaes", 0)
    with pytest.raises(ValueError, match="unknown neat option 'size'"):
        dpv.neat_config(size=3)
    with pytest.raises(ValueError, match="unknown esp option 'hidden'"):
        dpv.esp_config(hidden=3)
    with pytest.raises(ValueError, match="pop_size"):
        dpv.make_strategy("neat", 0, {"pop_size": 0})


def test_esp_hidden_sets_the_number_of_subpopulations():
    wide = DoublePoleVelocities(esp_hidden=20).esp_config()
    assert (wide.layout.n_hidden, wide.layout.n_inputs, wide.trials_per_generation) == (20, 7, 200)
    narrow = DoublePoleNoVelocities(esp_hidden=5).esp_config()
    assert narrow.layout.n_hidden == 5 and narrow.layout.context
    assert DoublePoleVelocities().esp_config().layout.n_hidden == 10
    for bad in (0, -3, 2.5, "ten", True):
        with pytest.raises(ValueError, match="task.esp_hidden must be a positive integer"):
            DoublePoleVelocities(esp_hidden=bad)


def test_teams_are_refused():
    nets = GraphNets.from_specs([GraphSpec(6, 1, ())] * 4)
    with pytest.raises(ValueError, match="single networks"):
        DoublePoleVelocities().evaluate(Candidates(nets, np.arange(4).reshape(2, 2)))


def test_the_start_angle_is_the_codes_by_default_the_texts_on_request():
    from conevo.benchmarks.runner import make_task

    assert make_task("dpv").start.tolist() == [0.0, 0.0, 0.07, 0.0, 0.0, 0.0]
    assert make_task("dpnv", {"start_angle": "text"}).start[2] == pytest.approx(math.pi / 180)
    assert make_task("dpv", {"start_angle": 0.03}).start[2] == 0.03
    for bad in ("degree", 0.7, float("nan"), True):
        with pytest.raises(ValueError, match="dpv task.start_angle must be 'code' or 'text'"):
            make_task("dpv", {"start_angle": bad})
