"""One hand-placed scene per rule of docs/model.md, run on the NumPy reference world."""

import numpy as np
import pytest

from conevo.task.engine import _quadrant
from conevo.task.inputs import E, N, S, W
from conevo.task.reference import quadrant
from tests.task.scenes import GRIP, STAY, act, move, world

D_MIN2 = 0.01 ** 2


@pytest.mark.parametrize("dx, dy, q", [
    (1, 0, E), (1, 1, E), (1, -1, S), (0, 1, N), (-1, 1, N), (-1, 0, W), (-1, -1, W),
    (0, -1, S), (0, 0, E), (0.5, 0.49, E), (0.49, 0.5, N),
])
def test_quadrant_boundaries_in_both_engines(dx, dy, q):
    assert quadrant(np.array(dx, float), np.array(dy, float)) == q
    assert _quadrant(float(dx), float(dy)) == q


def test_block_sensor_value_range_and_exclusions():
    # blocks: A0 north at 0.03, A1 east at 0.039, A2 west at 0.041 (out of range), B (index 5)
    w = world([[0.2, 0.2]], [[0.2, 0.23], [0.239, 0.2], [0.159, 0.2], [0.6, 0.6], [0.7, 0.7],
                             [0.2, 0.195]])
    x = w.observe()[0, 0]
    assert x[0] == pytest.approx(D_MIN2 / 0.03 ** 2)            # A, north
    assert x[2] == pytest.approx(D_MIN2 / 0.039 ** 2)           # A, east, just in range
    assert x[3] == 0.0                                          # A, west, out of range
    assert x[5] == 1.0                                          # B, south, inside d_min
    act(w, GRIP)                                                # grips the nearest: B
    assert w.holding[0, 0] == 5
    assert w.observe()[0, 0, 5] == 0.0                          # its own block is not sensed


def test_nearest_block_of_a_type_wins_and_held_blocks_of_others_are_seen():
    w = world([[0.3, 0.3], [0.33, 0.3]], [[0.3, 0.32], [0.3, 0.335], [0.33, 0.312]])
    act(w, STAY, GRIP)                                           # robot 1 grips block 2
    assert w.holding[0].tolist() == [-1, 2]
    x = w.observe()[0, 0]
    assert x[0] == pytest.approx(D_MIN2 / 0.02 ** 2)             # nearest A north: block 0
    assert x[2] == pytest.approx(D_MIN2 / (0.03 ** 2 + 0.012 ** 2))  # held by robot 1, east


def test_robot_and_wall_sensors():
    w = world([[0.02, 0.5], [0.02, 0.47]], [], wall_sensing=True)
    x = w.observe()[0, 0]
    assert x[16] == pytest.approx(D_MIN2 / 0.03 ** 2)            # robot south
    assert x[18] == pytest.approx(D_MIN2 / 0.02 ** 2)            # the west wall
    assert x[15] == 0.0 and x[17] == 0.0
    w = world([[0.02, 0.5], [0.02, 0.47]], [])
    assert w.observe()[0, 0, 18] == 0.0                          # walls unseen by default


def test_zone_sensors_and_holding_input():
    w = world([[0.2, 0.5]], [[0.2, 0.51]], zone_sensor="binary", holding_input=True)
    names = w.p.input_names
    x = w.observe()[0, 0]
    assert x[names.index("zone_E")] == 1.0 and x[names.index("zone_N")] == 0.0
    assert x[names.index("holding")] == 0.0
    act(w, GRIP)
    assert w.observe()[0, 0, names.index("holding")] == 1.0
    w = world([[0.2, 0.5]], [], zone_sensor="inverse_square")
    assert w.observe()[0, 0, 22 + E] == pytest.approx(D_MIN2 / 0.3 ** 2)


