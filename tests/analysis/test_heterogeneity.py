"""The heterogeneity test (decisions P8): teams of clones pass it at its nominal rate, teams
of true specialists fail it; the S readings; Table IV's rule."""

import json
from pathlib import Path

import numpy as np
import pytest

from conevo.analysis.heterogeneity import (
    ALPHA,
    HomogeneityTest,
    chi_square,
    homogeneity_test,
    is_heterogeneous_team,
)
from conevo.analysis.specialization import robot_behaviour, robot_degree, team_behaviour
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.scenario import draw_scenarios
from conevo.task.scripted import run_scripted
from conevo.task.trials import Trials

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"


def clone_logs(rng, lifetimes=10, robots=10, rate=(0.0, 1.0, 1.0)):
    """Grips of exchangeable robots: each lifetime draws one propensity for the whole team."""
    bursts = rng.gamma(1.0, 1.0, (lifetimes, 1, 1))
    return rng.poisson(bursts * np.asarray(rate), (lifetimes, robots, 3))


def test_chi_square_is_zero_for_identical_rows_and_grows_with_difference():
    same = np.array([[2, 2, 0], [2, 2, 0]])
    apart = np.array([[4, 0, 0], [0, 4, 0]])
    assert chi_square(same) == 0.0
    assert chi_square(apart) == pytest.approx(8.0)
    # robots and types that nobody used are left out rather than dividing by zero
    assert chi_square(np.array([[4, 0, 0], [0, 4, 0], [0, 0, 0]])) == pytest.approx(8.0)


def test_exchangeable_robots_are_called_heterogeneous_at_about_the_nominal_rate():
    rng = np.random.default_rng(7)
    p = np.array([homogeneity_test(clone_logs(rng), permutations=199, rng=rng).p_value
                  for _ in range(300)])
    assert np.mean(p < ALPHA) <= 0.08  # nominal 0.05; 300 teams give a standard error of 0.013
    assert np.mean(p < 0.5) == pytest.approx(0.5, abs=0.1)


def test_specialists_are_called_heterogeneous():
    rng = np.random.default_rng(3)
    g = np.zeros((10, 10, 3), np.int64)
    g[:, :5, 1] = rng.poisson(1.5, (10, 5))
    g[:, 5:, 2] = rng.poisson(1.5, (10, 5))
    assert homogeneity_test(g).p_value < 0.001


def test_nothing_to_tell_apart_gives_p_one():
    g = np.zeros((5, 4, 3), np.int64)
    assert homogeneity_test(g) == HomogeneityTest(0.0, 1.0, 0)
    g[:, :, 1] = 3  # one type only
    assert homogeneity_test(g).p_value == 1.0
    g[:, 1:, :] = 0
    g[:, 0, 2] = 1  # one robot only
    assert homogeneity_test(g).p_value == 1.0


def test_the_test_is_repeatable_and_refuses_bad_input():
    g = clone_logs(np.random.default_rng(1))
    assert homogeneity_test(g) == homogeneity_test(g)
    with pytest.raises(ValueError, match="lifetimes, robots, 3"):
        homogeneity_test(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="permutations"):
        homogeneity_test(g, permutations=0)


def committed_clone_teams():
    """Grips of every committed team of clones: NEAT's fittest teams (10 clones of a genome)
    and the homogeneous controls (one CONE-2 controller cloned)."""
    teams = []
    for path in sorted(RESULTS.glob("budget/**/runs/*-neat-run*/final.json")) + \
            sorted(RESULTS.glob("budget/**/runs/*/homogeneous.json")):
        logs = json.loads(path.read_text())
        if sum(map(sum, (map(sum, lifetime) for lifetime in logs["grips"]))):
            teams.append(logs["grips"])
    return teams


def test_committed_teams_of_clones_pass_the_test():
    teams = committed_clone_teams()
    assert len(teams) >= 20
    called = [homogeneity_test(g).p_value < ALPHA for g in teams]
    assert np.mean(called) <= 0.10


def scripted_grips(env_id, seed, **team):
    params = TaskParams.from_model("plausible", iterations=1500)
    env = get_environment(env_id)
    rng = np.random.default_rng(seed)
    scen = draw_scenarios(params, env, 10, 6, rng)
    out = run_scripted(params, env, Trials.build(np.zeros((1, 10), np.int64), scen), rng,
                       **team)
    return out.grips[0, :, :10]


def test_a_scripted_team_of_specialists_fails_it_and_one_of_alike_robots_passes():
    a_and_b = np.array([0] * 5 + [1] * 5)
    assert homogeneity_test(scripted_grips(1, 0, specialties=a_and_b)).p_value < ALPHA
    assert homogeneity_test(scripted_grips(1, 0, random_order=True)).p_value >= ALPHA


def test_the_rule_needs_both_labels_and_the_test():
    low, high = HomogeneityTest(30.0, 0.01, 99), HomogeneityTest(1.0, 0.6, 99)
    assert is_heterogeneous_team(True, low) and not is_heterogeneous_team(True, high)
    assert not is_heterogeneous_team(False, low)
    assert is_heterogeneous_team(True, high, rule="labels")
    with pytest.raises(ValueError, match="choose one of test, labels"):
        is_heterogeneous_team(True, low, rule="vote")


def test_the_s_readings():
    grips = np.array([1, 1, 3])          # two lifetimes of one grip, one of three
    switches = np.array([0, 0, 2])
    assert robot_degree(grips, switches) == pytest.approx((0 + 0 + 1.0) / 3)  # J2
    assert robot_degree(grips, switches, "pooled") == pytest.approx(1.0)       # 2 / 2
    assert robot_degree(grips, switches, "iterations", np.array([11, 11, 5])) == \
        pytest.approx((0 + 0 + 0.5) / 3)
    # one grip per lifetime is no evidence under the pooled reading: a non-specialist
    b = robot_behaviour([[0, 1, 0], [0, 1, 0]], [0, 0], [[0, 9, 0], [0, 9, 0]], "pooled")
    assert np.isnan(b.s) and b.label == "none" and not b.inactive
    assert robot_behaviour([[0, 1, 0], [0, 1, 0]], [0, 0], [[0, 9, 0], [0, 9, 0]]).label == "B"
    with pytest.raises(ValueError, match="choose one of lifetime, pooled, iterations"):
        robot_degree(grips, switches, "mean")
    with pytest.raises(ValueError, match="needs the steps"):
        robot_degree(grips, switches, "iterations")
    logs = {"grips": [[[0, 2, 0]]], "switches": [[0]], "hold_steps": [[[0, 5, 0]]]}
    with pytest.raises(ValueError, match="lack 'steps'"):
        team_behaviour(logs, "iterations")
    assert team_behaviour({**logs, "steps": [30]}, "iterations")[0].label == "B"
