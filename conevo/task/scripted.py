"""A scripted team that may read the whole state: the task's feasibility ceiling (decisions Z2).

It is not evolved and does not use the sensors; it shows that the rules can be satisfied inside
one lifetime and gives the ceiling that evolved teams are compared with. Plan, every iteration:

* the block the schema wants next is the *target*: the free block of that type nearest the
  zone (or one a robot already carries). As many robots as the join needs (Table II) go to
  places around it, grip it, and carry it together into the zone, where it joins;
* robots with nothing to do fetch the blocks of the next schema positions and wait with them
  on a ring outside the zone, so that the next target is close;
* a robot that was blocked by another keeps trying with a sideways nudge.

It drives robots by the motor outputs a controller would give (``move_mode = formula``), so it
plays by exactly the rules the networks play by.

With ``cooperate = False`` the team never puts two robots on one block: it joins only what
needs a single holder and stops where the schema first needs more, which measures the *solo
ceiling* of an environment (:func:`conevo.task.rules.solo_ceiling` computes it from the rules).

The plan hands out work in robot order, so robot 0 is not robot 9: the team is one
planner, not ten alike robots. With ``random_order`` the robots are taken in a fresh random
order at every iteration, which makes them exchangeable (any robot as likely as any other to
get any work); with ``specialties`` (a block type per robot) each robot works only on blocks
of its own type, a team of true specialists. The two are the teams on which the heterogeneity
test of :mod:`conevo.analysis.heterogeneity` is checked.
"""

from __future__ import annotations

import numpy as np

from conevo.task.environments import Environment
from conevo.task.outcome import Outcome, empty_outcome
from conevo.task.params import TaskParams
from conevo.task.reference import World
from conevo.task.trials import Trials
from conevo.validation import InputError

_APPROACH = 0.0155   # where helpers stand around a block (inside the grip reach of 0.018)
_STAGE_RING = 0.10   # where fetched blocks wait, from the zone centre
_STAGERS = 6         # at most this many robots wait with fetched blocks


