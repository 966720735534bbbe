"""The task compiled with Numba: the same rules as :mod:`conevo.task.reference`, fast.

Evolution runs here. Trials run in parallel (``prange``), each a sequence of lifetimes of
``iterations`` steps, every step the phases of the reference in the same order and with the
same floating-point operations, so both engines agree bit for bit (tested). State is a few
flat arrays per trial; shapes, for ``R`` robot slots and ``NB`` blocks::

    rpos [R, 2]   bpos [NB, 2]   holding [R] (block index or -1)   connected [NB]
    credited [NB] prev_out [R, 3] own/step [R, 2]   x [n_inputs]

Scalars travel in one named tuple (:class:`Rules`); the construction rules are the lookup
tables of :mod:`conevo.task.rules`.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple

import numba
import numpy as np
from numba import prange

from conevo.networks import DenseNets, GraphNets, graph_forward_row
from conevo.networks.dense import dense_forward_lanes, gather_lanes, lanes_for
from conevo.networks.graph import graph_forward_lanes
from conevo.task.environments import Environment
from conevo.task.noise import gaussian
from conevo.task.outcome import Outcome, empty_outcome
from conevo.task.params import TaskParams
from conevo.task.reference import NOISE_ROBOT_STRIDE, check_inputs
from conevo.task.rules import rule_tables
from conevo.task.trials import Trials

Rules = namedtuple("Rules", [
    "iterations", "range2", "d_min2", "reach2", "robot_r", "block_r", "d_max", "zone_x",
    "zone_y", "zone_r2", "time_decay", "torus", "unit_heading", "collisions", "require_push",
    "wall_sensing", "holding_input", "zone_sensor", "motor_noise", "delivery_credit",
    "full_credit", "r_max", "length",
])

_N, _S, _E, _W = 0, 1, 2, 3
_ZONE_NONE, _ZONE_INVERSE, _ZONE_BINARY = 0, 1, 2


def make_rules(params: TaskParams, env: Environment) -> Rules:
    """The engine's scalars for ``params`` in ``env``."""
    zone = {"none": _ZONE_NONE, "inverse_square": _ZONE_INVERSE, "binary": _ZONE_BINARY}
    return Rules(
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
        zone_sensor=zone[params.zone_sensor], motor_noise=float(params.motor_noise),
        delivery_credit=float(params.delivery_credit),
        full_credit=params.cooperator_credit == "full", r_max=env.r_max,
        length=len(env.schema),
    )


# ---------------------------------------------------------------------- geometry
@numba.njit(cache=True, error_model="numpy", inline="always")
def _delta(torus, ax, ay, bx, by):
    """Offset from a to b (the shortest way round on a torus)."""
    dx = bx - ax
    dy = by - ay
    if torus:
        dx = dx - math.floor(dx + 0.5)
        dy = dy - math.floor(dy + 0.5)
    return dx, dy


@numba.njit(cache=True, error_model="numpy", inline="always")
def _dist2(torus, ax, ay, bx, by):
    dx, dy = _delta(torus, ax, ay, bx, by)
    return dx * dx + dy * dy


@numba.njit(cache=True, error_model="numpy", inline="always")
def _quadrant(dx, dy):
    """E = (-45, 45] degrees, N = (45, 135], W = (135, 225], S = (225, 315]; (0, 0) is E."""
    if dx > 0 and -dx < dy and dy <= dx:
        return _E
    if dy > 0 and -dy <= dx and dx < dy:
        return _N
    if dx < 0 and dx <= dy and dy < -dx:
        return _W
    if dy < 0 and dy < dx and dx <= -dy:
        return _S
    return _E


@numba.njit(cache=True, error_model="numpy", inline="always")
def _value(d2, d_min2):
    """d_min^2 / max(d2, d_min^2); the caller writes 0 when nothing is seen."""
    return d_min2 / max(d2, d_min2)


