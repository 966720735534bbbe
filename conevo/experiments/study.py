"""A study: the grid of runs of the paper (environments x methods x runs), crash-safe.

Each run gets its own folder ``runs/env01-cone2-run00`` and a seed derived from the study
seed, the environment, the method and the run index, so a study gives the same results
whatever executes it (one process, K processes, a Ray cluster) and in whatever order the runs
finish. ``results.csv`` holds one row per finished run, sorted, rewritten atomically as runs
finish; a study started again with ``resume`` skips finished runs and resumes the others from
their newest checkpoints. When the runs are done, the controls the report compares with are
evaluated (:mod:`conevo.experiments.controls`). The study folder is held by one process at a
time, and each run folder by the process running it (:mod:`conevo.experiments.folders`).
"""

from __future__ import annotations

import csv
import io
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from conevo.contract import COOPERATION_KEYS, RESULT_COLUMNS
from conevo.experiments.config import apply_overrides, load_profile, resolve
from conevo.experiments.controls import study_controls
from conevo.experiments.folders import FolderLock, clear_leftovers
from conevo.experiments.resume import flatten, read_record, recorded, write_or_check
from conevo.experiments.run import NEVER_OVERWRITTEN, EditedRun, finished_result
from conevo.registry import method_names, method_spec
from conevo.seals import older_note
from conevo.storage import (
    atomic_write,
    is_sealed,
    output_folder,
    output_path,
    read_csv,
)
from conevo.task.environments import ENVIRONMENTS
from conevo.validation import InputError, check_distinct, check_int_option


def run_seed(study_seed: int, env: int, method: str, run: int) -> int:
    """The seed of one run of a study (independent streams per env, method and run; the
    method's word is its registered seed id, whatever order methods are listed in)."""
    seq = np.random.SeedSequence([study_seed, env, method_spec(method).seed_id, run])
    return int(seq.generate_state(1, np.uint32)[0])


@dataclass(frozen=True)
class RunSpec:
    """One cell of the grid."""

    env: int
    method: str
    run: int
    seed: int
    folder: str

    @property
    def key(self) -> tuple[int, str, int]:
        return (self.env, self.method, self.run)


def execute_run(spec: dict[str, Any], profile: dict[str, Any]) -> dict[str, Any]:
    """Run (or resume) one cell and return its results row; a top-level function, so that
    process pools and Ray can ship it."""
    from conevo.experiments.run import Run

    s = RunSpec(**spec)
    cfg = resolve(profile, s.method, s.env, s.seed)
    final = Run(cfg, Path(s.folder)).execute(resume=True)
    return result_row(s, final)


def execute_tagged(item: tuple[int, dict[str, Any], dict[str, Any]], shared: Any = None
                   ) -> tuple[int, dict[str, Any]]:
    """:func:`execute_run` of a run tagged with the index of its study, for executors that run
    the runs of several studies at once (a sweep); ``item`` is (index, spec, profile)."""
    index, spec, profile = item
    return index, execute_run(spec, profile)


def result_row(spec: RunSpec, final: dict[str, Any]) -> dict[str, Any]:
    """The ``results.csv`` row of a run from its ``final.json`` (a run finished by a conevo
    that did not record cooperation keeps its results, with empty cooperation columns)."""
    lacking = [k for k in RESULT_COLUMNS[4:] if k not in final and k not in COOPERATION_KEYS]
    if lacking:
        raise InputError(f"damaged file {Path(spec.folder) / 'final.json'}: no {lacking[0]!r}")
    return {"env": spec.env, "method": spec.method, "run": spec.run, "seed": spec.seed,
            **{k: final.get(k, "") if k in COOPERATION_KEYS else final[k]
               for k in RESULT_COLUMNS[4:]}}


