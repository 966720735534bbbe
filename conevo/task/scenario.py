"""Starting scenes: where the blocks and robots of each lifetime begin (decisions B3-B5).

Blocks are placed first, then robots, each uniformly inside the arena and rejected when its
disc would touch the construction zone or another object. Placing the blocks first means the
blocks of a scene do not depend on how many robots it holds; a team smaller than the scene uses
its first robots. Each lifetime also carries a 64-bit noise key (see :mod:`conevo.task.noise`).

Random placement slows down sharply as the discs fill the arena (random sequential adsorption
jams near 55 % cover), so a scene whose discs would cover more than :data:`MAX_COVER` of the
arena outside the zone is refused before any is drawn: 10 robots and 10 blocks of the paper
cover 0.4 %; the limit allows about 1,100 robots of the paper's size, placed in 1.3 s
per lifetime.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conevo.task.environments import Environment
from conevo.task.params import TaskParams
from conevo.validation import InputError

_MAX_TRIES = 100_000
#: Largest share of the arena outside the zone that a scene's discs may cover.
MAX_COVER = 0.35


@dataclass(frozen=True)
class Scenarios:
    """Starting scenes of ``L`` lifetimes.

    ``robots [L, R, 2]``, ``blocks [L, NB, 2]`` positions; ``keys [L]`` motor-noise keys.
    """

    robots: np.ndarray
    blocks: np.ndarray
    keys: np.ndarray

    @property
    def lifetimes(self) -> int:
        return self.robots.shape[0]

    @property
    def max_robots(self) -> int:
        return self.robots.shape[1]

    def for_trials(self, trials: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same scenes for every one of ``trials`` team trials (common random numbers)."""
        tile = (trials,) + (1,) * 3
        return (np.tile(self.robots[None], tile), np.tile(self.blocks[None], tile),
                np.tile(self.keys[None], (trials, 1)))


def draw_scenarios(params: TaskParams, env: Environment, n_robots: int, lifetimes: int,
                   rng: np.random.Generator) -> Scenarios:
    """Random starting scenes for ``lifetimes`` lifetimes of up to ``n_robots`` robots."""
    if n_robots < 1 or lifetimes < 1:
        raise InputError("a scenario needs at least one robot and one lifetime")
    check_placeable(params, env, n_robots)
    robots = np.empty((lifetimes, n_robots, 2))
    blocks = np.empty((lifetimes, env.n_blocks, 2))
    for life in range(lifetimes):
        placed: list[tuple[float, float, float]] = []
        for b in range(env.n_blocks):
            blocks[life, b] = _place(params, params.block_radius, placed, rng)
        for r in range(n_robots):
            robots[life, r] = _place(params, params.robot_radius, placed, rng)
    keys = rng.integers(0, 2**63, size=lifetimes, dtype=np.int64).astype(np.uint64)
    return Scenarios(robots, blocks, keys)


def check_placeable(params: TaskParams, env: Environment, n_robots: int) -> None:
    """Raise ``ValueError`` when ``n_robots`` robots and the blocks of ``env`` would cover more
    than :data:`MAX_COVER` of the arena outside the zone (they could not be placed)."""
    discs = n_robots * params.robot_radius ** 2 + env.n_blocks * params.block_radius ** 2
    cover = math.pi * discs / (params.arena_size ** 2 - math.pi * params.zone_radius ** 2)
    if cover > MAX_COVER:
        raise InputError(f"{n_robots} robots and {env.n_blocks} blocks would cover "
                         f"{cover:.0%} of the arena, more than the {MAX_COVER:.0%} that random "
                         "placement can fill: use fewer robots or smaller discs")


def _place(params: TaskParams, radius: float, placed: list[tuple[float, float, float]],
           rng: np.random.Generator) -> tuple[float, float]:
    zx, zy = params.zone_center
    for _ in range(_MAX_TRIES):
        x, y = rng.uniform(radius, params.arena_size - radius, size=2)
        if np.hypot(x - zx, y - zy) < params.zone_radius + radius:
            continue
        if all(np.hypot(x - px, y - py) >= radius + pr for px, py, pr in placed):
            placed.append((x, y, radius))
            return x, y
    raise InputError("could not place every object without overlap; the arena is too crowded")