def test_recurrent_inputs_are_the_previous_outputs():
    w = world([[0.2, 0.2]], [])
    assert w.observe()[0, 0, 19:22].tolist() == [0.0, 0.0, 0.0]
    act(w, [0.7, 0.2, 0.1])
    assert w.observe()[0, 0, 19:22].tolist() == [0.7, 0.2, 0.1]


def test_grip_range_is_edge_to_edge():
    w = world([[0.3, 0.3]], [[0.3175, 0.3]])                     # centres 0.0175 apart
    act(w, GRIP)
    assert w.holding[0, 0] == 0
    w = world([[0.3, 0.3]], [[0.3185, 0.3]])                     # 0.0185 > 0.018
    act(w, GRIP)
    assert w.holding[0, 0] == -1
    assert w.grips.sum() == 0


def test_gripping_again_releases_and_grips_are_logged_for_the_metric():
    w = world([[0.3, 0.3]], [[0.31, 0.3], [0.8, 0.8], [0.9, 0.9], [0.1, 0.9], [0.9, 0.1],
                             [0.3, 0.315]])
    act(w, GRIP)                      # A (nearer)
    act(w, move(0.0, 0.01))           # carries A along
    act(w, GRIP)                      # release
    assert w.holding[0, 0] == -1
    act(w, move(0.0, -0.006))         # B now nearest at 0.0152, A at 0.0117... move closer to B
    act(w, GRIP)
    kind = w.btype[w.holding[0, 0]]
    assert w.grips[0, 0].sum() == 2 and w.switches[0, 0] == (1 if kind == 1 else 0)


def test_several_robots_hold_one_block_and_carry_it_by_their_mean_step():
    w = world([[0.3, 0.3], [0.31, 0.315]], [[0.31, 0.3]])
    act(w, GRIP, GRIP)
    assert w.holding[0].tolist() == [0, 0]
    act(w, move(0.01, 0.0), move(0.0, 0.01))
    assert w.rpos[0, 0] == pytest.approx([0.305, 0.305])
    assert w.rpos[0, 1] == pytest.approx([0.315, 0.32])
    assert w.bpos[0, 0] == pytest.approx([0.315, 0.305])
    act(w, move(-0.01, 0.0), GRIP)    # a releasing robot no longer pulls the block
    assert w.holding[0].tolist() == [0, -1]
    assert w.bpos[0, 0] == pytest.approx([0.305, 0.305])
    assert w.rpos[0, 1] == pytest.approx([0.315, 0.32])


def test_a_holder_that_grips_this_step_adds_zero_to_the_mean():
    w = world([[0.3, 0.3], [0.31, 0.315]], [[0.31, 0.3]])
    act(w, GRIP, STAY)
    act(w, move(0.02, 0.0), GRIP)     # robot 1 joins: it adds 0, the group moves 0.01
    assert w.bpos[0, 0] == pytest.approx([0.32, 0.3])


def test_a_robot_that_does_not_act_neither_grips_nor_moves_even_under_noise():
    w = world([[0.3, 0.3], [0.31, 0.315], [0.7, 0.7]], [[0.31, 0.3]], motor_noise=0.005)
    w.step(np.array([[GRIP, GRIP, STAY]]), np.array([[False, True, True]]))
    assert w.holding[0].tolist() == [-1, 0, -1] and w.last_actions[0, 0] == -1
    start = w.rpos[0, :2].copy()
    for _ in range(5):
        w.step(np.array([[STAY, STAY, STAY]]), np.array([[False, False, True]]))
    assert np.array_equal(w.rpos[0, :2], start) and np.array_equal(w.bpos[0, 0], [0.31, 0.3])
    assert not np.array_equal(w.rpos[0, 2], [0.7, 0.7])            # the noise is on
    w.step(np.array([[GRIP, STAY, STAY]]))                            # robot 0 co-holds now
    assert w.holding[0].tolist() == [0, 0, -1]
    block, robot0 = w.bpos[0, 0].copy(), w.rpos[0, 0].copy()
    w.step(np.array([[STAY, move(0.01, 0.0), STAY]]), np.array([[False, True, True]]))
    step = w.bpos[0, 0] - block                                       # robot 1 carries both
    assert step[0] == pytest.approx(0.005, abs=0.004)
    assert w.rpos[0, 0] - robot0 == pytest.approx(step)


