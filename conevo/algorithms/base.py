"""The ask/tell interface that every strategy of conevo speaks.

A strategy knows nothing of the task it optimises. Each generation it is asked for candidates,
somebody evaluates them, and it is told their fitness::

    strategy = NEAT(NEATConfig.stanley2002(num_inputs=2, num_outputs=1), seed=0)
    while not done:
        candidates = strategy.ask()          # Candidates: a sequence, plus one batch of nets
        fitness = evaluate(candidates)       # any evaluator; higher is better
        strategy.tell(fitness)

``Candidates`` carries the whole generation as one batch of :mod:`conevo.networks` arrays
(``nets``) and, per candidate, the rows of that batch it is made of (``rows``): one row for
NEAT and ESP, one per robot for a CONE-2 team. A batch evaluator runs ``nets`` and reads
``rows``; a simple one calls ``candidates[i].network()``.

``state_dict()`` returns only JSON scalars, lists, dicts and NumPy arrays (no pickles) and
includes the random generator's state, so ``from_state_dict(state_dict())`` continues
bit-identically.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from conevo.networks import DenseNet, DenseNets, GraphNet, GraphNets
from conevo.validation import InputError

Nets = DenseNets | GraphNets
Network = DenseNet | GraphNet


@dataclass(frozen=True)
class Candidate:
    """One candidate of a generation: a network, or a team of networks (one per robot)."""

    nets: Nets
    rows: np.ndarray

    @property
    def team_size(self) -> int:
        return int(self.rows.shape[0])

    def network(self, member: int = 0) -> Network:
        """A fresh stateful network of team member ``member`` (0 for single networks)."""
        return self.nets.network(int(self.rows[member]))

    def networks(self) -> list[Network]:
        """A fresh stateful network for every team member."""
        return [self.network(m) for m in range(self.team_size)]


@dataclass(frozen=True)
class Candidates(Sequence):
    """A generation: ``nets`` holds every distinct network, ``rows [n, team]`` the rows of
    each candidate, and ``groups [n]``, where the strategy has them, the group (NEAT: species
    id) of each candidate, for evaluators that treat groups alike (NEAT C++'s pole test)."""

    nets: Nets
    rows: np.ndarray
    groups: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.rows.ndim != 2 or (self.rows.size and self.rows.max() >= self.nets.size):
            raise InputError("rows must be [candidates, team] rows of nets")
        if self.groups is not None and self.groups.shape != self.rows.shape[:1]:
            raise InputError("groups must hold one label per candidate")

    def __len__(self) -> int:
        return int(self.rows.shape[0])

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        return Candidate(self.nets, self.rows[i])

    @property
    def team_size(self) -> int:
        return int(self.rows.shape[1])


class Strategy(ABC):
    """Base class: construction, ``ask``, ``tell``, ``best`` and exact checkpoints."""

    #: Registry name used in checkpoints.
    name: str = "strategy"

    @abstractmethod
    def ask(self) -> Candidates:
        """The candidates of the current generation (the same object until ``tell``)."""

    @abstractmethod
    def tell(self, fitness: np.ndarray) -> None:
        """Fitness of the candidates from the last ``ask`` (higher is better); ends a generation."""

    @abstractmethod
    def best(self) -> Candidate:
        """The fittest candidate seen so far (best-ever, by the fitness told)."""

    @property
    @abstractmethod
    def generation(self) -> int:
        """Number of completed generations (``tell`` calls)."""

    @abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: JSON values and NumPy arrays only."""

    @classmethod
    @abstractmethod
    def from_state_dict(cls, state: dict[str, Any]) -> Strategy:
        """A strategy that continues exactly where ``state`` was taken."""


def make_rng(seed: int | np.random.Generator) -> np.random.Generator:
    """A seeded generator from an integer seed, or the caller's own generator."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, (bool, float)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a non-negative integer or a numpy Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


def rng_state(rng: np.random.Generator) -> dict[str, Any]:
    """The generator's full state as JSON values."""
    return rng.bit_generator.state


def rng_from_state(state: dict[str, Any]) -> np.random.Generator:
    """A generator restored from :func:`rng_state` (PCG64 only)."""
    if state.get("bit_generator") != "PCG64":
        raise InputError(f"unsupported bit generator {state.get('bit_generator')!r}")
    bg = np.random.PCG64()
    bg.state = state
    return np.random.Generator(bg)


def cauchy(rng: np.random.Generator, scale: float, cap: float, size) -> np.ndarray:
    """Cauchy(0, scale) draws, each resampled until |x| <= cap (ESP's burst-mutation noise).

    Sampled as ``scale * tan(pi * (u - 0.5))``, the inverse CDF (Gomez's ``rndCauchy``).
    """
    out = scale * scalar_tan(np.pi * (rng.random(size) - 0.5))
    bad = np.abs(out) > cap
    while bad.any():
        out[bad] = scale * scalar_tan(np.pi * (rng.random(int(bad.sum())) - 0.5))
        bad = np.abs(out) > cap
    return out


def scalar_tan(x: np.ndarray) -> np.ndarray:
    """``tan`` of each element through the C library's scalar ``tan`` (``math.tan``).

    NumPy's ``np.tan`` switches to its own SIMD kernels on AVX-512 CPUs, which differ from the
    C library in the last bit of some values, so a seed would mutate ESP's weights differently
    on such a machine; the scalar function gives the C library's bits whatever the CPU's
    vector width (NEAT's mutation uses it too, :mod:`conevo.algorithms.neat_genome`).
    """
    x = np.asarray(x, dtype=float)
    return np.fromiter(map(math.tan, x.ravel()), float, x.size).reshape(x.shape)
