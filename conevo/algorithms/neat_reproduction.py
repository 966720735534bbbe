"""NEAT's reproduction, pure: the offspring each species is given, the parents it keeps, and
the plan of each child (which uniforms decide it, and how it is bred) that
:meth:`conevo.algorithms.neat.NEAT._plan` fills."""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np


class Draw(IntEnum):
    """The uniforms that decide one bred child, by column of its row: mutation only, else a
    mate from another species (its champion) or from the pool; mom from the pool; weights
    averaged; left unmutated; add node, sensor, link; weights; toggle, re-enable (the last two
    drawn only when their probabilities are set)."""

    MUTATE_ONLY = 0
    MOM = 1
    INTERSPECIES = 2
    MATE = 3
    AVERAGE = 4
    UNMUTATED = 5
    ADD_NODE = 6
    ADD_SENSOR = 7
    ADD_LINK = 8
    WEIGHTS = 9
    TOGGLE = 10
    REENABLE = 11


class Plan(NamedTuple):
    """How each child of a generation is bred (one entry per child): its parents (``dad``
    -1: a copy of ``mom``), which is fitter (1 mom, -1 dad, 0 a tie), whether matching
    weights are averaged, whether its weights are mutated, and its other mutations in order."""

    mom: np.ndarray
    dad: np.ndarray
    better: np.ndarray
    average: np.ndarray
    perturb: np.ndarray
    ops: list[tuple[str, ...]]


def offspring_counts(mean_fitness: np.ndarray, eligible: np.ndarray, total: int) -> np.ndarray:
    """Offspring per species, proportional to the mean fitness of the eligible species.

    A species' summed shared fitness is its mean fitness (each member's fitness divided by the
    species size). Counts are rounded by largest remainder (ties to the earlier species) so
    they add up to ``total``; if no eligible species has fitness above zero, they share by count.
    """
    share = np.where(eligible, np.asarray(mean_fitness, np.float64), 0.0)
    if share.sum() <= 0.0:
        share = np.asarray(eligible, np.float64)
    if share.sum() <= 0.0:
        share = np.ones(share.shape[0])
    exact = share / share.sum() * total
    counts = np.floor(exact).astype(np.int64)
    rest = total - int(counts.sum())
    counts[np.argsort(-(exact - counts), kind="stable")[:rest]] += 1
    return counts


def survivors(sizes: np.ndarray, threshold: float) -> np.ndarray:
    """Parents kept in species of ``sizes`` members: floor(threshold·size) + 1, as NEAT C++."""
    sizes = np.asarray(sizes, np.int64)
    return np.minimum(sizes, np.floor(threshold * sizes).astype(np.int64) + 1)
