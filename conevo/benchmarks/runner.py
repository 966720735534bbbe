"""Benchmark runs: ask → evaluate → tell until a candidate is solved or the budget is spent.

Evaluations are counted two ways. ``evaluations`` is what each task's ``evaluate`` reports for
a generation, as Stanley & Miikkulainen (2002) count them (XOR and DPNV: every network of every
generation; DPV: in the solving generation, the networks up to the first solver).
``generation_evaluations`` counts whole generations, the solving one included (19 generations
of 200 networks: 3,800), the count of the ESP figures the paper quotes. Each published figure
says which count it is (``count`` of :data:`PUBLISHED`), and ``compared`` sets it beside the
measured mean of the same count. The run stops after the generation in which the first
solution appears. A run that finds no solution within ``task.max_evaluations`` counts as a
failure with the whole budget, in both counts. Runs of one benchmark get their seeds from
``np.random.SeedSequence(seed).spawn(runs)``, so run *k* is the same whatever ``runs`` is.
"""

from __future__ import annotations

import importlib
import inspect
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from conevo.benchmarks.base import BenchmarkTask, preset_keys
from conevo.networks import GraphNets
from conevo.overrides import split_sections
from conevo.validation import InputError, check_int_option

#: Task name -> "module:class" of its BenchmarkTask (imported on first use).
TASKS = {
    "xor": "conevo.benchmarks.xor:XOR",
    "dpv": "conevo.benchmarks.pole:DoublePoleVelocities",
    "dpnv": "conevo.benchmarks.pole:DoublePoleNoVelocities",
}
ALGOS = ("neat", "esp")
#: Runs per benchmark in the publications compared with.
DEFAULT_RUNS = {"xor": 100, "dpv": 20, "dpnv": 10}

#: The two counts of evaluations (module docstring): the key of each in a run's result.
COUNTS = {"to_solver": "evaluations", "generations": "generation_evaluations"}

#: Published figures (Stanley & Miikkulainen 2002, Table 1-3; ESP figures quoted there), each
#: with the count its ``mean_evaluations`` is in (:data:`COUNTS`): NEAT's as Stanley counts
#: them (XOR and DPNV every network of every generation, so either count), ESP's in whole
#: generations (DPV: 19 generations x 200 networks).
PUBLISHED: dict[tuple[str, str], dict[str, Any]] = {
    ("xor", "neat"): {"source": "Stanley & Miikkulainen 2002", "runs": 100, "success_rate": 1.0,
                      "count": "to_solver",
                      "mean_evaluations": 4755, "std_evaluations": 2553, "max_evaluations": 13459,
                      "mean_generations": 32, "mean_hidden_nodes": 2.35,
                      "mean_enabled_connections": 7.48},
    ("dpv", "neat"): {"source": "Stanley & Miikkulainen 2002", "runs": 120, "success_rate": 1.0,
                      "count": "to_solver", "mean_evaluations": 3600, "std_evaluations": 2704},
    ("dpv", "esp"): {"source": "Stanley & Miikkulainen 2002 (ESP, population 200)",
                     "count": "generations", "mean_evaluations": 3800},
    ("dpnv", "neat"): {"source": "Stanley & Miikkulainen 2002", "runs": 20, "success_rate": 1.0,
                       "count": "to_solver", "mean_evaluations": 33184, "std_evaluations": 21790,
                       "mean_generalization": 286},
    ("dpnv", "esp"): {"source": "Stanley & Miikkulainen 2002 (ESP, population 1,000)",
                      "count": "generations", "mean_evaluations": 169466,
                      "mean_generalization": 289},
}


def task_class(name: str) -> type[BenchmarkTask]:
    """The class of the benchmark task registered as ``name``."""
    if name not in TASKS:
        raise InputError(f"unknown benchmark {name!r} (expected one of {', '.join(TASKS)})")
    module, cls_name = TASKS[name].split(":")
    try:
        return getattr(importlib.import_module(module), cls_name)
    except (ImportError, AttributeError) as exc:
        raise InputError(f"benchmark {name!r} is not available: {exc}") from exc


def make_task(name: str, options: dict[str, Any] | None = None) -> BenchmarkTask:
    """The benchmark task registered as ``name``, built with ``options`` (its keywords)."""
    cls = task_class(name)
    options = options or {}
    known = set(inspect.signature(cls).parameters)
    unknown = sorted(set(options) - known)
    if unknown:
        raise InputError(f"unknown {name} task option {unknown[0]!r}"
                         + (f" (options: {', '.join(sorted(known))})" if known else ""))
    return cls(**options)


def split_settings(task_name: str, algo: str, settings: dict[str, Any]
                   ) -> tuple[dict[str, Any], dict[str, Any]]:
    """``--set`` values in the grammar of :mod:`conevo.overrides` (``neat.FIELD``,
    ``esp.FIELD``, ``task.OPTION`` or a bare key) as (overrides of ``algo``'s preset, task
    options); a field of the algorithm not run is refused."""
    if algo not in ALGOS:
        raise InputError(f"unknown algorithm {algo!r} (expected one of {', '.join(ALGOS)})")
    task_keys = frozenset(inspect.signature(task_class(task_name)).parameters)
    keys = {**preset_keys(), "task": task_keys}
    sections = split_sections(settings, keys)
    for other in ALGOS:
        if other != algo and sections[other]:
            raise InputError(f"{other}.{next(iter(sections[other]))}: {other} options need "
                             f"--algo {other}")
    return sections[algo], sections["task"]