class ScriptedTeam:
    """Privileged controller of every robot of every arena of a :class:`World`."""

    def __init__(self, world: World, rng: np.random.Generator, cooperate: bool = True,
                 specialties: np.ndarray | None = None, random_order: bool = False) -> None:
        if world.p.move_mode != "formula":
            raise InputError("the scripted team drives robots with move_mode = formula")
        if specialties is not None and np.shape(specialties) != (world.R,):
            raise InputError(f"specialties must give one block type per robot ({world.R})")
        self.w = world
        self.rng = rng
        self.cooperate = cooperate
        self.specialties = None if specialties is None else np.asarray(specialties, np.int64)
        self.random_order = random_order
        self.schema = world.env.schema_types()
        self.zone = np.asarray(world.p.zone_center)
        self.task = np.full((world.B, world.R), -1)       # block each robot works on
        self.slot = np.full((world.B, world.NB), -1)      # staging place of each block
        self.angle = np.full((world.B, world.R), np.nan)  # where a helper stands at its block
        self.target = np.full(world.B, -1)                # block being joined next
        self.last_pos = world.rpos.copy()

    def outputs(self) -> np.ndarray:
        """Motor outputs ``[B, R, 3]`` for the coming iteration."""
        out = np.zeros((self.w.B, self.w.R, 3))
        out[..., :2] = 0.5
        for b in range(self.w.B):
            if not self.w.done[b]:
                self._plan(b, out[b])
        self.last_pos = self.w.rpos.copy()
        return out

    # ------------------------------------------------------------------ planning
    def _plan(self, b: int, out: np.ndarray) -> None:
        w = self.w
        present = np.nonzero(w.present[b])[0]
        if self.random_order:
            present = self.rng.permutation(present)
        free = ~w.connected[b]
        # forget tasks on blocks that are gone
        for i in present:
            if self.task[b, i] >= 0 and not free[self.task[b, i]]:
                self.task[b, i] = -1
                self.angle[b, i] = np.nan
        hi = w.hi[b]
        target, need = self._target(b)
        if target >= 0:
            crew = [i for i in present if self.task[b, i] == target]
            others = [i for i in present if i not in crew
                      and self._fits(i, int(w.btype[target]))]
            # carriers of other blocks are not pulled off them; idle robots come first
            others.sort(key=lambda i: (w.holding[b, i] >= 0,
                                       self._dist(w.rpos[b, i], w.bpos[b, target])))
            while len(crew) < need and others:
                i = others.pop(0)
                if w.holding[b, i] >= 0 and w.holding[b, i] != target:
                    continue
                self.task[b, i] = target
                crew.append(i)
        # idle robots fetch the blocks of the coming schema positions
        wanted = list(self.schema[hi + 1:]) if w.p.build_mode == "sequential" else []
        taken = {int(self.task[b, i]) for i in present if self.task[b, i] >= 0}
        staged = sum(1 for i in present if self.task[b, i] >= 0 and self.task[b, i] != target)
        for i in present:
            if self.task[b, i] >= 0 or staged >= _STAGERS or not wanted:
                continue
            pick = next((k for k, kind in enumerate(wanted) if self._fits(i, kind)), None)
            if pick is None:
                continue
            kind = wanted.pop(pick)
            pool = [j for j in np.nonzero(free & (w.btype == kind))[0] if j not in taken]
            if pool:
                j = min(pool, key=lambda j: self._dist(w.rpos[b, i], w.bpos[b, j]))
                self.task[b, i] = j
                taken.add(int(j))
                staged += 1
        for i in present:
            self._drive(b, i, target, out[i])

    def _fits(self, i: int, kind: int) -> bool:
        """Whether robot ``i`` works on blocks of type ``kind`` (any, without specialties)."""
        return self.specialties is None or self.specialties[i] == kind

    def _target(self, b: int) -> tuple[int, int]:
        """The free block to join next and the holders it needs (-1 when none).

        Once chosen, a target is kept until it joins, so that a crew is never abandoned.
        """
        w = self.w
        rules = w.rules.join[w.lo[b], w.hi[b]]
        j = self.target[b]
        if j >= 0 and not w.connected[b, j] and rules[w.btype[j], 2] > 0:
            return int(j), int(rules[w.btype[j], 2])
        best, need, best_d = -1, 0, np.inf
        for j in np.nonzero(~w.connected[b])[0]:
            k = rules[w.btype[j], 2]
            if k == 0 or (k > 1 and not self.cooperate):
                continue
            held = (w.holding[b] == j).any()
            d = self._dist(w.bpos[b, j], self.zone) - (1.0 if held else 0.0)
            if d < best_d:
                best, need, best_d = int(j), int(k), d
        self.target[b] = best
        return best, need

    def _drive(self, b: int, i: int, target: int, out: np.ndarray) -> None:
        w = self.w
        j = self.task[b, i]
        if j < 0:
            self._go(b, i, self._park(b, i), out)
            return
        holding = w.holding[b, i]
        if holding >= 0 and holding != j:
            out[2] = 1.0  # let go of anything else
            return
        if holding == j:
            crew = (w.holding[b] == j).sum()
            if j == target:
                k = w.rules.join[w.lo[b], w.hi[b], w.btype[j], 2]
                if crew >= k:
                    self._go(b, i, w.rpos[b, i] + (self.zone - w.bpos[b, j]), out)
                return  # hold on and wait for the helpers
            self._go(b, i, w.rpos[b, i] + (self._stage(b, j) - w.bpos[b, j]), out)
            return
        # grip from arm's length, so that the block keeps room around it for helpers
        spot = self._approach_spot(b, i, j)
        if self._dist(w.rpos[b, i], spot) < 0.003 and self._nearest_block(b, i) == j and \
                self._dist(w.rpos[b, i], w.bpos[b, j]) <= w.p.grip_reach:
            out[2] = 1.0
        else:
            self._go(b, i, spot, out)

    # ------------------------------------------------------------------ geometry
    def _go(self, b: int, i: int, goal: np.ndarray, out: np.ndarray) -> None:
        """Outputs that step robot i toward ``goal`` (at most d_max / 2 per axis)."""
        w = self.w
        half = w.p.d_max / 2
        d = w.delta(w.rpos[b, i], np.asarray(goal))
        step = np.clip(d, -half, half)
        stuck = np.allclose(w.rpos[b, i], self.last_pos[b, i]) and np.abs(d).max() > 1e-3
        if stuck:  # blocked last time: try a sideways nudge
            side = np.array([-step[1], step[0]]) * self.rng.choice([-1.0, 1.0])
            step = np.clip(step * 0.3 + side + self.rng.normal(0, 0.004, 2), -half, half)
        out[0] = 0.5 + step[0] / w.p.d_max
        out[1] = 0.5 + step[1] / w.p.d_max
        out[2] = 0.0

    def _dist(self, a: np.ndarray, c: np.ndarray) -> float:
        d = self.w.delta(np.asarray(a), np.asarray(c))
        return float(np.hypot(d[0], d[1]))

    def _nearest_block(self, b: int, i: int) -> int:
        w = self.w
        d2 = w.dist2(w.rpos[b, i][None], w.bpos[b])
        d2[w.connected[b]] = np.inf
        return int(np.argmin(d2))

    def _approach_spot(self, b: int, i: int, j: int) -> np.ndarray:
        """A place next to block j, clear of other robots and of other blocks.

        The angle is kept until the robot is blocked, so that helpers do not dance around.
        """
        w = self.w
        stuck = np.allclose(w.rpos[b, i], self.last_pos[b, i])
        if np.isnan(self.angle[b, i]) or stuck:
            others = [k for k in np.nonzero(w.present[b])[0] if k != i]
            blocks = [k for k in np.nonzero(~w.connected[b])[0] if k != j]
            best, best_score = 0.0, -np.inf
            for angle in np.linspace(0, 2 * np.pi, 24, endpoint=False):
                spot = self._spot(b, j, angle)
                clear = min([self._dist(spot, w.rpos[b, k]) for k in others] + [1.0])
                apart = min([self._dist(spot, w.bpos[b, k]) for k in blocks] + [1.0])
                score = min(clear - 2 * w.p.robot_radius, apart - _APPROACH - 0.002)
                score -= 0.05 * self._dist(spot, w.rpos[b, i])  # prefer the near side
                if score > best_score:
                    best, best_score = angle, score
            self.angle[b, i] = best
        return self._spot(b, j, self.angle[b, i])

    def _spot(self, b: int, j: int, angle: float) -> np.ndarray:
        r = self.w.p.robot_radius
        spot = self.w.bpos[b, j] + _APPROACH * np.array([np.cos(angle), np.sin(angle)])
        return np.clip(spot, r, 1 - r)

    def _stage(self, b: int, j: int) -> np.ndarray:
        """Where block j waits: its own place on a ring outside the zone."""
        if self.slot[b, j] < 0:
            used = set(self.slot[b][self.slot[b] >= 0].tolist())
            d = self.w.bpos[b, j] - self.zone
            home = np.arctan2(d[1], d[0])
            free = [k for k in range(self.w.NB) if k not in used]
            angles = 2 * np.pi * np.asarray(free) / self.w.NB
            gap = np.abs(np.angle(np.exp(1j * (angles - home))))
            self.slot[b, j] = free[int(np.argmin(gap))]
        angle = 2 * np.pi * self.slot[b, j] / self.w.NB
        return self.zone + _STAGE_RING * np.array([np.cos(angle), np.sin(angle)])

    def _park(self, b: int, i: int) -> np.ndarray:
        """Idle robots stay where they are unless they block the zone's approaches."""
        w = self.w
        d = w.rpos[b, i] - self.zone
        dist = np.hypot(d[0], d[1])
        if dist < 1.6 * _STAGE_RING:
            return self.zone + d / max(dist, 1e-9) * 1.8 * _STAGE_RING
        return w.rpos[b, i]


def run_scripted(params: TaskParams, env: Environment, trials: Trials,
                 rng: np.random.Generator, recorder=None, cooperate: bool = True,
                 specialties: np.ndarray | None = None, random_order: bool = False) -> Outcome:
    """Every lifetime of every trial played by the scripted team (NumPy rules); with
    ``specialties`` (a block type per robot slot) each robot keeps to its type, with
    ``random_order`` the robots are taken in a fresh random order at every iteration."""
    trials.check(env, 1 << 30)
    out = empty_outcome(trials.n_trials, trials.lifetimes, trials.slots, len(env.schema),
                        trials.n_robots)
    for life in range(trials.lifetimes):
        world = World(params, env, trials.robots[:, life], trials.blocks[:, life],
                      trials.n_robots, trials.keys[:, life])
        team = ScriptedTeam(world, rng, cooperate, specialties, random_order)
        if recorder is not None and life == 0:
            recorder.record(world)
        for _ in range(params.iterations):
            if world.done.all():
                break
            world.step(team.outputs())
            if recorder is not None and life == 0:
                recorder.record(world)
        world.write(out, life)
    return out