# ---------------------------------------------------------------------- (1) sense
@numba.njit(cache=True, error_model="numpy")
def sense(rules, n, rpos, bpos, btype, holding, connected, demand, prev_out, xt, px, py,
          d2, near):
    """Inputs of every robot from the state at t (decisions C1-C7), into ``xt [I, M]``.

    ``xt`` is input-major with robots innermost (the layout the team's networks read). The
    distances from one object to every robot are computed in one SIMD-friendly pass; only
    the few objects within sensor range are then looked at one by one. ``px, py, d2 [M]``
    and ``near [M, 4]`` are scratch.
    """
    lanes = xt.shape[1]
    xt[:, :] = 0.0
    for m in range(n):
        px[m] = rpos[m, 0]
        py[m] = rpos[m, 1]
    for b in range(bpos.shape[0]):
        if connected[b]:
            continue
        bx = bpos[b, 0]
        by = bpos[b, 1]
        for m in range(lanes):
            d2[m] = _dist2(rules.torus, px[m], py[m], bx, by)
        for m in range(n):
            if d2[m] <= rules.range2 and holding[m] != b:
                dx, dy = _delta(rules.torus, px[m], py[m], bx, by)
                slot = 4 * btype[b] + _quadrant(dx, dy)
                v = _value(d2[m], rules.d_min2)
                if v > xt[slot, m]:  # the value falls with distance: the nearest is largest
                    xt[slot, m] = v
    near[:, :] = np.inf
    for j in range(n):
        ox = px[j]
        oy = py[j]
        for m in range(lanes):
            d2[m] = _dist2(rules.torus, px[m], py[m], ox, oy)
        for m in range(n):
            if d2[m] <= rules.range2 and m != j:
                dx, dy = _delta(rules.torus, px[m], py[m], ox, oy)
                q = _quadrant(dx, dy)
                if d2[m] < near[m, q]:
                    near[m, q] = d2[m]
    for m in range(n):
        if rules.wall_sensing:
            walls = (1.0 - py[m], py[m], 1.0 - px[m], px[m])  # N, S, E, W
            for q in range(4):
                w2 = walls[q] * walls[q]
                if w2 <= rules.range2 and w2 < near[m, q]:
                    near[m, q] = w2
        for q in range(4):
            if near[m, q] < np.inf:
                xt[15 + q, m] = _value(near[m, q], rules.d_min2)
        xt[12, m] = demand[0]
        xt[13, m] = demand[1]
        xt[14, m] = demand[2]
        xt[19, m] = prev_out[m, 0]
        xt[20, m] = prev_out[m, 1]
        xt[21, m] = prev_out[m, 2]
        col = 22
        if rules.holding_input:
            xt[col, m] = 1.0 if holding[m] >= 0 else 0.0
            col += 1
        if rules.zone_sensor != _ZONE_NONE:
            dx, dy = _delta(rules.torus, px[m], py[m], rules.zone_x, rules.zone_y)
            q = _quadrant(dx, dy)
            if rules.zone_sensor == _ZONE_BINARY:
                xt[col + q, m] = 1.0
            else:
                xt[col + q, m] = _value(dx * dx + dy * dy, rules.d_min2)


# ---------------------------------------------------------------------- (3) grip
@numba.njit(cache=True, error_model="numpy")
def grip(rules, i, rpos, bpos, btype, holding, connected, grips, switches, last_grip):
    """Release the held block, or grip the nearest block in reach (decisions D4, J1)."""
    if holding[i] >= 0:
        holding[i] = -1
        return
    best = -1
    best2 = np.inf
    for b in range(bpos.shape[0]):
        if connected[b]:
            continue
        d2 = _dist2(rules.torus, rpos[i, 0], rpos[i, 1], bpos[b, 0], bpos[b, 1])
        if d2 <= rules.reach2 and d2 < best2:
            best2 = d2
            best = b
    if best >= 0:
        holding[i] = best
        kind = btype[best]
        grips[i, kind] += 1
        if last_grip[i] >= 0 and last_grip[i] != kind:
            switches[i] += 1
        last_grip[i] = kind