class Study:
    """The runs of ``envs x methods x runs`` under one profile, in folder ``out``."""

    def __init__(self, profile: dict[str, Any], envs: list[int], methods: list[str],
                 runs: int, seed: int, out: str | Path) -> None:
        check_int_option("runs", runs)
        check_int_option("seed", seed, 0)
        check_distinct("--envs", envs)
        check_distinct("--methods", methods)
        for m in methods:
            method_spec(m)
        for env in envs:
            resolve(profile, methods[0], env, 0)  # validates the profile for every cell
        for m in methods:
            resolve(profile, m, envs[0], 0)
        self.profile = profile
        # absolute, so that a worker started elsewhere (a Ray node) writes in the same place
        self.out = output_path(out).absolute()
        self.envs, self.methods, self.runs, self.seed = list(envs), list(methods), runs, seed
        self.specs = [
            RunSpec(env, m, r, run_seed(seed, env, m, r),
                    str(self.out / "runs" / f"env{env:02d}-{m}-run{r:02d}"))
            for env in envs for m in methods for r in range(runs)
        ]

    @classmethod
    def from_options(cls, out: str | Path, resume: bool = False, profile: str | None = None,
                     envs: list[int] | None = None, methods: list[str] | None = None,
                     runs: int | None = None, seed: int | None = None,
                     overrides: dict[str, Any] | None = None) -> Study:
        """The study ``conevo study`` runs in ``out``: from the options (:func:`grid`), or,
        resuming a study the folder holds, the stored one, with which every option given
        must agree (:meth:`prepare` names those that do not)."""
        out = output_path(out)
        given = any(v is not None for v in (profile, envs, methods, runs, seed)) or overrides
        stored = None
        if resume and ((out / "study.json").exists() or not given):
            stored = cls.stored(out)
            if not given:
                return stored
        return cls(*grid(stored, profile, envs, methods, runs, seed, overrides), out)

    @classmethod
    def stored(cls, out: str | Path) -> Study:
        """The study whose ``study.json`` is in ``out``; ``ValueError`` naming the folder when
        there is none, it is damaged, or another version of conevo wrote it."""
        out = output_path(out)
        record = read_record(out, "study.json", "study", ("profile", "seed", "runs"))
        try:
            cells = record["runs"]
            envs = list(dict.fromkeys(c["env"] for c in cells))
            methods = list(dict.fromkeys(c["method"] for c in cells))
            study = cls(record["profile"], envs, methods,
                        len(cells) // max(1, len(envs) * len(methods)), record["seed"], out)
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"damaged file {out / 'study.json'}: {exc}") from None
        if study._record() != recorded(record):
            raise InputError(f"damaged file {out / 'study.json'}: its runs are not the grid "
                             "of its environments, methods and seed")
        return study

    def options(self) -> dict[str, Any]:
        """The study as option -> value (``--envs``, ``task.walls``): what a resume compares."""
        return grid_options(self)

    @property
    def results_path(self) -> Path:
        return self.out / "results.csv"

    def _record(self) -> dict[str, Any]:
        """What identifies the study; run folders relative to it, so that it can be moved."""
        runs = [{**asdict(s), "folder": str(Path(s.folder).relative_to(self.out))}
                for s in self.specs]
        return {"profile": self.profile, "seed": self.seed, "runs": runs}

    def prepare(self, resume: bool) -> dict[str, Any]:
        """Write ``study.json``, or check that an existing study is the same one; returns the
        record in the folder."""
        return write_or_check(self.out, "study.json", "study", resume, self._record(),
                              self.options(), lambda: Study.stored(self.out).options())

    def finished(self) -> tuple[dict[tuple[int, str, int], dict[str, Any]], list[str]]:
        """Result rows of the runs that are already done (a run whose result files are
        missing, damaged or another run's is not: resuming it recreates them, nor is one whose
        metrics.csv changed: resuming it redoes it), and the ``final.json`` among them that an
        older conevo left without a seal; a finished run whose results were edited is refused
        (:class:`~conevo.experiments.run.EditedRun`)."""
        generations = self.profile["run"]["generations"]
        rows, older = {}, []
        for s in self.specs:
            identity = {"method": s.method, "env": s.env, "seed": s.seed,
                        "generations": generations}
            try:
                final = finished_result(Path(s.folder), identity)
            except EditedRun as exc:
                raise InputError(f"{exc}: {NEVER_OVERWRITTEN}") from None
            except ValueError:
                continue  # the run says why when it runs again
            rows[s.key] = result_row(s, final)
            if not is_sealed(final):
                older.append(f"{Path(s.folder).relative_to(self.out)}/final.json")
        return rows, older

    def write_results(self, rows: dict[tuple[int, str, int], dict[str, Any]]) -> None:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=RESULT_COLUMNS, lineterminator="\n")
        writer.writeheader()
        for key in sorted(rows, key=lambda k: (k[0], method_spec(k[1]).seed_id, k[2])):
            writer.writerow(rows[key])
        atomic_write(self.results_path, buf.getvalue().encode())

    @contextmanager
    def session(self, resume: bool = False, progress=None,
                start_runs: bool = True) -> Iterator[StudySession]:
        """The study held open for running: its folder locked, ``study.json`` written or
        checked, the finished runs read and ``results.csv`` written from them. The session's
        ``todo`` are the runs to start (none with ``start_runs=False``); whoever runs them hands
        each row to :meth:`StudySession.add` and ends with :meth:`StudySession.finish`."""
        output_folder(self.out)
        with FolderLock(self.out, ("controls", "runs", *(Path(s.folder).relative_to(self.out)
                                                          for s in self.specs))):
            clear_leftovers(self.out, self.out / "controls")
            record = self.prepare(resume)
            rows, older = self.finished()
            # a finished run's folder is written only by the study (its homogeneous control)
            clear_leftovers(*(Path(s.folder) for s in self.specs if s.key in rows))
            self.write_results(rows)
            todo = [s for s in self.specs if s.key not in rows] if start_runs else []
            session = StudySession(self, record, rows, older, todo, progress)
            session.report_progress()
            yield session

    def execute(self, executor, resume: bool = False, progress=None,
                start_runs: bool = True) -> list[dict[str, Any]]:
        """Run every unfinished cell with ``executor``, then evaluate the controls; returns the
        sorted results rows. ``start_runs=False`` evaluates the controls of the runs finished
        so far and starts none (to report a study in progress; a later call finishes it)."""
        with self.session(resume, progress, start_runs) as session:
            for row in executor.run(execute_run, [asdict(s) for s in session.todo],
                                    self.profile):
                session.add(row)
            return session.finish()


