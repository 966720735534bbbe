"""The task compiled with Numba: the same rules as :mod:`conevo.task.reference`, fast.

Evolution runs here. Trials run in parallel (``prange``), each a sequence of lifetimes of
``iterations`` steps. A step is the phases of the reference, in its order and with the same
floating-point operations, so both engines agree bit for bit (tested)::

    sense    every robot's inputs from the state at t                 (World.observe)
    think    the networks turn inputs into outputs (needs_thought,     (NetworkPolicy)
             then think for the robots whose inputs changed)
    act      each robot's highest output: a step of its own, or a grip (World.step, .grip)
    move     group steps, walls, collisions; carried blocks follow     (World.move)
             (group_steps, clamp_to_walls, mark_collisions, move)
    connect  delivery credit, then at most one join                    (World.connect)
    record   holding times and co-held blocks                          (end of World.step)

The arrays of one lifetime, for ``R`` robot slots, ``NB`` blocks, ``n`` schema positions,
``I`` inputs and ``M`` lanes (R padded to the SIMD width, :func:`lanes_for`):

* the task: :data:`Task` (the reading's scalars) and the environment's ``btype [NB]`` (block
  types), ``demand [n+1, n+1, 3]`` and ``join [n+1, n+1, 3, 3]`` (:mod:`conevo.task.rules`);
* the world: ``rpos [R, 2]``, ``bpos [NB, 2]``, ``holding [R]`` (block or -1),
  ``connected [NB]``, ``credited [NB]``, ``structure [2]`` (lo, hi), ``prev_out [R, 3]``,
  ``last_grip [R]``, ``moved [R]``, ``own [R, 2]`` (each robot's own step);
* the team's networks: a :data:`DenseBatch` or a :data:`Graph`, and :data:`Mind`, the inputs
  ``xt [I, M]`` (robots innermost), the outputs ``out [3, M]`` and their working memory;
* the logs: ``grips [R, 3]`` (grips of A, B, C), ``switches [R]``, ``hold_steps [R, 3]``
  (steps holding A, B, C); ``robot_log [R, 4]`` (fitness, reward, shaping, cooperative
  joins), ``join_log [n, 4]`` (iteration, robots required, holders and block of each join),
  ``tally [3]`` (co-held block-steps, rewards of cooperative joins, network evaluations).

Arrays travel as arguments, one per quantity, and the scalars in :data:`Task`; ``lifetime``
unpacks the named groups once. Numba counts references to arrays with atomic instructions
wherever LLVM cannot prove a pair of them redundant, and that cost about a fifth of the
step (docs/performance.md, ``scripts/engine_refcounts.py``). So every function that runs
each step is called from ``lifetime`` itself and calls no compiled function that is not
inlined (only scalar helpers are), takes no view or slice of an array, and lets no array
die right after a first loop when the others live on: under those rules the pruning
removes every count (tested). Measured earlier on this code: the per-block scratch packed
as columns of one array, 12 % slower; a robot's hidden units as a strided column, 15 %.

Exact savings, both tested against the reference:

* a robot whose inputs are bit for bit those of its previous step, with a network that was at
  a fixed point there (always, for the stateless dense network; for a recurrent graph, when no
  node changed), would compute the same outputs again: its evaluation is skipped
  (``Mind.stable``). Robots far from every object see the same inputs for long stretches;
* without motor noise, a step that changed nothing (no network had new inputs, no robot moved
  or gripped, no block was credited or joined) would repeat for ever: the lifetime ends there,
  with the logs of the steps it skips (:func:`lifetime`).
"""

from __future__ import annotations

import math
import time
from collections import namedtuple

import numba
import numpy as np
from numba import prange
from numba.extending import overload

from conevo.networks import DenseNets, GraphNets
from conevo.networks.dense import dense_forward_members, lanes_for
from conevo.networks.graph import graph_forward_members
from conevo.task.environments import Environment
from conevo.task.inputs import DEMAND, EXTRA, GRIP, MOVE_Y, PREV_OUT, ROBOT, E, N, S, W, check_batch
from conevo.task.noise import NOISE_ROBOT_STRIDE, gaussian
from conevo.task.outcome import Outcome, empty_outcome
from conevo.task.params import TaskParams
from conevo.task.rules import rule_tables
from conevo.task.trials import Trials
from conevo.validation import InputError

