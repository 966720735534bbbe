"""NEAT's species: their record, speciation by compatibility distance, the steering of the
threshold toward a species count (JAIR 2004), and which species may breed (stagnation)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conevo.algorithms.neat_genome import Genome, assign_species, pack


@dataclass
class Species:
    """A species: its representative for speciation and its improvement record."""

    id: int
    representative: Genome
    best_fitness: float = -math.inf
    last_improved: int = 0  # generation of the last improvement (or of the founding)


def speciate(genomes: list[Genome], reps: list[Genome], c_excess: float, c_disjoint: float,
             c_weight: float, threshold: float,
             packed: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """Species index of each genome: the first representative with δ < threshold, in order;
    a genome that fits none founds species ``len(reps), len(reps)+1, ...`` and represents it.
    ``packed`` is ``pack(genomes)`` when the caller has it already.
    """
    g = pack(genomes, ("innov", "weight")) if packed is None else packed
    r = pack(reps, ("innov", "weight"))
    start = np.concatenate([r["start"], g["start"][1:] + r["start"][-1]])
    return assign_species(np.concatenate([r["innov"], g["innov"]]),
                          np.concatenate([r["weight"], g["weight"]]), start,
                          np.arange(len(reps), dtype=np.int64), c_excess, c_disjoint, c_weight,
                          threshold)


def steer_threshold(threshold: float, n_species: int, target: int, step: float,
                    floor: float) -> float:
    """JAIR's dynamic δt: raise it when there are too many species, lower it when too few."""
    if n_species > target:
        return threshold + step
    if n_species < target:
        return max(threshold - step, floor)
    return threshold


def eligible_species(last_improved: np.ndarray, generation: int, dropoff_age: int,
                     champion_species: int) -> np.ndarray:
    """Species allowed to breed: those that improved in the last ``dropoff_age`` generations,
    and the one holding the generation's champion (decisions H5)."""
    eligible = generation - np.asarray(last_improved) < dropoff_age
    eligible[champion_species] = True
    return eligible
