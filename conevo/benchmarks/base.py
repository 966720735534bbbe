"""What a classic benchmark offers the runner: batched evaluation, a success test, presets.

A benchmark task evaluates a whole generation at once (compiled, batched) and says which
candidates meet its success test. ``evaluations`` counts networks evaluated, as Stanley &
Miikkulainen (2002) count them: the fitness episodes of the networks of a generation; the
extra tests of a success check (DPNV's 100,000-step and generalisation tests of a champion)
are not counted, as in the paper.

Each task names the configuration its publication used for each algorithm
(:meth:`BenchmarkTask.neat_config`, :meth:`BenchmarkTask.esp_config`); ``overrides`` change any
field of it, so that a preset value can be put back to another source's (``conevo benchmark
--set neat.FIELD=VALUE``).
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from conevo.algorithms.base import Candidate, Candidates, Strategy
from conevo.algorithms.esp import ESP, Breeding, ESPConfig
from conevo.algorithms.neat import NEAT, NEATConfig
from conevo.networks import DenseLayout
from conevo.validation import InputError, is_int


@dataclass
class Evaluation:
    """Result of evaluating one generation."""

    fitness: np.ndarray          # [n] higher is better
    solved: np.ndarray           # [n] bool: the candidate passes the task's success test
    evaluations: int             # networks evaluated for this generation
    info: dict[str, Any] = field(default_factory=dict)


class BenchmarkTask(ABC):
    """A benchmark: its network interface, a batched evaluation and the algorithm presets."""

    name: str = "task"
    num_inputs: int = 0
    num_outputs: int = 0
    #: A run that has not solved the task after this many evaluations counts as failed.
    max_evaluations: int = 0

    def __init__(self, budget: int | None = None) -> None:
        """``budget``: evaluations after which a run counts as failed (default: the
        publication's, :attr:`max_evaluations`)."""
        if budget is not None:
            if not is_int(budget) or budget < 1:
                raise InputError(f"{self.name} task.budget must be a positive integer, "
                                 f"got {budget!r}")
            self.max_evaluations = int(budget)

    def start_run(self) -> None:  # noqa: B027 (most tasks keep nothing between generations)
        """Forget what earlier generations taught the task (called before each run)."""

    @abstractmethod
    def evaluate(self, candidates: Candidates) -> Evaluation:
        """Fitness and success of every candidate of a generation."""

    def winner_stats(self, candidate: Candidate) -> dict[str, Any]:
        """Extra figures about a solving candidate (e.g. a generalisation score)."""
        return {}

    def neat_config(self, **overrides: Any) -> NEATConfig:
        """The NEAT preset of the publication this benchmark is compared with."""
        raise InputError(f"{self.name} has no NEAT preset")

    def esp_config(self, **overrides: Any) -> ESPConfig:
        """The ESP preset of the publication this benchmark is compared with."""
        raise InputError(f"{self.name} has no ESP preset")

    def make_strategy(self, algo: str, seed: int,
                      overrides: dict[str, Any] | None = None) -> Strategy:
        """``algo``'s preset for this task, with ``overrides`` of its configuration fields."""
        if algo == "neat":
            return NEAT(self.neat_config(**(overrides or {})), seed)
        if algo == "esp":
            return ESP(self.esp_config(**(overrides or {})), seed)
        raise InputError(f"{self.name}: unknown algorithm {algo!r} (expected 'neat' or 'esp')")


def preset_keys() -> dict[str, frozenset[str]]:
    """The fields an override may change in each algorithm's preset: NEATConfig's; ESPConfig's
    and Breeding's (less the network layout, which the benchmark sets)."""
    esp = ({f.name for f in dataclasses.fields(ESPConfig)} - {"layout", "breeding"}
           | {f.name for f in dataclasses.fields(Breeding)})
    return {"neat": frozenset(f.name for f in dataclasses.fields(NEATConfig)),
            "esp": frozenset(esp)}


def neat_preset(base: NEATConfig, overrides: dict[str, Any]) -> NEATConfig:
    """``base`` with ``overrides`` (NEATConfig fields; an unknown name is a ValueError)."""
    check_names(overrides, preset_keys()["neat"], "neat")
    return dataclasses.replace(base, **overrides)


def esp_preset(layout: DenseLayout, overrides: dict[str, Any], **preset: Any) -> ESPConfig:
    """``ESPConfig.gomez(layout, **preset)`` with ``overrides`` (ESPConfig or Breeding fields;
    an unknown name is a ValueError). A changed ``subpop_size`` keeps Gomez's 10 trials per
    neuron unless ``trials_per_generation`` is given too."""
    check_names(overrides, preset_keys()["esp"], "esp")
    return ESPConfig.gomez(layout, **{**preset, **overrides})


def check_names(overrides: dict[str, Any], known: frozenset[str], section: str) -> None:
    """Raise a ValueError naming the first override that is not a field of ``section``."""
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise InputError(f"unknown {section} option {unknown[0]!r}")