Task = namedtuple("Task", [
    "iterations", "range2", "d_min2", "reach2", "robot_r", "block_r", "d_max", "zone_x",
    "zone_y", "zone_r2", "time_decay", "torus", "unit_heading", "collisions", "require_push",
    "wall_sensing", "holding_input", "zone_sensor", "motor_noise", "delivery_credit",
    "full_credit", "r_max", "length", "reward_a", "reward_b", "reward_c",
    "structure_visible", "group_sum",
])
#: The networks as the compiled code reads them, one tuple type per kind.
DenseBatch = namedtuple("DenseBatch", ["w_in", "b_hid", "w_out", "b_out", "slope"])
Graph = namedtuple("Graph", ["order", "n_compute", "in_start", "in_src", "in_w", "slope",
                             "n_pool"])
#: The team's networks at work: inputs ``xt`` and their previous values ``x_prev [I, M]``,
#: ``stable [M]`` (the last evaluation was a fixed point), ``changed [M]`` (needs evaluating
#: now), outputs ``out [3, M]``, ``work`` (hidden units or graph activations).
Mind = namedtuple("Mind", ["xt", "x_prev", "stable", "changed", "out", "work"])

ZONE_NONE, ZONE_INVERSE, ZONE_BINARY = 0, 1, 2
_ZONE_CODES = {"none": ZONE_NONE, "inverse_square": ZONE_INVERSE, "binary": ZONE_BINARY}
#: Columns of the logs (see the module docstring).
FITNESS, REWARD, SHAPING, COOP_JOINS = 0, 1, 2, 3
JOIN_TIME, JOIN_REQUIRED, JOIN_HOLDERS, JOIN_BLOCK = 0, 1, 2, 3
CO_HOLD, COOP_REWARD, EVALUATIONS = 0, 1, 2


def make_task(params: TaskParams, env: Environment) -> Task:
    """The engine's scalars for ``params`` in ``env``."""
    return Task(
        iterations=int(params.iterations),
        range2=params.sensor_range * params.sensor_range,
        d_min2=params.min_observation_distance * params.min_observation_distance,
        reach2=params.grip_reach * params.grip_reach,
        robot_r=params.robot_radius, block_r=params.block_radius, d_max=params.d_max,
        zone_x=float(params.zone_center[0]), zone_y=float(params.zone_center[1]),
        zone_r2=params.zone_radius * params.zone_radius, time_decay=params.time_decay,
        torus=params.walls == "torus", unit_heading=params.move_mode == "unit_heading",
        collisions=params.robot_collisions, require_push=params.require_push,
        wall_sensing=params.wall_sensing, holding_input=params.holding_input,
        zone_sensor=_ZONE_CODES[params.zone_sensor], motor_noise=float(params.motor_noise),
        delivery_credit=float(params.delivery_credit),
        full_credit=params.cooperator_credit == "full", r_max=env.r_max,
        length=len(env.schema), reward_a=float(params.rewards[0]),
        reward_b=float(params.rewards[1]), reward_c=float(params.rewards[2]),
        structure_visible=params.structure_visible, group_sum=params.group_motion == "sum",
    )


@numba.njit(cache=True, error_model="numpy", inline="always")
def _reward(task, kind):
    """The reward of a block of type ``kind`` (0 = A, 1 = B, 2 = C; Table III)."""
    if kind == 0:
        return task.reward_a
    return task.reward_b if kind == 1 else task.reward_c


# ---------------------------------------------------------------------- geometry
@numba.njit(cache=True, error_model="numpy", inline="always")
def _delta(torus, ax, ay, bx, by):
    """Offset from a to b (the shortest way round on a torus)."""
    dx = bx - ax
    dy = by - ay
    if torus:  # np.floor keeps a float: math.floor's integer would split a vector loop apart
        dx = dx - np.floor(dx + 0.5)
        dy = dy - np.floor(dy + 0.5)
    return dx, dy


@numba.njit(cache=True, error_model="numpy", inline="always")
def _dist2(torus, ax, ay, bx, by):
    dx, dy = _delta(torus, ax, ay, bx, by)
    return dx * dx + dy * dy


@numba.njit(cache=True, error_model="numpy", inline="always")
def _quadrant(dx, dy):
    """E = (-45, 45] degrees, N = (45, 135], W = (135, 225], S = (225, 315]; (0, 0) is E."""
    if dx > 0 and -dx < dy and dy <= dx:
        return E
    if dy > 0 and -dy <= dx and dx < dy:
        return N
    if dx < 0 and dx <= dy and dy < -dx:
        return W
    if dy < 0 and dy < dx and dx <= -dy:
        return S
    return E


@numba.njit(cache=True, error_model="numpy", inline="always")
def _value(d2, d_min2):
    """d_min^2 / max(d2, d_min^2); the caller writes 0 when nothing is seen."""
    return d_min2 / max(d2, d_min2)