# ---------------------------------------------------------------------- (4) move
@numba.njit(cache=True, error_model="numpy")
def proposed_move(rules, out_x, out_y, key, step, i):
    """Robot ``i``'s own step from its outputs MO-0 and MO-1 (decisions D3, N3)."""
    vx = out_x - 0.5
    vy = out_y - 0.5
    if rules.unit_heading:
        norm = math.sqrt(vx * vx + vy * vy)
        if norm > 0:
            dx = (vx / norm) * rules.d_max
            dy = (vy / norm) * rules.d_max
        else:
            dx = 0.0
            dy = 0.0
    else:
        dx = rules.d_max * vx
        dy = rules.d_max * vy
    if rules.motor_noise > 0:
        base = (np.uint64(step) * np.uint64(NOISE_ROBOT_STRIDE) + np.uint64(i)) * np.uint64(2)
        dx = dx + rules.motor_noise * gaussian(key, base)
        dy = dy + rules.motor_noise * gaussian(key, base + np.uint64(1))
    return dx, dy


@numba.njit(cache=True, error_model="numpy")
def move(rules, n, rpos, bpos, holding, own, step, total, count, lo_b, hi_b, blocked_b,
         blocked_r):
    """Move robots and carried blocks: group mean, walls, collisions (decisions B6, D5, N4).

    ``own [R, 2]`` holds each robot's own step; the rest are scratch arrays. Only held blocks
    move, so only their entries of the per-block scratch are computed.
    """
    r = rules.robot_r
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
        if b >= 0:
            c = max(count[b], 1.0)
            step[i, 0] = total[b, 0] / c
            step[i, 1] = total[b, 1] / c
        else:
            step[i, 0] = own[i, 0]
            step[i, 1] = own[i, 1]

    if not rules.torus:
        h = rules.block_r
        for i in range(n):
            b = holding[i]
            if b >= 0:
                for a in range(2):
                    lo_b[b, a] = h - bpos[b, a]
                    hi_b[b, a] = (1.0 - h) - bpos[b, a]
        for i in range(n):
            b = holding[i]
            if b >= 0:
                for a in range(2):
                    lo_b[b, a] = max(lo_b[b, a], r - rpos[i, a])
                    hi_b[b, a] = min(hi_b[b, a], (1.0 - r) - rpos[i, a])
        for i in range(n):
            b = holding[i]
            for a in range(2):
                if b >= 0:
                    lo = lo_b[b, a]
                    hi = hi_b[b, a]
                else:
                    lo = r - rpos[i, a]
                    hi = (1.0 - r) - rpos[i, a]
                step[i, a] = min(max(step[i, a], lo), hi)

    if rules.collisions:
        limit = 4 * r * r
        # robots further apart than ``reach`` on either axis cannot touch after this step:
        # skip them (the margin is far above rounding error, so no decision changes)
        longest = 0.0
        for i in range(n):
            longest = max(longest, abs(step[i, 0]) + abs(step[i, 1]))
        reach = 2 * r + 2 * longest + 1e-9
        for i in range(n):
            b = holding[i]
            if b >= 0:
                blocked_b[b] = False
        for i in range(n):
            nx = rpos[i, 0] + step[i, 0]
            ny = rpos[i, 1] + step[i, 1]
            clash = False
            for j in range(n):
                if j == i or (holding[i] >= 0 and holding[i] == holding[j]):
                    continue
                dx, dy = _delta(rules.torus, rpos[i, 0], rpos[i, 1], rpos[j, 0], rpos[j, 1])
                if abs(dx) > reach or abs(dy) > reach:
                    continue
                bound2 = min(limit, dx * dx + dy * dy)
                if _dist2(rules.torus, nx, ny, rpos[j, 0], rpos[j, 1]) < bound2 or _dist2(
                        rules.torus, nx, ny, rpos[j, 0] + step[j, 0],
                        rpos[j, 1] + step[j, 1]) < bound2:
                    clash = True
                    break
            blocked_r[i] = clash
            if clash and holding[i] >= 0:
                blocked_b[holding[i]] = True
        for i in range(n):
            b = holding[i]
            if (b >= 0 and blocked_b[b]) or (b < 0 and blocked_r[i]):
                step[i, 0] = 0.0
                step[i, 1] = 0.0

    for i in range(n):
        rpos[i, 0] = rpos[i, 0] + step[i, 0]
        rpos[i, 1] = rpos[i, 1] + step[i, 1]
        if rules.torus:
            rpos[i, 0] = rpos[i, 0] - math.floor(rpos[i, 0])
            rpos[i, 1] = rpos[i, 1] - math.floor(rpos[i, 1])
    # every holder of a block has the same step: move each held block once, by it
    for i in range(n):
        b = holding[i]
        if b >= 0 and count[b] > 0.0:
            bpos[b, 0] = bpos[b, 0] + step[i, 0]
            bpos[b, 1] = bpos[b, 1] + step[i, 1]
            if rules.torus:
                bpos[b, 0] = bpos[b, 0] - math.floor(bpos[b, 0])
                bpos[b, 1] = bpos[b, 1] - math.floor(bpos[b, 1])
            count[b] = 0.0


