"""Reading a study folder: what was planned, what finished, and the controls beside it.

A study folder (written by ``conevo study``) holds ``study.json`` (profile, seed, the planned
runs), ``results.csv`` (one row per finished run), ``runs/<run>/`` with ``config.json``,
``metrics.csv``, ``final.json`` and, for CONE-2 runs, ``homogeneous.json``, and
``controls/floor_envNN.json`` and ``controls/ceiling_envNN.json``. Everything is read and
checked up front, so that a damaged or missing file stops the analysis with an error naming it
before anything is written. Run folders are found by name under ``runs/``, so a study folder
may be moved.

Every file a verdict reads is sealed or checked against one that is (:mod:`conevo.seals`):
``final.json``'s seal vouches for the run's ``config.json``, ``metrics.csv`` and team;
``study.json``, the controls and ``homogeneous.json`` carry their own; ``results.csv`` must copy
the ``final.json`` of every run it lists, value for value, and list every finished run. A file
edited after it was written is refused, naming it. A file without a seal is taken only where
its record shows that a conevo older than seals wrote it, and is then named on stderr.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from conevo.contract import COOPERATION_KEYS, TASK_LABEL_KEYS, load_record
from conevo.registry import method_names, method_spec
from conevo.seals import check_final_seal, older_note, requirement
from conevo.storage import check_seal, is_sealed, read_csv
from conevo.validation import InputError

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
COOPERATION_FIELDS = COOPERATION_KEYS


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
        return [m for m in method_names() if any(m == p[1] for p in self.planned)]

    def select(self, env: int, method: str) -> list[RunResult]:
        """Finished runs of one cell, by run index."""
        return [r for r in self.runs if r.env == env and r.method == method]

    def planned_runs(self, env: int, method: str) -> int:
        return sum(1 for e, m, _ in self.planned if e == env and m == method)

    def restricted(self, envs: Sequence[int]) -> StudyResults:
        """The same study seen through ``envs`` only (its runs, plans and controls there)."""
        keep = set(envs)
        return dataclasses.replace(
            self, planned=[p for p in self.planned if p[0] in keep],
            runs=[r for r in self.runs if r.env in keep],
            floors={e: f for e, f in self.floors.items() if e in keep},
            ceilings={e: c for e, c in self.ceilings.items() if e in keep})


def load_study(folder: str | Path) -> StudyResults:
    """Read and check every file of a study folder the analysis needs (module docstring)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no such study folder: {folder}")
    study_path = folder / "study.json"
    if not study_path.exists():
        kind = (": it holds a report; give the study folder that conevo study or conevo "
                "reproduce wrote" if (folder / "report.md").exists() else "")
        raise InputError(f"{folder} is not a study folder (no study.json){kind}")
    record = load_record(study_path, ("profile", "seed", "runs"))
    older = [] if check_seal(study_path, record) else ["study.json"]
    try:
        profile, seed = record["profile"], int(record["seed"])
        planned = {(int(r["env"]), str(r["method"]), int(r["run"])): Path(r["folder"]).name
                   for r in record["runs"]}
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"damaged file {study_path}: {type(exc).__name__} {exc}") from None
    runs, records = [], {}
    results_path = folder / "results.csv"
    listed = read_results(results_path)
    for key, row in listed.items():
        if key not in planned:
            raise InputError(f"damaged file {results_path}: run {key} is not in study.json")
        run, records[planned[key]] = _load_run(folder / "runs" / planned[key], key)
        _check_row(row, run, results_path)
        older += [f"runs/{planned[key]}/{name}" for name, obj in (
            ("final.json", run.final), ("homogeneous.json", run.homogeneous))
            if obj is not None and not is_sealed(obj)]
        runs.append(run)
    for key in sorted(set(planned) - set(listed)):
        _check_unlisted(folder / "runs" / planned[key], results_path)
    runs.sort(key=lambda r: (r.env, method_spec(r.method).seed_id, r.run))
    envs = sorted({k[0] for k in planned})
    check_one_reading(records)
    required = requirement(record, "study.json")
    controls = {kind: _optional_controls(folder / "controls", kind, envs, required)
                for kind in ("floor", "ceiling")}
    older += [f"controls/{kind}_env{env:02d}.json" for kind, found in controls.items()
              for env, control in found.items() if not is_sealed(control)]
    if older:
        sys.stderr.write(older_note(folder, older))
    run_record = records[runs[0].folder.name] if runs else {}
    commits = Counter(record.get("git_commit") or None for record in records.values())
    return StudyResults(
        folder=folder, profile=profile, seed=seed, planned=sorted(planned), runs=runs,
        floors=controls["floor"], ceilings=controls["ceiling"], run_record=run_record,
        run_commits=dict(commits.most_common()))