# ---------------------------------------------------------------------- (1) sense
@numba.njit(cache=True, error_model="numpy")
def sense(task, n, rpos, bpos, btype, holding, connected, demand, prev_out, xt, buf, near):
    """Inputs of every robot from the state at t (decisions C1-C7), into ``xt [I, M]``.

    ``demand [3]`` is this step's row of the demand table; ``buf [3 + R, M]`` (x, y, squared
    distance per lane, then the squared distances between robots) and ``near [R, 4]`` are
    scratch. The distances from one object to every robot are computed in one pass over the
    lanes; only the few objects within sensor range are then looked at one by one. The
    distances between robots stay in ``buf`` (row ``3 + j``, lane m: from robot m to robot
    j), where :func:`mark_collisions` finds the robots too far apart to touch.
    """
    xt[:, :] = 0.0
    for m in range(n):
        buf[0, m] = rpos[m, 0]
        buf[1, m] = rpos[m, 1]
    for b in range(bpos.shape[0]):
        if connected[b] and not task.structure_visible:
            continue
        bx = bpos[b, 0]
        by = bpos[b, 1]
        for m in range(xt.shape[1]):
            buf[2, m] = _dist2(task.torus, buf[0, m], buf[1, m], bx, by)
        for m in range(n):
            if buf[2, m] <= task.range2 and holding[m] != b:
                dx, dy = _delta(task.torus, buf[0, m], buf[1, m], bx, by)
                slot = 4 * btype[b] + _quadrant(dx, dy)
                v = _value(buf[2, m], task.d_min2)
                if v > xt[slot, m]:  # the value falls with distance: the nearest is largest
                    xt[slot, m] = v
    near[:, :] = np.inf
    for j in range(n):
        ox = buf[0, j]
        oy = buf[1, j]
        for m in range(xt.shape[1]):
            buf[3 + j, m] = _dist2(task.torus, buf[0, m], buf[1, m], ox, oy)
        for m in range(n):
            if buf[3 + j, m] <= task.range2 and m != j:
                dx, dy = _delta(task.torus, buf[0, m], buf[1, m], ox, oy)
                q = _quadrant(dx, dy)
                if buf[3 + j, m] < near[m, q]:
                    near[m, q] = buf[3 + j, m]
    for m in range(n):
        if task.wall_sensing:
            walls = (1.0 - buf[1, m], buf[1, m], 1.0 - buf[0, m], buf[0, m])  # N, S, E, W
            for q in range(4):
                w2 = walls[q] * walls[q]
                if w2 <= task.range2 and w2 < near[m, q]:
                    near[m, q] = w2
        for q in range(4):
            if near[m, q] < np.inf:
                xt[ROBOT + q, m] = _value(near[m, q], task.d_min2)
        for k in range(3):
            xt[DEMAND + k, m] = demand[k]
            xt[PREV_OUT + k, m] = prev_out[m, k]
        col = EXTRA
        if task.holding_input:
            xt[col, m] = 1.0 if holding[m] >= 0 else 0.0
            col += 1
        if task.zone_sensor != ZONE_NONE:
            dx, dy = _delta(task.torus, buf[0, m], buf[1, m], task.zone_x, task.zone_y)
            q = _quadrant(dx, dy)
            if task.zone_sensor == ZONE_BINARY:
                xt[col + q, m] = 1.0
            else:
                xt[col + q, m] = _value(dx * dx + dy * dy, task.d_min2)


# ---------------------------------------------------------------------- (2) think
@numba.njit(cache=True, error_model="numpy")
def needs_thought(xt, x_prev, stable, changed, n):
    """Mark in ``changed`` the robots whose inputs or state changed; return how many.

    The others would compute what they computed last step (see the module docstring). The
    inputs are compared and copied an input row at a time, across the team's ``n`` robots,
    so that each row is one loop LLVM can vectorise: copying an input equal to the stored
    one changes nothing the test can see (equal values compare equal whatever their bits).
    """
    for m in range(n):
        changed[m] = not stable[m]
    for i in range(xt.shape[0]):
        for m in range(n):
            changed[m] |= xt[i, m] != x_prev[i, m]
            x_prev[i, m] = xt[i, m]
    count = 0
    for m in range(n):
        count += changed[m]
    return count


def think(nets, rows, n, due, xt, stable, out, work):
    """The networks' step for the robots marked in ``due``: :func:`dense_forward_members`
    or :func:`graph_forward_members`, by the batch's kind (compiled code picks the function
    from the tuple type, once, when it compiles, and calls it directly)."""
    (dense_forward_members if isinstance(nets, DenseBatch) else graph_forward_members)(
        nets, rows, n, due, xt, stable, out, work)


