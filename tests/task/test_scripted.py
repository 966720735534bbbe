"""The scripted team shows the task is feasible: every environment, every lifetime."""

import numpy as np
import pytest

from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.rules import solo_ceiling
from conevo.task.scenario import draw_scenarios
from conevo.task.scripted import ScriptedTeam, run_scripted
from conevo.task.trials import Trials


@pytest.mark.slow
@pytest.mark.parametrize("env_id", range(1, 11))
def test_scripted_team_completes_every_environment(env_id):
    params = TaskParams()
    env = get_environment(env_id)
    scen = draw_scenarios(params, env, 10, 3, np.random.default_rng(0))
    out = run_scripted(params, env, Trials.build(np.zeros((1, 10), np.int64), scen),
                       np.random.default_rng(1))
    assert (out.team_fitness >= 0.99).all()
    assert (out.steps < 1500).all()  # well inside one lifetime of 3000 iterations


def test_scripted_team_refuses_a_move_mode_it_cannot_steer():
    from conevo.task.reference import World

    params = TaskParams(move_mode="unit_heading")
    env = get_environment(1)
    scen = draw_scenarios(params, env, 2, 1, np.random.default_rng(0))
    world = World(params, env, scen.robots, scen.blocks, np.array([2]), scen.keys)
    with pytest.raises(ValueError, match="move_mode"):
        ScriptedTeam(world, np.random.default_rng(0))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [1, 3, 5, 6, 10])
def test_a_scripted_team_that_never_cooperates_stops_at_the_solo_ceiling(env_id):
    params = TaskParams(iterations=1500)
    env = get_environment(env_id)
    scen = draw_scenarios(params, env, 10, 2, np.random.default_rng(2))
    out = run_scripted(params, env, Trials.build(np.zeros((1, 10), np.int64), scen),
                       np.random.default_rng(3), cooperate=False)
    assert out.team_fitness == pytest.approx(np.full((1, 2), solo_ceiling(env)))
    assert out.cooperative_joins().max() == 0 and out.co_hold_steps.max() == 0
    assert out.connect_holders.max() == 1
