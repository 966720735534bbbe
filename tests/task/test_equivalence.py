"""The compiled engine and the NumPy reference agree bit for bit on whole lifetimes."""

import numpy as np
import pytest

from conevo.networks import GraphNets, GraphSpec
from conevo.task import engine, reference
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.trials import Trials

COMBOS = {
    "literal": {},
    "readings": dict(walls="torus", sigmoid_slope=4.9, hidden_bias=True, output_bias=True,
                     motor_noise=0.01, delivery_credit=0.5),
    "sensing": dict(wall_sensing=True, holding_input=True, zone_sensor="binary",
                    build_mode="two_ended", move_mode="unit_heading", require_push=True),
    "credit": dict(zone_sensor="inverse_square", robot_collisions=False,
                   cooperator_credit="full", time_decay=0.0, motor_noise=0.003),
    "cooperation": dict(structure_visible=True, group_motion="sum", walls="torus",
                        holding_input=True, motor_noise=0.005),
}


def crowded_trials(env, rng, trials=12, lifetimes=1, team=10, nets=None, blocks=(0.045, 0.07),
                   robots=(0.045, 0.09)):
    """Robots and blocks packed around the zone, so grips, joins and collisions happen."""
    def ring(n, lo, hi):
        a = rng.uniform(0, 2 * np.pi, (trials, lifetimes, n))
        r = rng.uniform(lo, hi, (trials, lifetimes, n))
        return np.stack([0.5 + r * np.cos(a), 0.5 + r * np.sin(a)], -1)
    rows = np.arange(trials * team).reshape(trials, team) % (nets or trials * team)
    if team > 1:
        rows[::3, team // 2:] = -1  # some smaller teams
    keys = rng.integers(0, 2**63, (trials, lifetimes)).astype(np.uint64)
    return Trials(rows, ring(team, *robots), ring(env.n_blocks, *blocks), keys)


def random_graphs(rng, n, n_inputs):
    specs = []
    for _ in range(n):
        hidden = [n_inputs + 4 + k for k in range(rng.integers(0, 3))]
        sources = list(rng.choice(n_inputs + 1, 4, replace=False)) + hidden
        targets = [n_inputs + 1, n_inputs + 2, n_inputs + 3] + hidden
        links = {(int(s), int(t)) for s in sources for t in targets if rng.random() < 0.6}
        links |= {(h, h) for h in hidden}  # self-loops: recurrent
        specs.append(GraphSpec(n_inputs, 3, tuple(
            (s, t, float(rng.uniform(-3, 3))) for s, t in sorted(links))))
    return GraphNets.from_specs(specs, slope=4.9)


def check_same(params, env, nets, trials):
    fast = engine.simulate(params, env, nets, trials)
    slow = reference.simulate(params, env, nets, trials)
    assert fast.equal(slow) == []
    return fast


@pytest.mark.parametrize("env_id", [e if e in (1, 6) else pytest.param(e, marks=pytest.mark.slow)
                                    for e in range(1, 11)])
def test_engines_agree_in_every_environment(env_id):
    params = TaskParams(iterations=300)
    env = get_environment(env_id)
    rng = np.random.default_rng(env_id)
    nets = params.network_layout().assemble(rng.uniform(-2, 2, (120, 10, 25)))
    out = check_same(params, env, nets, crowded_trials(env, rng))
    assert out.grips.sum() > 0 and out.hold_steps.sum() > 0  # the scenes were not idle


@pytest.mark.slow
@pytest.mark.parametrize("combo", [c for c in COMBOS if c != "literal"])
@pytest.mark.parametrize("env_id", [1, 6, 10])
def test_engines_agree_under_every_option_combination(combo, env_id):
    params = TaskParams(iterations=300, **COMBOS[combo])
    env = get_environment(env_id)
    rng = np.random.default_rng(100 + env_id)
    layout = params.network_layout()
    nets = layout.assemble(rng.uniform(-2, 2, (120, 10, layout.neuron_genes)))
    check_same(params, env, nets, crowded_trials(env, rng, lifetimes=2))


def deep_graphs(rng, n, n_inputs, hidden=12):
    """Graphs with chains of hidden nodes, links forward and back (recurrent) and nodes that
    reach no output, so that the engine's leaving out of dead nodes matters."""
    specs = []
    first = n_inputs + 4
    for _ in range(n):
        ids = [first + k for k in range(hidden)]
        links = {(int(s), int(rng.choice(ids))) for s in rng.choice(n_inputs + 1, 6)}
        for a, b in zip(ids[:-1], ids[1:]):
            links.add((a, b))                                  # a chain: many layers
        links |= {(int(rng.choice(ids)), int(rng.choice(ids))) for _ in range(hidden)}
        links |= {(int(rng.choice(ids[: hidden // 2])), n_inputs + 1 + k) for k in range(3)}
        specs.append(GraphSpec(n_inputs, 3, tuple(
            (s, t, float(rng.uniform(-2, 2))) for s, t in sorted(links))))
    return GraphNets.from_specs(specs, slope=4.9)


def test_deep_graphs_have_nodes_that_reach_no_output():
    nets = deep_graphs(np.random.default_rng(3), 6, 22)
    live = nets.live()
    assert (live.n_compute < nets.n_compute).any()
    assert (live.in_start[:, -1] < nets.in_start[:, -1]).any()


@pytest.mark.slow
@pytest.mark.parametrize("team", ["members", "clones", "champion"])
@pytest.mark.parametrize("combo", ["literal", "readings"])
@pytest.mark.parametrize("graphs", [random_graphs, deep_graphs])
def test_engines_agree_on_graph_networks(graphs, combo, team):
    # graph by graph (NEAT's champion reading: robot 0 its own genome, the others the
    # champion's copies); NEAT's clones in SIMD lanes
    params = TaskParams(iterations=300, **COMBOS[combo])
    env = get_environment(3)
    rng = np.random.default_rng(7)
    nets = graphs(rng, 6, params.n_inputs)
    trials = crowded_trials(env, rng, nets=6)
    if team != "members":
        rows = np.where(trials.rows >= 0, (np.arange(trials.n_trials) % 6)[:, None], -1)
        if team == "champion":
            rows[:, 0] = (np.arange(trials.n_trials) + 1) % 6
        trials = Trials(rows, trials.robots, trials.blocks, trials.keys)
    out = check_same(params, env, nets, trials)
    assert out.grips.sum() > 0


@pytest.mark.parametrize("options", [{}, {"robot_collisions": False},
                                     {"structure_visible": True, "group_motion": "sum"}])
@pytest.mark.parametrize("env_id", [1, 6, 10])
def test_cooperative_joins_agree(env_id, options):
    # robots and blocks packed inside the zone, controllers biased toward gripping: blocks
    # are held by several robots at once and joins needing 1, 2 and 3 holders happen
    params = TaskParams(iterations=60, hidden_bias=True, output_bias=True, **options)
    env = get_environment(env_id)
    rng = np.random.default_rng(3)
    layout = params.network_layout()
    genes = rng.uniform(-0.3, 0.3, (240, 10, layout.neuron_genes))
    genes[:, :, -3:] = rng.uniform(-1, 1, (240, 1, 3)) + [0.0, 0.0, 0.5]  # output biases
    out = check_same(params, env, layout.assemble(genes), crowded_trials(
        env, rng, trials=24, blocks=(0.0, 0.03), robots=(0.0, 0.03)))
    assert out.connections.max() >= 3  # env 10: C, then B-C (2 holders), then B-B (3)
    assert out.co_hold_steps.sum() > 0
    if env_id == 1:  # A-B joins need one robot: nothing there is cooperative
        assert out.cooperative_joins().max() == 0 and out.connect_holders.max() >= 2
    else:
        assert out.cooperative_joins().max() >= 1
        assert (out.robot_cooperative_joins.sum(axis=2)
                >= 2 * out.cooperative_joins()).all()


def test_bad_batches_are_rejected():
    params = TaskParams(iterations=5)
    env = get_environment(1)
    rng = np.random.default_rng(0)
    nets = params.network_layout().assemble(rng.uniform(-1, 1, (2, 10, 25)))
    trials = crowded_trials(env, rng, trials=2, team=1, nets=2)
    with pytest.raises(ValueError, match="inputs"):
        engine.simulate(params.replace(holding_input=True), env, nets, trials)
    with pytest.raises(ValueError, match="blocks"):
        engine.simulate(params, get_environment(1), nets, Trials(
            trials.rows, trials.robots, trials.blocks[:, :, :3], trials.keys))
    with pytest.raises(ValueError, match="first slots"):
        Trials(np.array([[-1, 0]]), np.zeros((1, 1, 2, 2)), np.zeros((1, 1, 10, 2)),
               np.zeros((1, 1), np.uint64))