@dataclass
class StudySession:
    """A study held open by :meth:`Study.session`: its finished rows, and the runs to do."""

    study: Study
    record: dict[str, Any]
    rows: dict[tuple[int, str, int], dict[str, Any]]
    older: list[str]
    todo: list[RunSpec]
    progress: Any = None

    def report_progress(self) -> None:
        if self.progress is not None:
            self.progress(len(self.rows), len(self.study.specs))

    def add(self, row: dict[str, Any]) -> None:
        """A run's results row: kept, and ``results.csv`` rewritten with it."""
        self.rows[(row["env"], row["method"], row["run"])] = row
        self.study.write_results(self.rows)
        self.report_progress()

    def finish(self) -> list[dict[str, Any]]:
        """Evaluate the controls of the finished runs, name the files an older conevo left
        without a seal, and return the sorted results rows."""
        study = self.study
        older = [*([] if is_sealed(self.record) else ["study.json"]), *self.older,
                 *study_controls(study.profile, study.specs, study.seed, study.out,
                                 self.record)]
        if older:
            sys.stderr.write(older_note(study.out, older))
        return read_results(study.results_path)

def grid(stored: Any = None, profile: str | None = None, envs: list[int] | None = None,
         methods: list[str] | None = None, runs: int | None = None, seed: int | None = None,
         overrides: dict[str, Any] | None = None
         ) -> tuple[dict[str, Any], list[int], list[str], int, int]:
    """The profile (``overrides`` applied), environments, methods, runs and seed of a study
    or sweep: each option not given taken from ``stored`` (the study or sweep resumed) or,
    without one, at its default (profile ``quick``, every environment and method,
    :func:`default_runs`, seed 0)."""
    if stored is None:
        name = profile or "quick"
        return (apply_overrides(load_profile(name), overrides or {}),
                list(ENVIRONMENTS) if envs is None else envs,
                list(method_names()) if methods is None else methods,
                default_runs(name) if runs is None else runs, 0 if seed is None else seed)
    base = stored.profile if profile is None else load_profile(profile)
    return (apply_overrides(base, overrides or {}), stored.envs if envs is None else envs,
            stored.methods if methods is None else methods,
            stored.runs if runs is None else runs, stored.seed if seed is None else seed)


def grid_options(grid: Any) -> dict[str, Any]:
    """The profile, environments, methods, runs and seed of a study or sweep as option ->
    value (``--envs``, ``task.walls``)."""
    sections = {k: v for k, v in grid.profile.items() if k != "name"}
    return {"--profile": grid.profile["name"], "--envs": grid.envs, "--methods": grid.methods,
            "--runs": grid.runs, "--seed": grid.seed, **flatten(sections)}


def default_runs(profile: str) -> int:
    """Runs per environment and method when none are given: the paper's 20 for ``paper``,
    5 for ``quick``, 4 for ``first`` (enough for a test against the random floor), 2 for any
    other profile."""
    return {"paper": 20, "quick": 5, "first": 4}.get(profile, 2)


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a ``results.csv``."""
    return read_csv(path, RESULT_COLUMNS)
