"""A batch of team trials: who plays (the network row of each robot), where each lifetime
starts (scenes)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from conevo.task.environments import Environment
from conevo.task.scenario import Scenarios
from conevo.validation import InputError


@dataclass(frozen=True)
class Trials:
    """``T`` team trials of ``L`` lifetimes each.

    ``rows [T, R]``: the network row each robot runs (-1 for an empty slot; a team of n uses
    slots 0..n-1); ``robots [T, L, R, 2]``, ``blocks [T, L, NB, 2]``: starting positions;
    ``keys [T, L]``: motor-noise keys.
    """

    rows: np.ndarray
    robots: np.ndarray
    blocks: np.ndarray
    keys: np.ndarray

    def __post_init__(self) -> None:
        t, r = self.rows.shape
        if self.robots.ndim != 4 or self.robots.shape[0] != t or self.robots.shape[2] < r \
                or self.robots.shape[3] != 2:
            raise InputError(f"robots must be [{t}, lifetimes, >={r}, 2], got {self.robots.shape}")
        lifetimes = self.robots.shape[1]
        if self.blocks.ndim != 4 or self.blocks.shape[:2] != (t, lifetimes):
            raise InputError(f"blocks must be [{t}, {lifetimes}, blocks, 2]")
        if self.keys.shape != (t, lifetimes):
            raise InputError(f"keys must be [{t}, {lifetimes}]")
        present = self.rows >= 0
        n = present.sum(axis=1)
        if (n < 1).any() or (present != (np.arange(r)[None, :] < n[:, None])).any():
            raise InputError("every team needs >= 1 robot, in its first slots (-1 marks empty)")

    @classmethod
    def build(cls, rows: np.ndarray, scenarios: Scenarios) -> Trials:
        """Trials that all start from the same scenes (common random numbers, decisions A9)."""
        rows = np.asarray(rows, dtype=np.int64)
        if rows.ndim != 2:
            raise InputError("rows must be [trials, robots]")
        if scenarios.max_robots < rows.shape[1]:
            raise InputError(f"the scenes hold {scenarios.max_robots} robots, "
                             f"the teams {rows.shape[1]}")
        robots, blocks, keys = scenarios.for_trials(rows.shape[0])
        return cls(rows, np.ascontiguousarray(robots[:, :, : rows.shape[1]]), blocks, keys)

    @property
    def n_trials(self) -> int:
        return int(self.rows.shape[0])

    @property
    def lifetimes(self) -> int:
        return int(self.robots.shape[1])

    @property
    def slots(self) -> int:
        return int(self.rows.shape[1])

    @property
    def n_robots(self) -> np.ndarray:
        return (self.rows >= 0).sum(axis=1)

    def check(self, env: Environment, n_nets: int) -> None:
        """Raise ``ValueError`` if the trials do not fit ``env`` or a batch of ``n_nets`` nets."""
        if self.blocks.shape[2] != env.n_blocks:
            raise InputError(f"environment {env.id} has {env.n_blocks} blocks, the scenes "
                             f"{self.blocks.shape[2]}")
        if self.rows.max() >= n_nets:
            raise InputError(f"rows refer to network {self.rows.max()} of {n_nets}")