def check_one_reading(records: dict[str, dict[str, Any]]) -> None:
    """``ValueError`` naming two runs whose ``config.json`` differ in an option other than
    their environment and seed: the task, the protocol, or (between runs of one method) the
    method's options. A preset's name is no option: the same options under two names (a
    preset, or ``plausible`` and the options it adds) are one reading. A study compares
    methods under one reading; a folder whose runs mix readings (hand-assembled, or runs
    copied in) would compare readings instead."""
    first: dict[Any, tuple[str, dict[str, Any]]] = {}
    for name, record in records.items():
        config = record["config"]
        if not isinstance(config, dict):
            raise InputError(f"damaged file {name}/config.json: config is not a mapping")
        task = config.get("task")
        if isinstance(task, dict):
            task = {k: v for k, v in task.items() if k not in TASK_LABEL_KEYS}
        parts = {"task": task, "run": config.get("run"),
                 (config.get("method"), "algorithm"): config.get("algorithm")}
        for part, options in parts.items():
            if part not in first:
                first[part] = (name, options)
                continue
            other, seen = first[part]
            if options != seen:
                if not (isinstance(options, dict) and isinstance(seen, dict)):
                    raise InputError(f"the runs {other} and {name} differ in their "
                                     f"{part if isinstance(part, str) else 'algorithm'} "
                                     "section: a study's runs must share one reading")
                key = next(k for k in sorted(set(options) | set(seen), key=str)
                           if options.get(k) != seen.get(k))
                section = part if isinstance(part, str) else part[0]
                raise InputError(f"the runs {other} and {name} differ in {section}.{key} "
                                 f"({seen.get(key)!r}, {options.get(key)!r}): a study's runs "
                                 "must share one reading")


def read_results(path: Path) -> dict[tuple[int, str, int], dict[str, str]]:
    """The rows of a ``results.csv`` by (env, method, run), checked."""
    if not path.exists():
        raise InputError(f"{path} is missing: the study has not started, or this is not a "
                         "study folder")
    rows: dict[tuple[int, str, int], dict[str, str]] = {}
    for line, row in enumerate(read_csv(path, RESULT_FIELDS), start=2):
        try:
            key = (int(row["env"]), row["method"], int(row["run"]))
            float(row["team_fitness"])
        except (TypeError, ValueError):
            raise InputError(f"damaged file {path}, line {line}: {row}") from None
        if key[1] not in method_names():
            raise InputError(f"damaged file {path}, line {line}: method {key[1]!r}")
        if key in rows:
            raise InputError(f"damaged file {path}, line {line}: run {key} listed twice")
        rows[key] = row
    return rows


def _check_row(row: dict[str, str], run: RunResult, path: Path) -> None:
    """``results.csv``'s row of ``run`` holds the values of its ``final.json`` (an empty cell
    where a conevo that did not record cooperation left the key out)."""
    for column, cell in row.items():
        if column in ("env", "method", "run"):
            continue
        value = run.final.get(column)
        if not (cell == "" if value is None else _same_number(cell, value)):
            raise InputError(f"{path} and {run.folder / 'final.json'} disagree on the "
                             f"{column} of run {(run.env, run.method, run.run)}")


def _same_number(cell: str, value: Any) -> bool:
    """Whether the CSV ``cell`` holds the number ``value`` (as CSV writes it, exactly)."""
    try:
        return float(cell) == float(value)
    except (TypeError, ValueError):
        return False


def _check_unlisted(folder: Path, path: Path) -> None:
    """A planned run that ``results.csv`` does not list has not finished: refuse a study whose
    ``results.csv`` leaves out a run whose sealed ``final.json`` says it has."""
    final_path = folder / "final.json"
    if not final_path.exists():
        return
    try:
        check_final_seal(folder, load_record(final_path))
    except ValueError:
        return  # damaged: not finished (a resume of the study recreates or redoes it)
    raise InputError(f"{path} does not list {folder.name}, which has finished: resume the "
                     "study (conevo study --resume) to bring results.csv up to date")


def _load_run(folder: Path, key: tuple[int, str, int]) -> tuple[RunResult, dict[str, Any]]:
    """A finished run, checked, and the record of its ``config.json``."""
    final_path = folder / "final.json"
    if not final_path.exists():
        raise InputError(f"{final_path} is missing but results.csv lists the run as finished")
    final = load_record(final_path, FINAL_FIELDS)
    record = check_final_seal(folder, final, ("config",))
    if (final["env"], final["method"]) != key[:2]:
        raise InputError(f"{final_path} belongs to env {final['env']} {final['method']}, "
                         f"not to the run {key} of results.csv")
    _fitness(final, final_path)
    for name in COOPERATION_FIELDS:
        if name in final:
            _number(final, name, final_path)
    homogeneous = None
    path = folder / "homogeneous.json"
    if method_spec(key[1]).homogeneous_control and path.exists():
        homogeneous = load_record(path, ("team_fitness",))
        check_seal(path, homogeneous, requirement(record, "config.json"))
        _fitness(homogeneous, path)
    run = RunResult(env=key[0], method=key[1], run=key[2], folder=folder, final=final,
                    metrics=read_metrics(folder / "metrics.csv"), homogeneous=homogeneous)
    return run, record


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    """The columns of a run's ``metrics.csv`` the analysis plots, as float arrays."""
    if not path.exists():
        raise InputError(f"{path} is missing")
    lines = read_csv(path, METRIC_FIELDS)
    try:
        rows = [[float(row[c]) for c in METRIC_FIELDS] for row in lines]
    except ValueError:
        raise InputError(f"damaged file {path}: a value is not a number") from None
    table = np.array(rows, dtype=float).reshape(len(rows), len(METRIC_FIELDS))
    return {c: table[:, i] for i, c in enumerate(METRIC_FIELDS)}


def _optional_controls(folder: Path, kind: str, envs: list[int], required: str | None
                       ) -> dict[int, dict[str, Any]]:
    """The ``kind`` control of every environment that has one (damaged or edited ones raise;
    ``required`` says why each must carry a seal, None where an older conevo wrote them)."""
    found = {}
    for env in envs:
        path = folder / f"{kind}_env{env:02d}.json"
        if path.exists():
            found[env] = load_record(path, ("team_fitness",))
            check_seal(path, found[env], required)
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
        raise InputError(f"damaged file {path}: {key} is not a number")
