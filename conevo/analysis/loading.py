"""Reading a study folder: what was planned, what finished, and the controls beside it.

A study folder (written by ``conevo study``) holds ``study.json`` (profile, seed, the planned
runs), ``results.csv`` (one row per finished run), ``runs/<run>/`` with ``config.json``,
``metrics.csv``, ``final.json`` and, for CONE-2 runs, ``homogeneous.json``, and
``controls/floor_envNN.json`` and ``controls/ceiling_envNN.json``. Everything is read and
checked up front, so that a damaged or missing file stops the analysis with an error naming it
before anything is written. Run folders are found by name under ``runs/``, so a study folder
may be moved.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from conevo.storage import check_seal, load_object, read_csv

METHODS = ("cone2", "neat")
METHOD_NAMES = {"cone2": "CONE-2", "neat": "NEAT"}
#: Columns of ``results.csv`` the analysis reads.
RESULT_FIELDS = ("env", "method", "run", "team_fitness")
#: Columns of ``metrics.csv`` the analysis reads (one row per generation).
METRIC_FIELDS = ("generation", "best_team_fitness", "team_size", "team_trials",
                 "robot_steps")
#: Keys of ``final.json`` the analysis reads.
FINAL_FIELDS = ("method", "env", "team_fitness", "team_size", "populations", "evaluations",
                "robot_steps", "wall_s", "grips", "switches", "hold_steps")
#: Cooperation keys of ``final.json`` (per-lifetime means of the fittest team's evaluation);
#: absent from runs finished by a conevo that did not record cooperation.
COOPERATION_FIELDS = ("cooperative_joins", "co_hold_steps", "cooperative_fitness")


@dataclass(frozen=True)
class RunResult:
    """One finished run: its ``final.json``, its per-generation metrics, its control."""

    env: int
    method: str
    run: int
    folder: Path
    final: dict[str, Any]
    metrics: dict[str, np.ndarray]
    homogeneous: dict[str, Any] | None = None

    @property
    def team_fitness(self) -> float:
        return float(self.final["team_fitness"])

    def cooperation(self, key: str) -> float | None:
        """A cooperation value of ``final.json`` (:data:`COOPERATION_FIELDS`); None when the
        run was finished by a conevo that did not record cooperation."""
        value = self.final.get(key)
        return None if value is None else float(value)


@dataclass(frozen=True)
class StudyResults:
    """A study as the analysis sees it."""

    folder: Path
    profile: dict[str, Any]
    seed: int
    planned: list[tuple[int, str, int]]      # (env, method, run) of every planned run
    runs: list[RunResult]                    # the finished ones, sorted
    floors: dict[int, dict[str, Any]] = field(default_factory=dict)
    ceilings: dict[int, dict[str, Any]] = field(default_factory=dict)
    run_record: dict[str, Any] = field(default_factory=dict)  # a finished run's config.json
    #: The commits the finished runs were computed at (their ``config.json``), each with its
    #: number of runs; ``None`` counts runs started outside a git checkout.
    run_commits: dict[str | None, int] = field(default_factory=dict)

    @property
    def envs(self) -> list[int]:
        return sorted({e for e, _, _ in self.planned})

    @property
    def cooperation_recorded(self) -> bool:
        """Whether every finished run and every random floor recorded cooperation."""
        return all(r.cooperation("cooperative_joins") is not None for r in self.runs) and all(
            "cooperative_joins_per_team" in f for f in self.floors.values())

    @property
    def methods(self) -> list[str]:
        return [m for m in METHODS if any(m == p[1] for p in self.planned)]

    def select(self, env: int, method: str) -> list[RunResult]:
        """Finished runs of one cell, by run index."""
        return [r for r in self.runs if r.env == env and r.method == method]

    def planned_runs(self, env: int, method: str) -> int:
        return sum(1 for e, m, _ in self.planned if e == env and m == method)


def load_study(folder: str | Path) -> StudyResults:
    """Read and check every file of a study folder the analysis needs."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no such study folder: {folder}")
    study_path = folder / "study.json"
    if not study_path.exists():
        kind = (": it holds a report; give the study folder that conevo study or conevo "
                "reproduce wrote" if (folder / "report.md").exists() else "")
        raise ValueError(f"{folder} is not a study folder (no study.json){kind}")
    record = load_object(study_path, ("profile", "seed", "runs"))
    try:
        profile, seed = record["profile"], int(record["seed"])
        planned = {(int(r["env"]), str(r["method"]), int(r["run"])): Path(r["folder"]).name
                   for r in record["runs"]}
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"damaged file {study_path}: {type(exc).__name__} {exc}") from None
    runs = []
    results_path = folder / "results.csv"
    for key, fitness in read_results(results_path).items():
        if key not in planned:
            raise ValueError(f"damaged file {results_path}: run {key} is not in study.json")
        run = _load_run(folder / "runs" / planned[key], key)
        if not math.isclose(run.team_fitness, fitness, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(f"{results_path} and {run.folder / 'final.json'} disagree on "
                             f"the team fitness of run {key}")
        runs.append(run)
    runs.sort(key=lambda r: (r.env, METHODS.index(r.method), r.run))
    envs = sorted({k[0] for k in planned})
    controls = folder / "controls"
    records = {r.folder.name: load_object(r.folder / "config.json", ("config",)) for r in runs}
    check_one_reading(records)
    run_record = records[runs[0].folder.name] if runs else {}
    commits = Counter(record.get("git_commit") or None for record in records.values())
    return StudyResults(
        folder=folder, profile=profile, seed=seed, planned=sorted(planned), runs=runs,
        floors=_optional_controls(controls, "floor", envs),
        ceilings=_optional_controls(controls, "ceiling", envs), run_record=run_record,
        run_commits=dict(commits.most_common()))


def check_one_reading(records: dict[str, dict[str, Any]]) -> None:
    """``ValueError`` naming two runs whose ``config.json`` differ in an option other than
    their environment and seed: the task, the protocol, or (between runs of one method) the
    method's options. A study compares methods under one reading; a folder whose runs mix
    readings (hand-assembled, or runs copied in) would compare readings instead."""
    first: dict[Any, tuple[str, dict[str, Any]]] = {}
    for name, record in records.items():
        config = record["config"]
        if not isinstance(config, dict):
            raise ValueError(f"damaged file {name}/config.json: config is not a mapping")
        parts = {"task": config.get("task"), "run": config.get("run"),
                 (config.get("method"), "algorithm"): config.get("algorithm")}
        for part, options in parts.items():
            if part not in first:
                first[part] = (name, options)
                continue
            other, seen = first[part]
            if options != seen:
                if not (isinstance(options, dict) and isinstance(seen, dict)):
                    raise ValueError(f"the runs {other} and {name} differ in their "
                                     f"{part if isinstance(part, str) else 'algorithm'} "
                                     "section: a study's runs must share one reading")
                key = next(k for k in sorted(set(options) | set(seen), key=str)
                           if options.get(k) != seen.get(k))
                section = part if isinstance(part, str) else part[0]
                raise ValueError(f"the runs {other} and {name} differ in {section}.{key} "
                                 f"({seen.get(key)!r}, {options.get(key)!r}): a study's runs "
                                 "must share one reading")


def read_results(path: Path) -> dict[tuple[int, str, int], float]:
    """The team fitness of every row of a ``results.csv`` by (env, method, run), checked."""
    if not path.exists():
        raise ValueError(f"{path} is missing: the study has not started, or this is not a "
                         "study folder")
    rows: dict[tuple[int, str, int], float] = {}
    for line, row in enumerate(read_csv(path, RESULT_FIELDS), start=2):
        try:
            key = (int(row["env"]), row["method"], int(row["run"]))
            fitness = float(row["team_fitness"])
        except (TypeError, ValueError):
            raise ValueError(f"damaged file {path}, line {line}: {row}") from None
        if key[1] not in METHODS:
            raise ValueError(f"damaged file {path}, line {line}: method {key[1]!r}")
        if key in rows:
            raise ValueError(f"damaged file {path}, line {line}: run {key} listed twice")
        rows[key] = fitness
    return rows


def _load_run(folder: Path, key: tuple[int, str, int]) -> RunResult:
    final_path = folder / "final.json"
    if not final_path.exists():
        raise ValueError(f"{final_path} is missing but results.csv lists the run as finished")
    final = load_object(final_path, FINAL_FIELDS)
    check_seal(final_path, final)
    if (final["env"], final["method"]) != key[:2]:
        raise ValueError(f"{final_path} belongs to env {final['env']} {final['method']}, "
                         f"not to the run {key} of results.csv")
    _fitness(final, final_path)
    for name in COOPERATION_FIELDS:
        if name in final:
            _number(final, name, final_path)
    homogeneous = None
    if key[1] == "cone2" and (folder / "homogeneous.json").exists():
        homogeneous = load_object(folder / "homogeneous.json", ("team_fitness",))
        _fitness(homogeneous, folder / "homogeneous.json")
    return RunResult(env=key[0], method=key[1], run=key[2], folder=folder, final=final,
                     metrics=read_metrics(folder / "metrics.csv"), homogeneous=homogeneous)


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    """The columns of a run's ``metrics.csv`` the analysis plots, as float arrays."""
    if not path.exists():
        raise ValueError(f"{path} is missing")
    lines = read_csv(path, METRIC_FIELDS)
    try:
        rows = [[float(row[c]) for c in METRIC_FIELDS] for row in lines]
    except ValueError:
        raise ValueError(f"damaged file {path}: a value is not a number") from None
    table = np.array(rows, dtype=float).reshape(len(rows), len(METRIC_FIELDS))
    return {c: table[:, i] for i, c in enumerate(METRIC_FIELDS)}


def _optional_controls(folder: Path, kind: str, envs: list[int]) -> dict[int, dict[str, Any]]:
    """The ``kind`` control of every environment that has one (damaged ones raise)."""
    found = {}
    for env in envs:
        path = folder / f"{kind}_env{env:02d}.json"
        if path.exists():
            found[env] = load_object(path, ("team_fitness",))
            _fitness(found[env], path, missing_ok=kind == "ceiling")
    return found


def _fitness(obj: dict[str, Any], path: Path, missing_ok: bool = False) -> None:
    """Check that ``obj["team_fitness"]`` is a finite number (or null, where allowed)."""
    if obj["team_fitness"] is None and missing_ok:
        return
    _number(obj, "team_fitness", path)


def _number(obj: dict[str, Any], key: str, path: Path) -> None:
    """Check that ``obj[key]`` is a finite number."""
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        raise ValueError(f"damaged file {path}: {key} is not a number")
