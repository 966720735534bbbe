"""The engine's exact savings (skipped network evaluations, a world that stands still) and
its readable shape: the results stay those of the NumPy reference, bit for bit."""

import ast
from pathlib import Path

import numpy as np

from conevo.task import engine, reference
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.trials import Trials


def standing_team(params):
    """A dense net that grips when it holds nothing and, once holding, pushes west (into
    the wall next to it), so that a held block and its holders soon stand still."""
    layout = params.network_layout()
    genes = np.zeros((1, layout.n_hidden, layout.neuron_genes))
    holding = params.input_names.index("holding")
    genes[0, 0, holding] = 10.0                       # hidden unit 0: "I hold a block"
    genes[0, 0, layout.n_inputs] = -5.0               # its bias
    out = layout.n_inputs + 1
    genes[0, 0, out: out + 3] = [2.0, 0.0, -10.0]     # holding: move (west) beats grip
    genes[0, 0, out + 3: out + 6] = [-3.0, 0.0, 3.0]  # output biases: grip first
    return layout.assemble(genes)


def test_a_world_that_stands_still_ends_with_the_logs_of_every_step():
    params = TaskParams(iterations=400, holding_input=True, hidden_bias=True,
                        output_bias=True)
    env = get_environment(1)
    blocks = np.c_[np.linspace(0.3, 0.9, env.n_blocks), np.full(env.n_blocks, 0.9)]
    blocks[0] = [0.02, 0.5]                           # next to the west wall
    robots = np.array([[0.01, 0.5], [0.03, 0.513], [0.6, 0.3]])
    trials = Trials(np.zeros((1, 3), np.int64), robots[None, None], blocks[None, None],
                    np.zeros((1, 1), np.uint64))
    nets = standing_team(params)
    fast = engine.simulate(params, env, nets, trials)
    slow = reference.simulate(params, env, nets, trials)
    assert fast.equal(slow) == []
    # both holders grip in the first step and hold it, together, to the end of the lifetime
    assert fast.hold_steps[0, 0, :2, 0].tolist() == [400, 400]
    assert fast.co_hold_steps[0, 0] == 400 and fast.steps[0, 0] == 400
    assert fast.evaluations[0, 0] < 12  # a few steps of thought, then the same inputs
    assert fast.skipped_share() > 0.98


def test_skipped_evaluations_are_counted_alike_in_both_engines():
    params = TaskParams(iterations=200, walls="torus", motor_noise=0.005)
    env = get_environment(6)
    rng = np.random.default_rng(4)
    nets = params.network_layout().assemble(rng.uniform(-1, 1, (20, 10, 25)))
    from conevo.task.scenario import draw_scenarios

    scen = draw_scenarios(params, env, 10, 1, rng)
    trials = Trials.build(np.arange(20).reshape(2, 10), scen)
    fast = engine.simulate(params, env, nets, trials)
    assert fast.equal(reference.simulate(params, env, nets, trials)) == []
    assert 0 < fast.evaluations.sum() < fast.robot_steps()


def test_no_engine_function_takes_more_than_twelve_arguments():
    tree = ast.parse(Path(engine.__file__).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            assert len(node.args.args) <= 12, node.name