def env10_scene():
    """Env 10 (CBBBBBBBBB): the C block (index 9) and three B blocks in the zone, 4 robots."""
    blocks = np.full((10, 2), 0.9)
    blocks[:, 0] = np.linspace(0.05, 0.95, 10)
    blocks[0] = [0.5, 0.47]
    blocks[1] = [0.53, 0.5]
    blocks[9] = [0.47, 0.5]
    robots = [[0.46, 0.49], [0.53, 0.515], [0.545, 0.5], [0.53, 0.485]]
    return world(robots, blocks, env=10)


def test_joins_need_one_two_and_three_robots_and_the_seed_counts():
    w = env10_scene()
    act(w, GRIP, STAY, STAY, STAY)              # robot 0 grips C inside the zone: the seed
    assert w.connected[0, 9] and w.hi[0] == 1 and w.holding[0, 0] == -1
    decay = 1 - 0.9 * (1 / 3000)
    assert w.reward[0, 0] == 10.0 and w.fitness[0, 0] == pytest.approx(10.0 * decay)
    act(w, STAY, GRIP, STAY, STAY)              # one robot on B: B-C needs two
    assert not w.connected[0, 1]
    act(w, STAY, STAY, GRIP, STAY)              # a second holder: joined, 5 shared
    assert w.connected[0, 1] and w.hi[0] == 2
    assert w.reward[0, 1] == w.reward[0, 2] == 2.5
    assert (w.holding[0] == -1).all()
    assert w.connect_time[0, :2].tolist() == [1, 3]


def test_a_connected_block_leaves_the_arena():
    w = env10_scene()
    act(w, GRIP, STAY, STAY, STAY)
    assert w.observe()[0, 0, 8:12].sum() == 0.0  # the C block is no longer sensed
    act(w, GRIP, STAY, STAY, STAY)               # nothing to grip there
    assert w.holding[0, 0] == -1


def test_bb_join_needs_three_robots():
    w = env10_scene()
    w.hi[0] = 2  # pretend C and one B are built: the next B joins a B
    w.connected[0, 9] = True
    act(w, STAY, GRIP, GRIP, STAY)
    assert not w.connected[0, 1]
    act(w, STAY, STAY, STAY, GRIP)
    assert w.connected[0, 1] and w.reward[0, 1] == pytest.approx(5 / 3)


def test_require_push_counts_only_holders_that_moved():
    w = env10_scene()
    w.p = w.p.replace(require_push=True)
    act(w, GRIP, STAY, STAY, STAY)               # the seed needs a push: gripping is no push
    assert not w.connected[0, 9]
    act(w, STAY, STAY, STAY, STAY)               # a move of zero length is no push either
    assert not w.connected[0, 9]
    act(w, move(0.001, 0.0), STAY, STAY, STAY)
    assert w.connected[0, 9]


def test_require_push_a_holder_blocked_by_a_collision_does_not_push():
    # robot 0 holds the seed C inside the zone and pushes into robot 1, which stands still
    w = world([[0.48, 0.5], [0.5, 0.5]], np.r_[np.c_[np.linspace(0.05, 0.95, 9),
                                                     np.full(9, 0.9)], [[0.47, 0.505]]],
              env=10, require_push=True)
    act(w, GRIP, STAY)
    assert w.holding[0, 0] == 9 and not w.connected[0, 9]
    act(w, move(0.01, 0.0), STAY)                # blocked: no step, no push
    assert w.rpos[0, 0] == pytest.approx([0.48, 0.5]) and not w.connected[0, 9]
    act(w, move(-0.001, 0.0), STAY)              # a step away does push
    assert w.connected[0, 9]