# ---------------------------------------------------------------------- (5) connect
@numba.njit(cache=True, error_model="numpy")
def connect(rules, t, n, bpos, btype, reward_of, holding, moved, connected, credited,
            structure, join, fitness, reward, shaping, connect_time, connect_required,
            connect_holders, coop, robot_coop):
    """Delivery credit, then at most one connection (decisions E2-E5, F1-F3, N8).

    ``structure`` is ``[lo, hi]``; ``coop[0]`` adds up the rewards of cooperative joins.
    Returns True when the schema is complete.
    """
    decay = 1.0 - rules.time_decay * (t / rules.iterations)
    lo = structure[0]
    hi = structure[1]
    best = -1
    best_score = -1
    nb = bpos.shape[0]
    held = False
    for i in range(n):
        if holding[i] >= 0:
            held = True
    if not held:
        return False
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
        if _dist2(rules.torus, bpos[b, 0], bpos[b, 1], rules.zone_x, rules.zone_y) \
                > rules.zone_r2:
            continue
        share = 1.0 if rules.full_credit else 1.0 / holders
        if rules.delivery_credit > 0 and not credited[b]:
            value = rules.delivery_credit * (reward_of[b] * decay)
            for i in range(n):
                if holding[i] == b:
                    shaping[i] += value * share
            credited[b] = True
        need = join[lo, hi, btype[b], 2]
        if not rules.require_push:
            pushing = holders
        if need > 0 and pushing >= need:
            score = pushing * (nb + 1) + (nb - b)
            if score > best_score:
                best_score = score
                best = b
    if best < 0:
        return False
    b = best
    holders = 0
    for i in range(n):
        if holding[i] == b:
            holders += 1
    share = 1.0 if rules.full_credit else 1.0 / holders
    need = join[lo, hi, btype[b], 2]
    connected[b] = True
    connect_time[hi - lo] = t
    connect_required[hi - lo] = need
    connect_holders[hi - lo] = holders
    if need >= 2:
        coop[0] += reward_of[b]
    structure[0] = join[lo, hi, btype[b], 0]
    structure[1] = join[lo, hi, btype[b], 1]
    for i in range(n):
        if holding[i] == b:
            fitness[i] += (reward_of[b] * decay) * share
            reward[i] += reward_of[b] * share
            if need >= 2:
                robot_coop[i] += 1
            holding[i] = -1
    return structure[1] - structure[0] == rules.length