@overload(think, jit_options={"cache": True, "error_model": "numpy"})
def _think_of_kind(nets, rows, n, due, xt, stable, out, work):
    return (dense_forward_members if nets.instance_class is DenseBatch
            else graph_forward_members).py_func


# ---------------------------------------------------------------------- (3) act
@numba.njit(cache=True, error_model="numpy", inline="always")
def own_step(task, out_x, out_y, key, t, i):
    """Robot ``i``'s own step at iteration ``t`` from its outputs MO-0, MO-1 (D3, N3)."""
    vx = out_x - 0.5
    vy = out_y - 0.5
    if task.unit_heading:
        norm = math.sqrt(vx * vx + vy * vy)
        if norm > 0:
            dx = (vx / norm) * task.d_max
            dy = (vy / norm) * task.d_max
        else:
            dx = 0.0
            dy = 0.0
    else:
        dx = task.d_max * vx
        dy = task.d_max * vy
    if task.motor_noise > 0:
        base = (np.uint64(t - 1) * np.uint64(NOISE_ROBOT_STRIDE) + np.uint64(i)) * np.uint64(2)
        dx = dx + task.motor_noise * gaussian(key, base)
        dy = dy + task.motor_noise * gaussian(key, base + np.uint64(1))
    return dx, dy


@numba.njit(cache=True, error_model="numpy")
def decide(task, n, out, t, key, prev_out, moved, own, gripping):
    """Each robot's highest output wins (decisions D2): ``gripping[i]``, or its own step."""
    for i in range(n):
        action = 0
        if out[MOVE_Y, i] > out[0, i]:
            action = MOVE_Y
        if out[GRIP, i] > out[action, i]:
            action = GRIP
        for k in range(3):
            prev_out[i, k] = out[k, i]
        gripping[i] = action == GRIP
        moved[i] = action != GRIP
        if action == GRIP:
            own[i, 0] = 0.0
            own[i, 1] = 0.0
        else:
            own[i, 0], own[i, 1] = own_step(task, out[0, i], out[1, i], key, t, i)


@numba.njit(cache=True, error_model="numpy")
def grip(task, n, gripping, rpos, bpos, btype, holding, connected, last_grip, grips,
         switches):
    """Robots that grip release their block, or take the nearest one in reach (D4, J1).

    A block may be held by any number of robots, so the order in which they grip does not
    matter; each successful grip is logged for the specialisation metric. Returns whether
    any robot took or let go of a block.
    """
    changed = False
    for i in range(n):
        if not gripping[i]:
            continue
        if holding[i] >= 0:
            holding[i] = -1
            changed = True
            continue
        best = -1
        best2 = np.inf
        for b in range(bpos.shape[0]):
            if connected[b]:
                continue
            d2 = _dist2(task.torus, rpos[i, 0], rpos[i, 1], bpos[b, 0], bpos[b, 1])
            if d2 <= task.reach2 and d2 < best2:
                best2 = d2
                best = b
        if best >= 0:
            holding[i] = best
            kind = btype[best]
            grips[i, kind] += 1
            if last_grip[i] >= 0 and last_grip[i] != kind:
                switches[i] += 1
            last_grip[i] = kind
            changed = True
    return changed


# ---------------------------------------------------------------------- (4) move
@numba.njit(cache=True, error_model="numpy")
def group_steps(task, n, holding, own, step, total, count):
    """The step of every robot: its own, or its block's holders' mean step (decisions D5) or,
    with ``group_motion = "sum"``, their summed step up to d_max per axis (P3).

    ``total [NB, 2]`` and ``count [NB]`` gather the holders' steps of each held block.
    """
    for i in range(n):
        b = holding[i]
        if b >= 0:
            total[b, 0] = 0.0
            total[b, 1] = 0.0
            count[b] = 0.0
    for i in range(n):
        b = holding[i]
        if b >= 0:
            total[b, 0] += own[i, 0]
            total[b, 1] += own[i, 1]
            count[b] += 1.0
    for i in range(n):
        b = holding[i]
        if b >= 0 and task.group_sum:
            step[i, 0] = min(max(total[b, 0], -task.d_max), task.d_max)
            step[i, 1] = min(max(total[b, 1], -task.d_max), task.d_max)
        elif b >= 0:
            c = max(count[b], 1.0)
            step[i, 0] = total[b, 0] / c
            step[i, 1] = total[b, 1] / c
        else:
            step[i, 0] = own[i, 0]
            step[i, 1] = own[i, 1]


