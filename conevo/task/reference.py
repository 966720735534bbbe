"""The task in readable NumPy: every rule of ``docs/model.md``, vectorised over trials.

This is the reference the compiled engine (:mod:`conevo.task.engine`) is tested against, bit
for bit, and the step-by-step world behind the scripted team, the PettingZoo interface and
the animations. It is slow; evolution runs the engine.

One :class:`World` holds ``B`` arenas that step together through one lifetime. A step follows
decisions B7: (1) every robot senses the state at t, (2) the controllers turn inputs into
outputs, (3) grips and releases, (4) moves (carried blocks follow, walls, collisions),
(5) delivery credit and at most one connection per arena, (6) the logs of the
specialisation metric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from conevo.networks import DenseNets, GraphNets, graph_forward_row
from conevo.networks.dense import dense_forward_numpy
from conevo.task.environments import Environment
from conevo.task.inputs import DEMAND, EXTRA, GRIP, PREV_OUT, ROBOT, E, N, S, W, check_batch
from conevo.task.noise import NOISE_ROBOT_STRIDE, gaussian_numpy, noise_counter
from conevo.task.outcome import Outcome, empty_outcome
from conevo.task.params import TaskParams
from conevo.task.rules import rule_tables
from conevo.task.trials import Trials
from conevo.validation import InputError


def quadrant(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Quadrant of an object at offset (dx, dy) (decisions C2).

    E = (-45, 45] degrees, N = (45, 135], W = (135, 225], S = (225, 315]; an object at the
    same point as the robot counts as E (atan2(0, 0) = 0).
    """
    east = (dx > 0) & (-dx < dy) & (dy <= dx)
    north = (dy > 0) & (-dy <= dx) & (dx < dy)
    west = (dx < 0) & (dx <= dy) & (dy < -dx)
    south = (dy < 0) & (dy < dx) & (dx <= -dy)
    return np.select([east, north, west, south], [E, N, W, S], default=E)


def sensor_value(d2: np.ndarray, d_min2: float) -> np.ndarray:
    """Value of the nearest object at squared distance d2: d_min^2 / max(d2, d_min^2), 0 if none.

    ``np.inf`` marks "nothing seen" (decisions C3).
    """
    return np.where(np.isfinite(d2), d_min2 / np.maximum(d2, d_min2), 0.0)