# ---------------------------------------------------------------------- lifetimes
@numba.njit(cache=True, error_model="numpy")
def _lifetime(rules, kind, row_of, n, rpos, bpos, key, btype, reward_of, demand, join,
              w_in, w_ctx, b_hid, w_out, b_out, slope,
              order, n_compute, in_start, in_src, in_w, n_slots, n_pool,
              fitness, reward, shaping, grips, switches, hold_steps, connect_time,
              connect_required, connect_holders, robot_coop):
    """One lifetime of one trial; returns (steps run, connections, connected rewards,
    co-held block-steps, rewards of cooperative joins)."""
    nb = bpos.shape[0]
    r_slots = row_of.shape[0]
    holding = np.full(r_slots, -1, np.int64)
    last_grip = np.full(r_slots, -1, np.int64)
    connected = np.zeros(nb, np.bool_)
    credited = np.zeros(nb, np.bool_)
    moved = np.zeros(r_slots, np.bool_)
    prev_out = np.zeros((r_slots, 3))
    outs = np.zeros((r_slots, 3))
    own = np.zeros((r_slots, 2))
    step = np.zeros((r_slots, 2))
    total = np.zeros((nb, 2))
    count = np.zeros(nb)
    lo_b = np.zeros((nb, 2))
    hi_b = np.zeros((nb, 2))
    blocked_b = np.zeros(nb, np.bool_)
    blocked_r = np.zeros(r_slots, np.bool_)
    near = np.zeros((r_slots, 4))
    lanes = lanes_for(r_slots)
    n_in = w_in.shape[1] if kind == 0 else n_pool
    n_hid = w_in.shape[2]
    xt = np.zeros((n_in, lanes))
    hidden = np.zeros((n_hid, lanes))
    out_t = np.zeros((3, lanes))
    tw_in = np.zeros((n_in if kind == 0 else 1, n_hid, lanes))
    tb_hid = np.zeros((n_hid, lanes))
    tw_out = np.zeros((n_hid, 3, lanes))
    tb_out = np.zeros((3, lanes))
    if kind == 0:
        gather_lanes(w_in, b_hid, w_out, b_out, row_of, n, tw_in, tb_hid, tw_out, tb_out)
    act = np.zeros((r_slots, n_slots))
    act_t = np.zeros((n_slots + 1, lanes))
    same_net = kind == 1
    for i in range(n):
        if row_of[i] != row_of[0]:
            same_net = False
    px = np.zeros(lanes)
    py = np.zeros(lanes)
    d2 = np.zeros(lanes)
    structure = np.zeros(2, np.int64)
    coop = np.zeros(1)
    co_hold = 0
    steps = 0
    for t in range(1, rules.iterations + 1):
        d = demand[structure[0], structure[1]]
        # (1) sense: every robot reads the state at t
        sense(rules, n, rpos, bpos, btype, holding, connected, d, prev_out, xt, px, py, d2,
              near)
        # (2) think
        if kind == 0:
            dense_forward_lanes(tw_in, tb_hid, tw_out, tb_out, slope, xt, hidden, out_t)
            for i in range(n):
                for k in range(3):
                    outs[i, k] = out_t[k, i]
        elif same_net:  # a homogeneous team: one graph in SIMD lanes
            for k in range(n_pool):
                for i in range(lanes):
                    act_t[k, i] = xt[k, i]
            for i in range(lanes):
                act_t[n_pool, i] = 1.0
            graph_forward_lanes(order, n_compute, in_start, in_src, in_w, slope, row_of[0],
                                act_t)
            for i in range(n):
                for k in range(3):
                    outs[i, k] = act_t[n_pool + 1 + k, i]
        else:
            for i in range(n):
                for k in range(n_pool):
                    act[i, k] = xt[k, i]
                act[i, n_pool] = 1.0
                graph_forward_row(order, n_compute, in_start, in_src, in_w, slope, row_of[i],
                                  act, i)
                for k in range(3):
                    outs[i, k] = act[i, n_pool + 1 + k]
        # (3) grip, (4) move
        for i in range(n):
            action = 0
            if outs[i, 1] > outs[i, 0]:
                action = 1
            if outs[i, 2] > outs[i, action]:
                action = 2
            for k in range(3):
                prev_out[i, k] = outs[i, k]
            if action == 2:
                moved[i] = False
                own[i, 0] = 0.0
                own[i, 1] = 0.0
                grip(rules, i, rpos, bpos, btype, holding, connected, grips, switches,
                     last_grip)
            else:
                moved[i] = True
                own[i, 0], own[i, 1] = proposed_move(rules, outs[i, 0], outs[i, 1], key, t - 1, i)
        move(rules, n, rpos, bpos, holding, own, step, total, count, lo_b, hi_b, blocked_b,
             blocked_r)
        # (5) connect
        done = connect(rules, t, n, bpos, btype, reward_of, holding, moved, connected,
                       credited, structure, join, fitness, reward, shaping, connect_time,
                       connect_required, connect_holders, coop, robot_coop)
        # (6) logs
        for i in range(n):
            b = holding[i]
            if b >= 0:
                hold_steps[i, btype[b]] += 1
                count[b] += 1.0
        for i in range(n):
            b = holding[i]
            if b >= 0:
                if count[b] >= 2.0:
                    co_hold += 1
                count[b] = 0.0
        steps = t
        if done:
            break
    n_conn = 0
    got = 0.0
    for b in range(nb):
        if connected[b]:
            n_conn += 1
            got += reward_of[b]
    return steps, n_conn, got, co_hold, coop[0]