@numba.njit(cache=True, error_model="numpy")
def clamp_to_walls(task, n, rpos, bpos, holding, step):
    """Cut each group's step so that its robots and block stay inside (decisions B1).

    A holder's limits per axis are those of its block and of every robot holding it, in
    robot order, found afresh for each holder (a group has at most three). One loop nest
    with no scratch array lets LLVM prune every reference count of the function
    (docs/performance.md)."""
    r = task.robot_r
    h = task.block_r
    for i in range(n):
        b = holding[i]
        for a in range(2):
            if b >= 0:
                lo = h - bpos[b, a]
                hi = (1.0 - h) - bpos[b, a]
                for j in range(n):
                    if holding[j] == b:
                        lo = max(lo, r - rpos[j, a])
                        hi = min(hi, (1.0 - r) - rpos[j, a])
            else:
                lo = r - rpos[i, a]
                hi = (1.0 - r) - rpos[i, a]
            step[i, a] = min(max(step[i, a], lo), hi)


@numba.njit(cache=True, error_model="numpy")
def mark_collisions(task, n, rpos, holding, step, blocked_b, blocked_r, buf):
    """Mark in ``blocked_r`` each robot whose new disc would overlap another's old or new
    one, and in ``blocked_b`` the blocks they hold: they stay, with their groups (decisions
    B6; :func:`move`); robots that already overlap may move apart. ``buf`` holds the
    squared distances between the robots as :func:`sense` found them this step (no robot
    has moved since)."""
    r = task.robot_r
    limit = 4 * r * r
    # robots further apart than ``reach`` cannot touch after this step, each having moved at
    # most ``longest``: skip them (the margin is far above rounding error, so no decision
    # changes)
    longest = 0.0
    for i in range(n):
        longest = max(longest, abs(step[i, 0]) + abs(step[i, 1]))
    reach = 2 * r + 2 * longest + 1e-9
    reach2 = reach * reach
    for i in range(n):
        b = holding[i]
        if b >= 0:
            blocked_b[b] = False
    for i in range(n):
        nx = rpos[i, 0] + step[i, 0]
        ny = rpos[i, 1] + step[i, 1]
        clash = False
        for j in range(n):
            if buf[3 + j, i] > reach2 or j == i or (holding[i] >= 0 and holding[i] == holding[j]):
                continue
            dx, dy = _delta(task.torus, rpos[i, 0], rpos[i, 1], rpos[j, 0], rpos[j, 1])
            bound2 = min(limit, dx * dx + dy * dy)
            if _dist2(task.torus, nx, ny, rpos[j, 0], rpos[j, 1]) < bound2 or _dist2(
                    task.torus, nx, ny, rpos[j, 0] + step[j, 0],
                    rpos[j, 1] + step[j, 1]) < bound2:
                clash = True
                break
        blocked_r[i] = clash
        if clash and holding[i] >= 0:
            blocked_b[holding[i]] = True


@numba.njit(cache=True, error_model="numpy")
def move(task, n, rpos, bpos, holding, step, count, blocked_b, blocked_r):
    """Move robots and carried blocks by ``step`` (decisions D5, N4), once the group steps
    and walls have set it (:func:`group_steps`, :func:`clamp_to_walls`); a robot that
    :func:`mark_collisions` marked, or whose group it marked, stays. Only held blocks move.
    Returns whether any robot (and so any block) moved.
    """
    for i in range(n):
        b = holding[i]
        if (b >= 0 and blocked_b[b]) or (b < 0 and blocked_r[i]):
            step[i, 0] = 0.0
            step[i, 1] = 0.0
    moving = False
    for i in range(n):
        if step[i, 0] != 0.0 or step[i, 1] != 0.0:
            moving = True
        rpos[i, 0] = rpos[i, 0] + step[i, 0]
        rpos[i, 1] = rpos[i, 1] + step[i, 1]
        if task.torus:
            rpos[i, 0] = rpos[i, 0] - np.floor(rpos[i, 0])
            rpos[i, 1] = rpos[i, 1] - np.floor(rpos[i, 1])
    # every holder of a block has the same step: move each held block once, by it
    for i in range(n):
        b = holding[i]
        if b >= 0 and count[b] > 0.0:
            bpos[b, 0] = bpos[b, 0] + step[i, 0]
            bpos[b, 1] = bpos[b, 1] + step[i, 1]
            if task.torus:
                bpos[b, 0] = bpos[b, 0] - np.floor(bpos[b, 0])
                bpos[b, 1] = bpos[b, 1] - np.floor(bpos[b, 1])
            count[b] = 0.0
    return moving