class World:
    """``B`` arenas of one environment stepping together through one lifetime."""

    def __init__(self, params: TaskParams, env: Environment, robots: np.ndarray,
                 blocks: np.ndarray, n_robots: np.ndarray, keys: np.ndarray) -> None:
        self.p = params
        self.env = env
        self.rules = rule_tables(env, params.build_mode)
        self.rpos = np.array(robots, dtype=np.float64)          # [B, R, 2]
        self.bpos = np.array(blocks, dtype=np.float64)          # [B, NB, 2]
        self.B, self.R = self.rpos.shape[:2]
        self.NB = self.bpos.shape[1]
        self.present = np.arange(self.R)[None, :] < np.asarray(n_robots)[:, None]
        self.keys = np.asarray(keys, dtype=np.uint64)
        self.btype = env.block_types()                          # [NB]
        self.reward_of = np.asarray(params.rewards)[self.btype]
        self.holding = np.full((self.B, self.R), -1)            # block held, -1 for none
        self.connected = np.zeros((self.B, self.NB), bool)
        self.credited = np.zeros((self.B, self.NB), bool)       # delivery credit given
        self.lo = np.zeros(self.B, np.int64)                    # structure = schema[lo:hi]
        self.hi = np.zeros(self.B, np.int64)
        self.prev_out = np.zeros((self.B, self.R, 3))
        self.t = 0                                              # iterations done
        self.done = np.zeros(self.B, bool)
        # logs
        self.fitness = np.zeros((self.B, self.R))
        self.reward = np.zeros((self.B, self.R))
        self.shaping = np.zeros((self.B, self.R))
        self.grips = np.zeros((self.B, self.R, 3), np.int64)
        self.switches = np.zeros((self.B, self.R), np.int64)
        self.last_grip = np.full((self.B, self.R), -1)
        self.hold_steps = np.zeros((self.B, self.R, 3), np.int64)
        self.connect_time = np.full((self.B, self.rules.length), -1, np.int64)
        self.connect_required = np.zeros((self.B, self.rules.length), np.int64)
        self.connect_holders = np.zeros((self.B, self.rules.length), np.int64)
        self.co_hold_steps = np.zeros(self.B, np.int64)
        self.cooperative_reward = np.zeros(self.B)
        self.robot_cooperative_joins = np.zeros((self.B, self.R), np.int64)
        self.steps = np.zeros(self.B, np.int64)
        self.last_actions = np.zeros((self.B, self.R), np.int64)

    # ------------------------------------------------------------------ geometry
    def delta(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Offset from points ``a`` to points ``b`` (the shortest way round on a torus)."""
        d = b - a
        if self.p.walls == "torus":
            d = d - np.floor(d + 0.5)
        return d

    def dist2(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        d = self.delta(a, b)
        return d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]

    # ------------------------------------------------------------------ (1) sense
    def observe(self) -> np.ndarray:
        """Controller inputs ``[B, R, n_inputs]`` from the state at t (decisions C1-C7)."""
        p = self.p
        range2 = p.sensor_range * p.sensor_range
        d_min2 = p.min_observation_distance * p.min_observation_distance
        x = np.zeros((self.B, self.R, p.n_inputs))

        rel = self.delta(self.rpos[:, :, None, :], self.bpos[:, None, :, :])   # [B, R, NB, 2]
        d2 = rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1]
        quad = quadrant(rel[..., 0], rel[..., 1])
        sensed = ~self.connected | p.structure_visible  # the structure as a landmark (P2)
        seen = (sensed[:, None, :] & (d2 <= range2)
                & (self.holding[:, :, None] != np.arange(self.NB)))
        for t in range(3):
            for q in (N, S, E, W):
                mask = seen & (self.btype == t)[None, None, :] & (quad == q)
                x[:, :, 4 * t + q] = sensor_value(np.where(mask, d2, np.inf).min(axis=2), d_min2)

        x[:, :, DEMAND:DEMAND + 3] = self.rules.demand[self.lo, self.hi][:, None, :]

        rel = self.delta(self.rpos[:, :, None, :], self.rpos[:, None, :, :])   # [B, R, R, 2]
        d2 = rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1]
        quad = quadrant(rel[..., 0], rel[..., 1])
        seen = self.present[:, None, :] & ~np.eye(self.R, dtype=bool)[None] & (d2 <= range2)
        nearest = np.stack([np.where(seen & (quad == q), d2, np.inf).min(axis=2)
                            for q in (N, S, E, W)], axis=2)                     # [B, R, 4]
        if p.wall_sensing:
            px, py = self.rpos[..., 0], self.rpos[..., 1]
            wall = np.stack([1.0 - py, py, 1.0 - px, px], axis=2)               # N, S, E, W
            wall2 = wall * wall
            nearest = np.minimum(nearest, np.where(wall2 <= range2, wall2, np.inf))
        x[:, :, ROBOT:ROBOT + 4] = sensor_value(nearest, d_min2)

        x[:, :, PREV_OUT:PREV_OUT + 3] = self.prev_out
        col = EXTRA
        if p.holding_input:
            x[:, :, col] = (self.holding >= 0).astype(np.float64)
            col += 1
        if p.zone_sensor != "none":
            rel = self.delta(self.rpos, np.asarray(p.zone_center)[None, None, :])  # [B, R, 2]
            d2 = rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1]
            quad = quadrant(rel[..., 0], rel[..., 1])
            value = 1.0 if p.zone_sensor == "binary" else sensor_value(d2, d_min2)
            for q in (N, S, E, W):
                x[:, :, col + q] = np.where(quad == q, value, 0.0)
        x[~self.present] = 0.0
        return x

    # ------------------------------------------------------------------ (3)-(6) act
    def step(self, outputs: np.ndarray, acting: np.ndarray | None = None) -> None:
        """Apply the controllers' outputs ``[B, R, 3]`` (values in [0, 1]) for one iteration.

        ``acting [B, R]`` (default: every robot present) picks the robots that act; any other
        neither grips nor moves by its own step (no motor noise either), as if it had no
        controller this iteration. A block it co-holds still moves with its other holders.
        """
        outputs = np.asarray(outputs, dtype=np.float64)
        live = self.present & ~self.done[:, None]
        active = live if acting is None else live & np.asarray(acting, dtype=bool)
        action = np.argmax(outputs, axis=2)       # the highest output wins; ties: lowest index
        self.last_actions = np.where(active, action, -1)
        self.prev_out = np.where(self.present[..., None], outputs, 0.0)
        self.t += 1
        self.grip(active & (action == GRIP))
        moving = active & (action != GRIP)
        stepped = self.move(self.proposed_moves(outputs, moving))
        self.connect(moving & stepped)
        for t in range(3):
            self.hold_steps[..., t] += (live & (self.holding >= 0)
                                        & (self.btype[np.maximum(self.holding, 0)] == t))
        self.co_hold_steps += np.where(self.done, 0, (self.holders_per_block() >= 2).sum(axis=1))
        self.steps += ~self.done
        self.done |= (self.hi - self.lo) == self.rules.length

    def grip(self, gripping: np.ndarray) -> None:
        """A robot that holds a block lets go; one that holds none grips the nearest in reach.

        A block may be held by any number of robots at once (decisions D4), so the order in
        which robots grip does not matter. A successful grip is logged for the metric S (J1).
        """
        release = gripping & (self.holding >= 0)
        self.holding[release] = -1
        want = gripping & ~release
        d2 = self.dist2(self.rpos[:, :, None, :], self.bpos[:, None, :, :])     # [B, R, NB]
        reach = self.p.grip_reach * self.p.grip_reach
        d2 = np.where((~self.connected)[:, None, :] & (d2 <= reach), d2, np.inf)
        nearest = np.argmin(d2, axis=2)
        got = want & np.isfinite(d2.min(axis=2))
        kind = self.btype[nearest]
        self.holding = np.where(got, nearest, self.holding)
        bi, ri = np.nonzero(got)
        self.grips[bi, ri, kind[bi, ri]] += 1
        self.switches += got & (self.last_grip >= 0) & (self.last_grip != kind)
        self.last_grip = np.where(got, kind, self.last_grip)

    def proposed_moves(self, outputs: np.ndarray, moving: np.ndarray) -> np.ndarray:
        """Each robot's own step ``[B, R, 2]`` from outputs MO-0 and MO-1 (decisions D3, N3)."""
        p = self.p
        v = outputs[..., :2] - 0.5
        if p.move_mode == "formula":
            d = p.d_max * v
        else:
            norm = np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1])[..., None]
            d = np.where(norm > 0, (v / np.where(norm > 0, norm, 1.0)) * p.d_max, 0.0)
        if p.motor_noise > 0:
            robot = np.arange(self.R, dtype=np.uint64)[None, :, None]
            axis = np.arange(2, dtype=np.uint64)[None, None, :]
            counter = noise_counter(np.uint64(self.t - 1), robot, axis,
                                    np.uint64(NOISE_ROBOT_STRIDE))
            d = d + p.motor_noise * gaussian_numpy(self.keys[:, None, None], counter)
        return np.where(moving[..., None], d, 0.0)

    def move(self, own: np.ndarray) -> np.ndarray:
        """Move robots and the blocks they carry (decisions B1, B6, D5, N4); returns which
        robots took a step that was not zero ``[B, R]``.

        Holders of one block move rigidly by the mean of their own steps (a holder that
        gripped this iteration adds 0). A group's step is cut so that every member and the
        block stay inside the walls. A robot whose new disc would overlap another robot's old
        or new disc (outside its own group) keeps its place, and so does its whole group;
        robots that already overlap may still move apart.
        """
        p = self.p
        r = p.robot_radius
        total = np.zeros((self.B, self.NB, 2))
        count = np.zeros((self.B, self.NB))
        for i in range(self.R):
            b = np.nonzero(self.holding[:, i] >= 0)[0]
            total[b, self.holding[b, i]] += own[b, i]
            count[b, self.holding[b, i]] += 1
        if p.group_motion == "mean":
            group_step = total / np.maximum(count, 1.0)[..., None]            # [B, NB, 2]
        else:  # the holders' steps add up, up to d_max per axis (decisions P3)
            group_step = np.minimum(np.maximum(total, -p.d_max), p.d_max)
        held = self.holding >= 0
        hold = np.maximum(self.holding, 0)
        step = np.where(held[..., None], np.take_along_axis(
            group_step, hold[..., None].repeat(2, axis=2), axis=1), own)       # [B, R, 2]

        if p.walls == "clamp":
            h = p.block_radius
            lo_block, hi_block = h - self.bpos, (1.0 - h) - self.bpos          # [B, NB, 2]
            lo_robot, hi_robot = r - self.rpos, (1.0 - r) - self.rpos          # [B, R, 2]
            for i in range(self.R):
                b = np.nonzero(held[:, i])[0]
                j = self.holding[b, i]
                lo_block[b, j] = np.maximum(lo_block[b, j], lo_robot[b, i])
                hi_block[b, j] = np.minimum(hi_block[b, j], hi_robot[b, i])
            lo = np.where(held[..., None], np.take_along_axis(
                lo_block, hold[..., None].repeat(2, axis=2), axis=1), lo_robot)
            hi = np.where(held[..., None], np.take_along_axis(
                hi_block, hold[..., None].repeat(2, axis=2), axis=1), hi_robot)
            step = np.minimum(np.maximum(step, lo), hi)

        if p.robot_collisions:
            new = self.rpos + step
            group = np.where(held, self.holding, -1 - np.arange(self.R)[None, :])
            others = (self.present[:, :, None] & self.present[:, None, :]
                      & (group[:, :, None] != group[:, None, :]))                # [B, R, R]
            now2 = self.dist2(self.rpos[:, :, None], self.rpos[:, None, :])
            bound2 = np.minimum(4 * r * r, now2)
            clash = others & ((self.dist2(new[:, :, None], self.rpos[:, None, :]) < bound2)
                              | (self.dist2(new[:, :, None], new[:, None, :]) < bound2))
            blocked = clash.any(axis=2)
            blocked_block = np.zeros((self.B, self.NB), bool)
            for i in range(self.R):
                b = np.nonzero(held[:, i] & blocked[:, i])[0]
                blocked_block[b, self.holding[b, i]] = True
            blocked |= held & np.take_along_axis(blocked_block, hold, axis=1)
            step = np.where(blocked[..., None], 0.0, step)

        self.rpos = self.rpos + step
        block_step = np.zeros((self.B, self.NB, 2))
        for i in range(self.R):
            b = np.nonzero(held[:, i])[0]
            block_step[b, self.holding[b, i]] = step[b, i]
        self.bpos = self.bpos + block_step
        if p.walls == "torus":
            self.rpos = self.rpos - np.floor(self.rpos)
            self.bpos = self.bpos - np.floor(self.bpos)
        return (step != 0.0).any(axis=2)

    def connect(self, pushing: np.ndarray) -> None:
        """Delivery credit, then at most one connection per arena (decisions E2-E5, F1-F3, N8).

        A held block inside the zone joins the structure when the schema wants its type at an
        open end and enough robots hold it (Table II); with ``require_push`` they must also
        have moved this iteration. The one with most holders (then the lowest id) joins; it
        leaves the arena and its holders are free again. Each holder earns an equal share.
        """
        p = self.p
        t = self.t
        decay = 1.0 - p.time_decay * (t / p.iterations)
        zone = np.asarray(p.zone_center)[None, None, :]
        in_zone = self.dist2(self.bpos, zone) <= p.zone_radius * p.zone_radius     # [B, NB]
        holders = self.holding[:, :, None] == np.arange(self.NB)[None, None, :]  # [B, R, NB]
        n_hold = self.holders_per_block()
        share = np.where(n_hold > 0, 1.0 / np.maximum(n_hold, 1), 0.0)
        if p.cooperator_credit == "full":
            share = np.where(n_hold > 0, 1.0, 0.0)

        if p.delivery_credit > 0:
            arrive = (n_hold > 0) & in_zone & ~self.credited & ~self.connected
            value = np.where(arrive, p.delivery_credit * (self.reward_of * decay), 0.0)
            for j in range(self.NB):
                self.shaping += holders[:, :, j] * (value[:, j] * share[:, j])[:, None]
            self.credited |= arrive

        pushing = (holders & pushing[:, :, None]).sum(axis=1) if p.require_push else n_hold
        new_lo, new_hi, need = np.moveaxis(self.rules.join[self.lo, self.hi][:, self.btype], 2, 0)
        ok = (n_hold > 0) & in_zone & ~self.connected & (need > 0) & (pushing >= need)
        score = np.where(ok, pushing * (self.NB + 1) + (self.NB - np.arange(self.NB)), -1)
        joins = np.nonzero(score.max(axis=1) >= 0)[0]
        for b in joins:
            j = int(np.argmax(score[b]))
            m = self.hi[b] - self.lo[b]
            self.connected[b, j] = True
            self.connect_time[b, m] = t
            self.connect_required[b, m] = need[b, j]
            self.connect_holders[b, m] = n_hold[b, j]
            self.lo[b], self.hi[b] = new_lo[b, j], new_hi[b, j]
            reward = self.reward_of[j]
            self.fitness[b] += holders[b, :, j] * ((reward * decay) * share[b, j])
            self.reward[b] += holders[b, :, j] * (reward * share[b, j])
            if need[b, j] >= 2:
                self.cooperative_reward[b] += reward
                self.robot_cooperative_joins[b] += holders[b, :, j]
            self.holding[b, holders[b, :, j]] = -1

    def holders_per_block(self) -> np.ndarray:
        """``[B, NB]`` robots holding each block."""
        return (self.holding[:, :, None] == np.arange(self.NB)[None, None, :]).sum(axis=1)

    # ------------------------------------------------------------------ results
    def team_fitness(self) -> np.ndarray:
        """Rewards of the connected blocks over R_max, per arena."""
        got = np.zeros(self.B)
        for j in range(self.NB):  # in block order, as the engine adds them
            got = got + np.where(self.connected[:, j], self.reward_of[j], 0.0)
        return got / self.env.r_max

    def write(self, out: Outcome, life: int) -> None:
        """Store this lifetime's logs in ``out[:, life]`` (fitness normalised by R_max)."""
        r_max = self.env.r_max
        out.fitness[:, life] = self.fitness / r_max
        out.reward[:, life] = self.reward / r_max
        out.shaping[:, life] = self.shaping / r_max
        out.team_fitness[:, life] = self.team_fitness()
        out.grips[:, life] = self.grips
        out.switches[:, life] = self.switches
        out.hold_steps[:, life] = self.hold_steps
        out.connections[:, life] = self.connected.sum(axis=1)
        out.connect_time[:, life] = self.connect_time
        out.connect_required[:, life] = self.connect_required
        out.connect_holders[:, life] = self.connect_holders
        out.co_hold_steps[:, life] = self.co_hold_steps
        out.cooperative_fitness[:, life] = self.cooperative_reward / r_max
        out.robot_cooperative_joins[:, life] = self.robot_cooperative_joins
        out.steps[:, life] = self.steps


