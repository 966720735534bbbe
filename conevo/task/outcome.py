"""What a batch of team trials returns, whichever engine ran it.

Shapes: ``T`` trials, ``L`` lifetimes per trial, ``R`` robot slots, ``n`` schema length.
Fitness values are normalised by the environment's R_max (decisions F4), so a team's
``team_fitness`` is the fraction of the schema's reward it connected.

Cooperation is recorded join by join: how many robots the join required (Table II: 1 for the
seed and A-B joins, 2 for B-C, 3 for B-B) and how many held the block when it joined. A
*cooperative join* is one that required 2 or 3 robots; a block carried by two robots into an
A-B join is co-held but its join is not cooperative. ``co_hold_steps`` counts block-steps
during which a block was held by at least two robots at the end of the step.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass
class Outcome:
    fitness: np.ndarray       # [T, L, R] robot fitness g / R_max with the time decay (F3)
    reward: np.ndarray        # [T, L, R] the same without decay (lambda = 0)
    shaping: np.ndarray       # [T, L, R] delivery credit (selection only, never reported)
    team_fitness: np.ndarray  # [T, L] rewards of the connected blocks / R_max
    grips: np.ndarray         # [T, L, R, 3] successful grips of A, B, C blocks
    switches: np.ndarray      # [T, L, R] grips of a type other than the previous grip's
    hold_steps: np.ndarray    # [T, L, R, 3] iterations spent holding A, B, C blocks
    connections: np.ndarray   # [T, L] blocks connected
    connect_time: np.ndarray  # [T, L, n] iteration (1-based) of the m-th connection, -1 if none
    connect_required: np.ndarray  # [T, L, n] robots the m-th connection required, 0 if none
    connect_holders: np.ndarray   # [T, L, n] robots holding its block when it joined, 0 if none
    co_hold_steps: np.ndarray     # [T, L] block-steps with >= 2 holders
    cooperative_fitness: np.ndarray  # [T, L] rewards of the cooperative joins / R_max
    robot_cooperative_joins: np.ndarray  # [T, L, R] cooperative joins each robot took part in
    evaluations: np.ndarray   # [T, L] robot-steps whose network inputs or state changed
    steps: np.ndarray         # [T, L] iterations run (a lifetime ends when the schema is done)
    n_robots: np.ndarray      # [T] team size of each trial

    @property
    def trials(self) -> int:
        return int(self.team_fitness.shape[0])

    def robot_steps(self) -> int:
        """Robot-steps simulated (iterations run times team size, summed)."""
        return int((self.steps.sum(axis=1) * self.n_robots).sum())

    def selection_fitness(self) -> np.ndarray:
        """``[T, R]`` what selection sees per robot: decayed fitness plus shaping, lifetime mean."""
        return (self.fitness + self.shaping).mean(axis=1)

    def skipped_share(self) -> float:
        """Share of the robot-steps whose network evaluation the engine could skip (their
        inputs and network state repeated the previous step's)."""
        steps = self.robot_steps()
        return 1.0 - float(self.evaluations.sum()) / steps if steps else 0.0

    def cooperative_joins(self) -> np.ndarray:
        """``[T, L]`` joins that required 2 or 3 robots."""
        return (self.connect_required >= 2).sum(axis=2)

    def joins_by_robots_required(self) -> np.ndarray:
        """``[T, L, 3]`` joins that required 1, 2 and 3 robots."""
        return np.stack([(self.connect_required == k).sum(axis=2) for k in (1, 2, 3)], axis=2)

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The result arrays an engine fills, in :data:`LAYOUT`'s order (every field but
        ``n_robots``): what a compiled kernel, which takes no dataclass, is given."""
        return tuple(getattr(self, name) for name in LAYOUT)

    def equal(self, other: Outcome) -> list[str]:
        """Names of the fields that differ from ``other`` (empty when identical bit for bit)."""
        return [f.name for f in fields(self)
                if not np.array_equal(getattr(self, f.name), getattr(other, f.name))]


#: How an engine's zeroed result arrays are shaped and filled, field by field in the order of
#: :class:`Outcome` (the order an engine's compiled kernel takes them in, :meth:`Outcome.arrays`):
#: the axes (``t`` trials, ``l`` lifetimes, ``r`` robot slots, ``n`` schema length, ``3`` block
#: types), the dtype and the value.
LAYOUT: dict[str, tuple[str, type, float]] = {
    "fitness": ("tlr", np.float64, 0), "reward": ("tlr", np.float64, 0),
    "shaping": ("tlr", np.float64, 0), "team_fitness": ("tl", np.float64, 0),
    "grips": ("tlr3", np.int64, 0), "switches": ("tlr", np.int64, 0),
    "hold_steps": ("tlr3", np.int64, 0), "connections": ("tl", np.int64, 0),
    "connect_time": ("tln", np.int64, -1), "connect_required": ("tln", np.int64, 0),
    "connect_holders": ("tln", np.int64, 0), "co_hold_steps": ("tl", np.int64, 0),
    "cooperative_fitness": ("tl", np.float64, 0), "robot_cooperative_joins": ("tlr", np.int64, 0),
    "evaluations": ("tl", np.int64, 0), "steps": ("tl", np.int64, 0),
}


def empty_outcome(trials: int, lifetimes: int, robots: int, length: int,
                  n_robots: np.ndarray) -> Outcome:
    """Zeroed result arrays for an engine to fill (:data:`LAYOUT`)."""
    size = {"t": trials, "l": lifetimes, "r": robots, "n": length, "3": 3}
    return Outcome(**{name: np.full(tuple(size[a] for a in axes), value, dtype)
                      for name, (axes, dtype, value) in LAYOUT.items()},
                   n_robots=np.asarray(n_robots, np.int64).copy())