# ---------------------------------------------------------------------- (5) connect
@numba.njit(cache=True, error_model="numpy")
def joining_block(task, t, n, bpos, btype, join, holding, moved, connected, credited,
                  structure, robot_log):
    """Pay delivery credit to held blocks arriving in the zone (decisions N8); return the
    block that joins this step (most pushing holders, then the lowest id) or -1 (E4), and
    whether any credit was paid."""
    decay = 1.0 - task.time_decay * (t / task.iterations)
    lo, hi = structure[0], structure[1]
    nb = bpos.shape[0]
    best = -1
    best_score = -1
    paid = False
    for b in range(nb):
        if connected[b]:
            continue
        holders = 0
        pushing = 0
        for i in range(n):
            if holding[i] == b:
                holders += 1
                if moved[i]:
                    pushing += 1
        if holders == 0:
            continue
        if _dist2(task.torus, bpos[b, 0], bpos[b, 1], task.zone_x, task.zone_y) > task.zone_r2:
            continue
        share = 1.0 if task.full_credit else 1.0 / holders
        if task.delivery_credit > 0 and not credited[b]:
            value = task.delivery_credit * (_reward(task, btype[b]) * decay)
            for i in range(n):
                if holding[i] == b:
                    robot_log[i, SHAPING] += value * share
            credited[b] = True
            paid = True
        need = join[lo, hi, btype[b], 2]
        if not task.require_push:
            pushing = holders
        if need > 0 and pushing >= need:
            score = pushing * (nb + 1) + (nb - b)
            if score > best_score:
                best_score = score
                best = b
    return best, paid


@numba.njit(cache=True, error_model="numpy")
def connect(task, t, n, b, btype, join, holding, connected, structure, robot_log, join_log,
            tally):
    """Join block ``b`` (decisions E2-E5, F1-F3): it leaves the arena and frees its holders,
    who share its reward; the join is logged with the robots it required and had. Returns
    True when the schema is complete."""
    decay = 1.0 - task.time_decay * (t / task.iterations)
    lo, hi = structure[0], structure[1]
    holders = 0
    for i in range(n):
        if holding[i] == b:
            holders += 1
    share = 1.0 if task.full_credit else 1.0 / holders
    kind = btype[b]
    value = _reward(task, kind)
    need = join[lo, hi, kind, 2]
    connected[b] = True
    join_log[hi - lo, JOIN_TIME] = t
    join_log[hi - lo, JOIN_REQUIRED] = need
    join_log[hi - lo, JOIN_HOLDERS] = holders
    join_log[hi - lo, JOIN_BLOCK] = b
    if need >= 2:
        tally[COOP_REWARD] += value
    structure[0] = join[lo, hi, kind, 0]
    structure[1] = join[lo, hi, kind, 1]
    for i in range(n):
        if holding[i] == b:
            robot_log[i, FITNESS] += (value * decay) * share
            robot_log[i, REWARD] += value * share
            if need >= 2:
                robot_log[i, COOP_JOINS] += 1.0
            holding[i] = -1
    return structure[1] - structure[0] == task.length


@numba.njit(cache=True, error_model="numpy")
def _pushers(n, step, moved):
    """Only a robot that chose to move and did move pushes (``require_push``, decisions
    E4): a zero step, whether chosen, cut by a wall or blocked, pushes nothing."""
    for i in range(n):
        if step[i, 0] == 0.0 and step[i, 1] == 0.0:
            moved[i] = False


@numba.njit(cache=True, error_model="numpy")
def _any_held(holding, n):
    """Whether any robot holds a block (else nothing can be delivered or joined)."""
    for i in range(n):
        if holding[i] >= 0:
            return True
    return False


# ---------------------------------------------------------------------- (6) record
@numba.njit(cache=True, error_model="numpy")
def record(n, btype, holding, hold_steps, count, tally):
    """Holding time per robot and block type; block-steps with two or more holders
    (``count [NB]`` is the per-block scratch of :func:`move`, zero between steps)."""
    for i in range(n):
        b = holding[i]
        if b >= 0:
            hold_steps[i, btype[b]] += 1
            count[b] += 1.0
    for i in range(n):
        b = holding[i]
        if b >= 0:
            if count[b] >= 2.0:
                tally[CO_HOLD] += 1.0
            count[b] = 0.0


@numba.njit(cache=True, error_model="numpy")
def record_idle(n, btype, holding, hold_steps, count, tally, steps):
    """What :func:`record` would log over ``steps`` more steps of a world that stands still."""
    for i in range(n):
        b = holding[i]
        if b >= 0:
            hold_steps[i, btype[b]] += steps
            count[b] += 1.0
    for i in range(n):
        b = holding[i]
        if b >= 0:
            if count[b] >= 2.0:
                tally[CO_HOLD] += steps
            count[b] = 0.0


