"""Cooperation is recorded join by join: hand-placed scenes on the NumPy reference world.

The compiled engine records the same fields bit for bit (tests/task/test_equivalence.py).
"""

import numpy as np
import pytest

from conevo.task.outcome import empty_outcome
from tests.task.scenes import GRIP, STAY, act, move, world
from tests.task.test_rules import env10_scene


def outcome_of(w):
    out = empty_outcome(1, 1, w.R, w.rules.length, w.present.sum(axis=1))
    w.write(out, 0)
    return out


def test_a_two_robot_join_is_cooperative_and_the_one_robot_seed_is_not():
    w = env10_scene()
    act(w, GRIP, STAY, STAY, STAY)              # the seed C: one robot, required 1
    act(w, STAY, GRIP, STAY, STAY)
    act(w, STAY, STAY, GRIP, STAY)              # B-C: two holders, required 2
    out = outcome_of(w)
    assert out.connect_required[0, 0, :3].tolist() == [1, 2, 0]
    assert out.connect_holders[0, 0, :3].tolist() == [1, 2, 0]
    assert out.cooperative_joins()[0, 0] == 1
    assert out.joins_by_robots_required()[0, 0].tolist() == [1, 1, 0]
    assert out.robot_cooperative_joins[0, 0].tolist() == [0, 1, 1, 0]
    assert out.cooperative_fitness[0, 0] == pytest.approx(5 / 55)   # env 10: R_max 55
    assert out.team_fitness[0, 0] == pytest.approx(15 / 55)


def test_a_seed_carried_by_two_robots_is_co_held_but_not_a_cooperative_join():
    # env 6 (CBCB...): blocks 0-4 are B, 5-9 C; two robots grip C block 5 outside the zone
    far = np.c_[np.linspace(0.05, 0.95, 5), np.full(5, 0.9)]
    w = world([[0.40, 0.5], [0.42, 0.5]], np.r_[far, [[0.41, 0.5]]], env=6)
    act(w, GRIP, GRIP)
    assert w.holding[0].tolist() == [5, 5]
    while not w.connected[0, 5] and w.t < 20:
        act(w, move(0.01, 0.0), move(0.01, 0.0))
    out = outcome_of(w)
    assert w.connected[0, 5]
    assert out.connect_required[0, 0, 0] == 1 and out.connect_holders[0, 0, 0] == 2
    assert out.cooperative_joins()[0, 0] == 0 and out.cooperative_fitness[0, 0] == 0.0
    assert out.robot_cooperative_joins[0, 0].tolist() == [0, 0]
    # co-held at the end of every step from the grip until the step it joined (which frees it)
    assert out.co_hold_steps[0, 0] == out.connect_time[0, 0, 0] - 1 > 0


def test_co_holding_is_counted_only_while_both_hold():
    w = world([[0.3, 0.3], [0.31, 0.315]], [[0.31, 0.3]])
    act(w, GRIP, STAY)                          # one holder: not co-held
    assert w.co_hold_steps[0] == 0
    act(w, STAY, GRIP)                          # two holders from this step on
    act(w, move(0.001, 0.0), move(0.001, 0.0))
    act(w, move(0.001, 0.0), move(0.001, 0.0))
    assert w.co_hold_steps[0] == 3
    act(w, GRIP, STAY)                          # robot 0 lets go
    act(w, STAY, move(0.001, 0.0))
    assert w.co_hold_steps[0] == 3
    assert w.hold_steps[0, :, 0].tolist() == [4, 5]


def test_a_three_robot_join_counts_for_every_holder():
    w = env10_scene()
    w.hi[0] = 2  # pretend C and one B are built: the next B joins a B (3 robots)
    w.connected[0, 9] = True
    act(w, STAY, GRIP, GRIP, GRIP)
    out = outcome_of(w)
    assert w.connected[0, 1]
    assert out.connect_required[0, 0, 2] == 3 and out.connect_holders[0, 0, 2] == 3
    assert out.robot_cooperative_joins[0, 0].tolist() == [0, 1, 1, 1]
    assert out.joins_by_robots_required()[0, 0].tolist() == [0, 0, 1]


def test_a_visible_structure_is_sensed_where_it_joined_and_cannot_be_gripped():
    w = env10_scene()
    w.p = w.p.replace(structure_visible=True)
    act(w, GRIP, STAY, STAY, STAY)              # robot 0 joins the seed C at (0.47, 0.5)
    assert w.connected[0, 9] and w.bpos[0, 9].tolist() == [0.47, 0.5]
    x = w.observe()[0, 0]                       # robot 0 at (0.46, 0.49): the C is north-east
    assert x[8:12].max() > 0                    # C sensors (SI-8..11) see the structure
    hidden = env10_scene()
    act(hidden, GRIP, STAY, STAY, STAY)
    assert hidden.observe()[0, 0, 8:12].max() == 0.0   # the literal reading: it left
    act(w, GRIP, STAY, STAY, STAY)              # nothing to grip: the C is built in
    assert w.holding[0, 0] == -1


def test_with_group_motion_sum_two_holders_carry_a_block_twice_as_far():
    for rule, expected in (("mean", 0.01), ("sum", 0.02)):
        w = world([[0.3, 0.3], [0.31, 0.315]], [[0.31, 0.3]], group_motion=rule)
        act(w, GRIP, GRIP)
        act(w, move(0.01, 0.0), move(0.01, 0.0))
        assert w.bpos[0, 0, 0] - 0.31 == pytest.approx(expected)
    w = world([[0.3, 0.3], [0.31, 0.315]], [[0.31, 0.3]], group_motion="sum")
    act(w, GRIP, GRIP)
    act(w, move(0.02, 0.0), move(0.02, 0.0))    # 0.04 asked, d_max allowed
    assert w.bpos[0, 0, 0] - 0.31 == pytest.approx(0.04)
