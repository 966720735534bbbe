"""The fittest-team rule (decisions Z3, P7): the best single trial, or the best mean over a
re-evaluation of each generation's best team on fresh lifetimes."""

import numpy as np
import pytest

from conevo.experiments.checkpoints import load_state, save_state
from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.fittest import REEVALUATION_STREAM, Reevaluated, compact_team
from conevo.experiments.run import Run, evaluate_team, stream
from conevo.experiments.teamfile import load_team
from conevo.networks import DenseLayout
from tests.experiments.runfiles import final, metrics

#: Small runs in which NEAT's teams score (a torus, motor noise, delivery credit).
SCORING = {"task.model": "plausible", "task.iterations": 300, "task.delivery_credit": 0.5,
           "team_trials_per_generation": 16, "generations": 6}


def config(method, **overrides):
    return resolve(apply_overrides(load_profile("smoke"), {**SCORING, **overrides}),
                   method, 1, 0)


def dense_team(values):
    """Dense networks whose every weight is ``values[i]``, one per network."""
    genes = np.asarray(values, float)[:, None, None] * np.ones((1, 2, 3))  # [N, H, G]
    return DenseLayout(2, 2, 1).assemble(genes)


def test_compact_team_keeps_only_the_networks_used():
    nets = dense_team([0.1, 0.2, 0.3, 0.4])
    kept, rows = compact_team(nets, np.array([3, 1]))
    assert kept.size == 2 and rows.tolist() == [1, 0]
    assert kept.w_in[rows, 0, 0].tolist() == [0.4, 0.2]
    clones, rows = compact_team(nets, np.full(10, 2))  # a NEAT team of clones
    assert clones.size == 1 and rows.tolist() == [0] * 10


def test_offer_keeps_the_best_mean_and_the_earliest_on_a_tie():
    fittest = Reevaluated(3)
    nets = dense_team([0.1, 0.2, 0.3])
    assert fittest.offer(1, 0.5, nets, np.array([0]), 100)
    assert not fittest.offer(2, 0.4, nets, np.array([1]), 100)
    assert not fittest.offer(3, 0.5, nets, np.array([2]), 100)  # a tie keeps generation 1
    assert fittest.team()[0].w_in[0, 0, 0] == 0.1
    assert fittest.offer(4, 0.7, nets, np.array([2, 1]), 200)
    kept, rows = fittest.team()
    assert kept.w_in[rows, 0, 0].tolist() == [0.3, 0.2]
    assert fittest.summary() == {"lifetimes": 3, "fitness": 0.7, "generation": 4, "teams": 4,
                                 "robot_steps": 500}
    with pytest.raises(ValueError, match="no team"):
        Reevaluated(3).team()


def test_its_state_survives_a_checkpoint_file(tmp_path):
    fittest = Reevaluated(2)
    fittest.offer(5, 0.25, dense_team([0.1, 0.2]), np.array([1, 0]), 40)
    path = save_state(tmp_path / "state.npz", {"fittest": fittest.state_dict()})
    back = Reevaluated.from_state_dict(load_state(path)["fittest"])
    assert back.summary() == fittest.summary()
    (a, ra), (b, rb) = fittest.team(), back.team()
    assert (ra == rb).all() and (a.w_in == b.w_in).all() and a.slope == b.slope
    empty = Reevaluated.from_state_dict(Reevaluated(2).state_dict())
    assert empty.summary() == Reevaluated(2).summary()


@pytest.mark.parametrize("method", ["cone2", "neat"])
def test_reevaluation_chooses_the_reported_team_and_nothing_else(tmp_path, method):
    single, reeval = tmp_path / "single", tmp_path / "reeval"
    Run(config(method), single).execute()
    cfg = config(method, reeval_lifetimes=2)
    Run(cfg, reeval).execute()
    # evolution is the same run: the strategy never sees the re-evaluation
    assert metrics(single) == metrics(reeval)
    a, b = final(single), final(reeval)
    assert a["evaluations"] == b["evaluations"] and a["robot_steps"] == b["robot_steps"]
    assert "reevaluation" not in a
    record = b["reevaluation"]
    assert (record["lifetimes"], record["teams"]) == (2, 6) and record["robot_steps"] > 0
    # the reported team is the recorded one: re-evaluated on its generation's stream it
    # gives the recorded mean
    team = load_team(reeval / "fittest_team.npz")
    out = evaluate_team(cfg, team.nets, team.rows, 2,
                        stream(cfg.seed, REEVALUATION_STREAM, record["generation"] - 1))
    assert out.selection_fitness()[0, : team.rows.size].sum() == record["fitness"]


def test_the_rules_can_pick_different_teams(tmp_path):
    """In this NEAT run the best single trial (generation 5) is not the best mean over two
    fresh lifetimes, so the two rules report different teams."""
    single, reeval = tmp_path / "single", tmp_path / "reeval"
    Run(config("neat"), single).execute()
    Run(config("neat", reeval_lifetimes=2), reeval).execute()
    best_trial = max(range(6), key=lambda g: float(metrics(single)[g]["best_fitness"]))
    assert final(reeval)["reevaluation"]["generation"] != best_trial + 1
    a, b = (load_team(f / "fittest_team.npz").nets for f in (single, reeval))
    assert a.in_w.shape != b.in_w.shape or not (a.in_w == b.in_w).all()


def test_a_resumed_run_reevaluates_exactly(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    cfg = config("neat", reeval_lifetimes=2, checkpoint_every=2)
    Run(cfg, whole).execute()
    Run(cfg, part).execute()
    (part / "final.json").unlink()
    for name in ("gen_000004.npz", "gen_000006.npz"):
        (part / "checkpoints" / name).unlink()
    Run(cfg, part).execute(resume=True)
    assert metrics(part) == metrics(whole) and final(part) == final(whole)


@pytest.mark.parametrize("value", [-1, 1.5, True, "yes", 10_001])
def test_bad_reeval_lifetimes_are_named(value):
    with pytest.raises(ValueError, match="reeval_lifetimes"):
        config("cone2", reeval_lifetimes=value)