# ---------------------------------------------------------------------- lifetimes
@numba.njit(cache=True, error_model="numpy")
def _demand_row(demand, structure, wanted):
    """Copy the demand table's row for the structure ``(lo, hi)`` into ``wanted [3]``
    (a copy, not a view: a view taken every step would cost a reference count each)."""
    for k in range(3):
        wanted[k] = demand[structure[0], structure[1], k]


@numba.njit(cache=True, error_model="numpy")
def lifetime(task, env, nets, rows, n, start, mind, logs):
    """One lifetime of one trial, phase by phase; returns the iterations it ran.

    Without motor noise a step in which no network had new inputs, no robot moved, gripped
    or let go and no block was credited or joined leaves the world as it found it, so every
    later step would repeat it exactly: the lifetime then ends at once with the logs of
    those steps (the holding times and co-held block-steps they would add).

    ``env`` is ``(btype, demand, join)``, ``start`` ``(robots, blocks, noise key)`` and
    ``logs`` ``(grips, switches, hold_steps, robot_log, join_log, tally)``, filled in place.
    """
    btype, demand, join = env
    robots, blocks, key = start
    grips, switches, hold_steps, robot_log, join_log, tally = logs
    xt, x_prev, stable, changed, out, work = mind
    r_slots, nb, lanes = robots.shape[0], blocks.shape[0], xt.shape[1]
    # the world
    rpos = robots.copy()
    bpos = blocks.copy()
    holding = np.full(r_slots, -1, np.int64)
    connected = np.zeros(nb, np.bool_)
    credited = np.zeros(nb, np.bool_)
    structure = np.zeros(2, np.int64)
    prev_out = np.zeros((r_slots, 3))
    last_grip = np.full(r_slots, -1, np.int64)
    moved = np.zeros(r_slots, np.bool_)
    own = np.zeros((r_slots, 2))
    # scratch
    buf = np.zeros((3 + r_slots, lanes))
    near = np.zeros((r_slots, 4))
    gripping = np.zeros(r_slots, np.bool_)
    step = np.zeros((r_slots, 2))
    total = np.zeros((nb, 2))
    count = np.zeros(nb)
    blocked_b = np.zeros(nb, np.bool_)
    blocked_r = np.zeros(r_slots, np.bool_)
    wanted = np.zeros(3)  # the demand row of the structure, renewed at each join
    _demand_row(demand, structure, wanted)
    for t in range(1, task.iterations + 1):
        sense(task, n, rpos, bpos, btype, holding, connected, wanted, prev_out, xt, buf,
              near)
        thought = needs_thought(xt, x_prev, stable, changed, n)
        if thought > 0:
            think(nets, rows, n, changed, xt, stable, out, work)
        tally[EVALUATIONS] += thought
        decide(task, n, out, t, key, prev_out, moved, own, gripping)
        gripped = grip(task, n, gripping, rpos, bpos, btype, holding, connected, last_grip,
                       grips, switches)
        group_steps(task, n, holding, own, step, total, count)
        if not task.torus:
            clamp_to_walls(task, n, rpos, bpos, holding, step)
        if task.collisions:
            mark_collisions(task, n, rpos, holding, step, blocked_b, blocked_r, buf)
        moving = move(task, n, rpos, bpos, holding, step, count, blocked_b, blocked_r)
        _pushers(n, step, moved)
        done = False
        event = False
        if _any_held(holding, n):
            b, event = joining_block(task, t, n, bpos, btype, join, holding, moved, connected,
                                     credited, structure, robot_log)
            if b >= 0:
                event = True
                done = connect(task, t, n, b, btype, join, holding, connected, structure,
                               robot_log, join_log, tally)
                _demand_row(demand, structure, wanted)
        record(n, btype, holding, hold_steps, count, tally)
        if done:
            return t
        if task.motor_noise == 0 and thought == 0 and not (gripped or moving or event):
            record_idle(n, btype, holding, hold_steps, count, tally, task.iterations - t)
            return task.iterations
    return task.iterations


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _simulate(task, env, nets, trials, out, shapes):
    """Every lifetime of every trial, trials in parallel, into the Outcome arrays ``out``.

    ``nets`` is a :data:`DenseBatch` or a :data:`Graph`, each compiled into its own path;
    ``shapes`` holds the shape of the network's working memory and the number of inputs.
    """
    team, robots, blocks, keys = trials
    # Outcome.arrays(), in the order of outcome.LAYOUT
    (fitness, reward, shaping, team_fitness, grips, switches, hold_steps, connections,
     connect_time, connect_required, connect_holders, co_hold_steps, cooperative_fitness,
     robot_coop, evaluations, steps) = out
    work_rows, work_cols, n_inputs = shapes
    btype = env[0]
    n_trials, lifetimes = keys.shape
    r_slots = team.shape[1]
    length = connect_time.shape[2]
    lanes = lanes_for(r_slots)
    for trial in prange(n_trials):
        n = 0
        while n < r_slots and team[trial, n] >= 0:
            n += 1
        rows = team[trial]
        for life in range(lifetimes):
            mind = Mind(np.zeros((n_inputs, lanes)), np.zeros((n_inputs, lanes)),
                        np.zeros(lanes, np.bool_), np.zeros(lanes, np.bool_),
                        np.zeros((3, lanes)), np.zeros((work_rows, work_cols)))
            logs = (grips[trial, life], switches[trial, life], hold_steps[trial, life],
                    np.zeros((r_slots, 4)), np.zeros((length, 4), np.int64), np.zeros(3))
            start = (robots[trial, life], blocks[trial, life], keys[trial, life])
            steps[trial, life] = lifetime(task, env, nets, rows, n, start, mind, logs)
            robot_log, join_log, tally = logs[3], logs[4], logs[5]
            joined = np.zeros(btype.shape[0], np.bool_)
            for m in range(length):
                t = join_log[m, JOIN_TIME]
                if t > 0:
                    connections[trial, life] += 1
                    joined[join_log[m, JOIN_BLOCK]] = True
                    connect_time[trial, life, m] = t
                connect_required[trial, life, m] = join_log[m, JOIN_REQUIRED]
                connect_holders[trial, life, m] = join_log[m, JOIN_HOLDERS]
            got = 0.0
            for b in range(btype.shape[0]):  # in block order, as the reference adds them
                if joined[b]:
                    got += _reward(task, btype[b])
            team_fitness[trial, life] = got / task.r_max
            co_hold_steps[trial, life] = np.int64(tally[CO_HOLD])
            cooperative_fitness[trial, life] = tally[COOP_REWARD] / task.r_max
            evaluations[trial, life] = np.int64(tally[EVALUATIONS])
            for i in range(n):
                fitness[trial, life, i] = robot_log[i, FITNESS] / task.r_max
                reward[trial, life, i] = robot_log[i, REWARD] / task.r_max
                shaping[trial, life, i] = robot_log[i, SHAPING] / task.r_max
                robot_coop[trial, life, i] = np.int64(robot_log[i, COOP_JOINS])