@numba.njit(cache=True, error_model="numpy", parallel=True)
def _simulate(rules, kind, team, robots, blocks, keys, btype, reward_of, demand, join,
              w_in, w_ctx, b_hid, w_out, b_out, slope,
              order, n_compute, in_start, in_src, in_w, n_slots, n_pool,
              fitness, reward, shaping, team_fitness, grips, switches, hold_steps,
              connections, connect_time, connect_required, connect_holders, co_hold_steps,
              cooperative_reward, robot_coop, steps):
    n_trials, lifetimes = keys.shape
    for trial in prange(n_trials):
        n = 0
        while n < team.shape[1] and team[trial, n] >= 0:
            n += 1
        for life in range(lifetimes):
            rpos = robots[trial, life].copy()
            bpos = blocks[trial, life].copy()
            s, c, got, co_hold, coop = _lifetime(
                rules, kind, team[trial], n, rpos, bpos, keys[trial, life], btype, reward_of,
                demand, join, w_in, w_ctx, b_hid, w_out, b_out, slope,
                order, n_compute, in_start, in_src, in_w, n_slots, n_pool,
                fitness[trial, life], reward[trial, life], shaping[trial, life],
                grips[trial, life], switches[trial, life], hold_steps[trial, life],
                connect_time[trial, life], connect_required[trial, life],
                connect_holders[trial, life], robot_coop[trial, life])
            steps[trial, life] = s
            connections[trial, life] = c
            team_fitness[trial, life] = got / rules.r_max
            co_hold_steps[trial, life] = co_hold
            cooperative_reward[trial, life] = coop / rules.r_max
            for i in range(n):
                fitness[trial, life, i] = fitness[trial, life, i] / rules.r_max
                reward[trial, life, i] = reward[trial, life, i] / rules.r_max
                shaping[trial, life, i] = shaping[trial, life, i] / rules.r_max


def simulate(params: TaskParams, env: Environment, nets: DenseNets | GraphNets,
             trials: Trials) -> Outcome:
    """Run every lifetime of every trial (compiled, trials in parallel threads)."""
    check_inputs(params, nets, trials, env)
    if isinstance(nets, DenseNets) and nets.has_context:
        raise ValueError("the task runs dense networks without a context layer")
    tables = rule_tables(env, params.build_mode)
    out = empty_outcome(trials.n_trials, trials.lifetimes, trials.slots, len(env.schema),
                        trials.n_robots)
    reward_of = np.asarray(params.rewards)[env.block_types()]
    if isinstance(nets, DenseNets):
        kind = 0
        dense = (nets.w_in, nets.w_ctx, nets.b_hid, nets.w_out, nets.b_out, float(nets.slope))
        graph = (np.zeros((1, 1), np.int32), np.zeros(1, np.int32), np.zeros((1, 2), np.int32),
                 np.zeros((1, 1), np.int32), np.zeros((1, 1)), 1, 0)
    else:
        kind = 1
        dense = (np.zeros((1, 1, 1)), np.zeros((1, 0, 1)), np.zeros((1, 1)),
                 np.zeros((1, 1, 3)), np.zeros((1, 3)), float(nets.slope))
        graph = (nets.order, nets.n_compute, nets.in_start, nets.in_src, nets.in_w,
                 int(nets.n_slots), int(nets.n_inputs))
    _simulate(make_rules(params, env), kind, trials.team, trials.robots, trials.blocks,
              trials.keys, env.block_types(), reward_of, tables.demand, tables.join,
              *dense, *graph, out.fitness, out.reward, out.shaping, out.team_fitness,
              out.grips, out.switches, out.hold_steps, out.connections, out.connect_time,
              out.connect_required, out.connect_holders, out.co_hold_steps,
              out.cooperative_reward, out.robot_cooperative_joins, out.steps)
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