def test_walls_clamp_robots_and_carried_blocks():
    w = world([[0.015, 0.5]], [])
    act(w, move(-0.02, 0.0))
    assert w.rpos[0, 0, 0] == pytest.approx(0.01)
    w = world([[0.03, 0.5]], [[0.015, 0.5]])    # block on the wall side of the robot
    act(w, GRIP)
    act(w, move(-0.02, 0.01))
    assert w.bpos[0, 0] == pytest.approx([0.005, 0.51])  # stopped by the block, not the robot
    assert w.rpos[0, 0] == pytest.approx([0.02, 0.51])


def test_torus_wraps_positions_and_sensing():
    w = world([[0.995, 0.5]], [[0.02, 0.5]], walls="torus")
    assert w.observe()[0, 0, 2] == pytest.approx(D_MIN2 / 0.025 ** 2)  # east, across the seam
    act(w, move(0.01, 0.0))
    assert w.rpos[0, 0, 0] == pytest.approx(0.005)


def test_robot_collisions_block_a_move_and_allow_moving_apart():
    w = world([[0.3, 0.3], [0.325, 0.3]], [])
    act(w, move(0.01, 0.0), STAY)
    assert w.rpos[0, 0, 0] == 0.3                # would overlap: stays
    w = world([[0.3, 0.3], [0.325, 0.3]], [], robot_collisions=False)
    act(w, move(0.01, 0.0), STAY)
    assert w.rpos[0, 0, 0] == pytest.approx(0.31)
    w = world([[0.3, 0.3], [0.31, 0.3]], [])     # already overlapping
    act(w, move(-0.005, 0.0), STAY)
    assert w.rpos[0, 0, 0] == pytest.approx(0.295)
    w = world([[0.3, 0.3], [0.345, 0.3]], [])    # both move into the same spot
    act(w, move(0.0125, 0.0), move(-0.0125, 0.0))
    assert w.rpos[0, :, 0].tolist() == [0.3, 0.345]


def test_delivery_credit_is_paid_once_and_never_reported():
    blocks = [[0.4, 0.5], [0.9, 0.9], [0.1, 0.1], [0.1, 0.9], [0.9, 0.1], [0.405, 0.512]]
    w = world([[0.4, 0.51]], blocks, delivery_credit=0.5)
    act(w, GRIP)                                  # grips B (index 5, nearer) outside the zone
    assert w.holding[0, 0] == 5
    for _ in range(3):
        act(w, move(0.02, 0.0))
    credit = 0.5 * 5 * (1 - 0.9 * 4 / 3000)        # entered the zone at iteration 4
    assert w.shaping[0, 0] == pytest.approx(credit)
    act(w, move(0.001, 0.0))
    assert w.shaping[0, 0] == pytest.approx(credit)
    assert w.team_fitness()[0] == 0.0 and w.reward.sum() == 0.0


def test_unit_heading_moves_at_full_speed():
    w = world([[0.3, 0.3]], [], move_mode="unit_heading")
    act(w, [0.6, 0.5, 0.0])
    assert w.rpos[0, 0] == pytest.approx([0.34, 0.3])


def test_the_highest_output_is_the_action():
    w = world([[0.3, 0.3]], [[0.31, 0.3]])
    act(w, [0.9, 0.5, 0.8])                        # move wins over grip
    assert w.holding[0, 0] == -1 and w.rpos[0, 0, 0] == pytest.approx(0.316)


def test_a_lifetime_ends_when_the_schema_is_complete():
    w = env10_scene()
    w.hi[0] = 9
    w.connected[0, 9] = True
    act(w, STAY, GRIP, GRIP, GRIP)
    assert w.done[0] and w.steps[0] == 1
    assert w.team_fitness()[0] == pytest.approx((10 + 5) / 55)  # the blocks flagged connected