def simulate(params: TaskParams, env: Environment, nets: DenseNets | GraphNets,
             trials: Trials) -> Outcome:
    """Run every lifetime of every trial (compiled, trials in parallel threads)."""
    check_batch(params, env, nets, trials)
    out = empty_outcome(trials.n_trials, trials.lifetimes, trials.slots, len(env.schema),
                        trials.n_robots)
    tables = rule_tables(env, params.build_mode)
    arrays = out.arrays()
    if isinstance(nets, DenseNets):
        if nets.has_context:
            raise InputError("the task runs dense networks without a context layer")
        batch = DenseBatch(nets.w_in, nets.b_hid, nets.w_out, nets.b_out, float(nets.slope))
        # every member's hidden units in one row, their outputs in another
        work = (2, lanes_for(trials.slots) * max(nets.n_hidden, nets.n_outputs))
    else:
        nets = nets.live()  # the nodes no output depends on left out: the same outputs
        batch = Graph(nets.order, nets.n_compute, nets.in_start, nets.in_src, nets.in_w,
                      float(nets.slope), int(nets.n_inputs))
        work = (nets.n_slots + 2, lanes_for(trials.slots))
    _simulate(make_task(params, env), (env.block_types(), tables.demand, tables.join), batch,
              (trials.rows, trials.robots, trials.blocks, trials.keys), arrays,
              (*work, params.n_inputs))
    return out


def threads() -> int:
    """Threads the engine runs trials on (``NUMBA_NUM_THREADS``, default: all cores)."""
    return int(numba.get_num_threads())


def warm_up() -> float:
    """Compile (or load from cache) both kernels; returns the seconds it took."""
    from conevo.task.environments import get_environment
    from conevo.task.scenario import draw_scenarios

    start = time.perf_counter()
    params = TaskParams(iterations=2)
    env = get_environment(1)
    scen = draw_scenarios(params, env, 1, 1, np.random.default_rng(0))
    dense = params.network_layout().assemble(np.zeros((1, 10, 25)))
    simulate(params, env, dense, Trials.build(np.zeros((1, 1), np.int64), scen))
    return time.perf_counter() - start