@dataclass
class NetworkPolicy:
    """The robots' controllers for one lifetime: one network (and its state) per robot.

    It also counts, per arena, the network evaluations that mattered: robot-steps whose
    inputs differ from the robot's previous ones, or whose network changed its state in the
    previous step (a recurrent graph not at a fixed point). The compiled engine evaluates
    only those; the count must agree (``Outcome.evaluations``).
    """

    nets: DenseNets | GraphNets
    team: np.ndarray  # [B, R] network rows, -1 for empty slots

    def __post_init__(self) -> None:
        self.slots = np.nonzero(self.team >= 0)
        rows = self.team[self.slots]
        self.last_x: np.ndarray | None = None
        self.stable = np.zeros(rows.size, bool)
        self.evaluations = np.zeros(self.team.shape[0], np.int64)
        if isinstance(self.nets, DenseNets):
            if self.nets.has_context:
                raise InputError("the task runs dense networks without a context layer")
            self.gathered = self.nets.take(rows)
            self.hidden = np.zeros((rows.size, self.nets.n_hidden))
        else:  # nodes no output depends on are left out: they cannot change an action
            self.nets = self.nets.live()
            self.rows = rows
            self.act = np.zeros((rows.size, self.nets.n_slots))

    def __call__(self, x: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """Outputs ``[B, R, 3]`` for inputs ``x [B, R, I]``; ``active [B]`` picks the arenas
        whose evaluations are counted (default: all)."""
        out = np.zeros(self.team.shape + (3,))
        inputs = x[self.slots]
        fresh = ~self.stable
        if self.last_x is not None:
            fresh |= (inputs != self.last_x).any(axis=1)
        self.last_x = inputs.copy()
        counted = fresh if active is None else fresh & active[self.slots[0]]
        np.add.at(self.evaluations, self.slots[0], counted.astype(np.int64))
        if isinstance(self.nets, DenseNets):
            out[self.slots] = dense_forward_numpy(self.gathered, inputs, self.hidden)
            self.stable[:] = True
            return out
        g = self.nets
        p = g.n_inputs
        before = self.act[:, p + 1:].copy()
        values = np.empty((self.rows.size, 3))
        for k, row in enumerate(self.rows):
            self.act[k, :p] = inputs[k]
            self.act[k, p] = 1.0
            graph_forward_row(g.order, g.n_compute, g.in_start, g.in_src, g.in_w, g.slope, row,
                              self.act, k)
            values[k] = self.act[k, g.output_slots]
        self.stable = (self.act[:, p + 1:] == before).all(axis=1)
        out[self.slots] = values
        return out


def simulate(params: TaskParams, env: Environment, nets: DenseNets | GraphNets,
             trials: Trials, recorder=None) -> Outcome:
    """Run every lifetime of every trial with the NumPy rules.

    A ``recorder`` (see :mod:`conevo.task.animation`) receives the first trial's first
    lifetime, step by step.
    """
    check_batch(params, env, nets, trials)
    out = empty_outcome(trials.n_trials, trials.lifetimes, trials.slots, len(env.schema),
                        trials.n_robots)
    for life in range(trials.lifetimes):
        world = World(params, env, trials.robots[:, life], trials.blocks[:, life],
                      trials.n_robots, trials.keys[:, life])
        policy = NetworkPolicy(nets, trials.rows)
        if recorder is not None and life == 0:
            recorder.record(world)
        for _ in range(params.iterations):
            if world.done.all():
                break
            world.step(policy(world.observe(), ~world.done))
            if recorder is not None and life == 0:
                recorder.record(world)
        world.write(out, life)
        out.evaluations[:, life] = policy.evaluations
    return out