@dataclass
class RunResult:
    """One run: whether and when it solved the task, and the winner's figures."""

    seed: int
    solved: bool
    evaluations: int             # as the task counts them, up to its first solver
    generations: int
    wall_s: float
    generation_evaluations: int = 0  # every network of every generation run
    hidden_nodes: int | None = None
    enabled_connections: int | None = None
    winner: dict[str, Any] = field(default_factory=dict)


def run_once(task: BenchmarkTask, algo: str, seed: int,
             overrides: dict[str, Any] | None = None) -> RunResult:
    """One run of ``algo`` on ``task`` from ``seed`` (``overrides``: fields of its preset)."""
    start = time.perf_counter()
    strategy = task.make_strategy(algo, seed, overrides)
    task.start_run()
    evaluations = generations = whole = 0
    while evaluations < task.max_evaluations:
        candidates = strategy.ask()
        ev = task.evaluate(candidates)
        evaluations += ev.evaluations
        whole += len(candidates)
        generations += 1
        if ev.solved.any():
            solved = np.flatnonzero(ev.solved)
            i = int(solved[np.argmax(ev.fitness[solved])])
            winner = task.winner_stats(candidates[i])
            hidden, links = graph_size(candidates.nets, int(candidates.rows[i, 0]))
            return RunResult(seed, True, evaluations, generations, time.perf_counter() - start,
                             whole, hidden, links, winner)
        strategy.tell(ev.fitness)
    return RunResult(seed, False, task.max_evaluations, generations,
                     time.perf_counter() - start, task.max_evaluations)


def graph_size(nets: Any, row: int) -> tuple[int | None, int | None]:
    """Hidden nodes and links of graph ``row`` (None for other network formats)."""
    if not isinstance(nets, GraphNets):
        return None, None
    n_compute = int(nets.n_compute[row])
    return n_compute - nets.n_outputs, int(nets.in_start[row, n_compute])


def run_seeds(seed: int, runs: int) -> list[int]:
    """Per-run seeds derived from the base seed."""
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(runs)]


def benchmark(task_name: str, algo: str, runs: int, seed: int = 0,
              progress: Callable[[RunResult], None] | None = None,
              overrides: dict[str, Any] | None = None,
              task_options: dict[str, Any] | None = None) -> dict[str, Any]:
    """``runs`` runs of ``algo`` on ``task_name``, aggregated (the CLI's JSON).

    ``overrides`` change fields of the algorithm's preset, ``task_options`` the task's
    options; both are recorded in the result."""
    if algo not in ALGOS:
        raise InputError(f"unknown algorithm {algo!r} (expected one of {', '.join(ALGOS)})")
    check_int_option("runs", runs)
    check_int_option("seed", seed, 0)
    task = make_task(task_name, task_options)
    _warm_up(task, algo, overrides)
    results = []
    for s in run_seeds(seed, runs):
        results.append(run_once(task, algo, s, overrides))
        if progress is not None:
            progress(results[-1])
    out = summarize(task, algo, seed, results)
    out["overrides"] = dict(overrides or {})
    out["task_options"] = dict(task_options or {})
    return out


def _warm_up(task: BenchmarkTask, algo: str, overrides: dict[str, Any] | None) -> None:
    """One untimed generation, so that loading compiled code is not charged to run 1; it
    also checks the overrides before the first run."""
    strategy = task.make_strategy(algo, 0, overrides)
    task.start_run()
    strategy.tell(task.evaluate(strategy.ask()).fitness)


def summarize(task: BenchmarkTask, algo: str, seed: int,
              results: list[RunResult]) -> dict[str, Any]:
    """The aggregate figures of a list of runs."""
    evals = np.array([r.evaluations for r in results], np.float64)
    winners = [r for r in results if r.solved]

    def mean_of(values: list) -> float | None:
        values = [v for v in values if v is not None]
        return float(np.mean(values)) if values else None

    out: dict[str, Any] = {
        "task": task.name, "algo": algo, "runs": len(results), "seed": seed,
        "budget": task.max_evaluations,
        "success_rate": len(winners) / len(results),
        "mean_evaluations": float(evals.mean()),
        "median_evaluations": float(np.median(evals)),
        "std_evaluations": float(evals.std(ddof=1)) if len(results) > 1 else 0.0,
        "max_evaluations": int(evals.max()),
        "mean_generation_evaluations": float(np.mean([r.generation_evaluations
                                                      for r in results])),
        "mean_generations": float(np.mean([r.generations for r in results])),
        "wall_s_per_run": float(np.mean([r.wall_s for r in results])),
        "mean_hidden_nodes": mean_of([r.hidden_nodes for r in winners]),
        "mean_enabled_connections": mean_of([r.enabled_connections for r in winners]),
    }
    for key in sorted({k for r in winners for k in r.winner}):
        values = [r.winner.get(key) for r in winners]
        if all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
               for v in values):
            out[f"mean_{key}"] = mean_of(values)
    out["published"] = PUBLISHED.get((task.name, algo))
    out["compared"] = compared(out, out["published"])
    out["per_run"] = [asdict(r) for r in results]
    return out


def compared(result: dict[str, Any], published: dict[str, Any] | None) -> dict[str, Any] | None:
    """The published mean evaluations beside the measured mean of the same count (the count
    the publication used, :data:`COUNTS`); None without a published figure."""
    if not published or "mean_evaluations" not in published:
        return None
    count = published["count"]
    return {"count": count, "published": published["mean_evaluations"],
            "measured": result[f"mean_{COUNTS[count]}"]}
