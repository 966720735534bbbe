"""One evolutionary run: ask, one batched engine call, tell; checkpoints; the fittest team.

Every random draw has its own stream derived from the run's seed, so that a generation's
draws do not depend on how the run got there (a resume replays nothing)::

    strategy      SeedSequence([seed, 0])            (its state is checkpointed)
    scenes        SeedSequence([seed, 1, generation]) (3 lifetimes shared by all trials, A9)
    evaluation    SeedSequence([seed, 2])            (fresh lifetimes for the fittest team, Z3)
    re-evaluation SeedSequence([seed, 4, generation]) (with run.reeval_lifetimes: the
                                                      generation's best team, P7)

(``[seed, 3]`` is the homogeneous control's, :mod:`conevo.experiments.controls`.) Which team
is the fittest follows ``run.reeval_lifetimes`` (:mod:`conevo.experiments.fittest`).

Files in the run folder: ``config.json``, ``metrics.csv`` (one row per generation),
``checkpoints/gen_NNNNNN.npz``, and at the end ``final.json`` and ``fittest_team.npz``. The
folder is held by one process at a time (:mod:`conevo.experiments.folders`). ``config.json`` is
sealed when written, ``final.json`` with the checksums of the run's files
(:data:`SEALED_FILES`). A run is finished when both result files load, belong to it and match
their seal; a resume recreates a missing or damaged one from the final checkpoint, exactly as
the run first wrote it, refuses a finished run whose results or configuration were edited
(:class:`EditedRun`: it never overwrites one), and redoes a run whose ``metrics.csv`` was
edited or lost from the newest checkpoint whose rows it still holds, or from the start
(decisions P10).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from conevo import __version__
from conevo.contract import FORMAT_KEY, load_record, stamped
from conevo.experiments.checkpoints import checkpoint_path, good_checkpoints, save_state
from conevo.experiments.config import RunConfig, apply_overrides, load_profile, resolve
from conevo.experiments.fittest import REEVALUATION_STREAM, Reevaluated, compact_team
from conevo.experiments.folders import FolderLock, clear_leftovers, stray_files
from conevo.experiments.methods import make_method
from conevo.experiments.provenance import git_commit, software_stack, stack_changes
from conevo.experiments.resume import flatten, read_record, refuse_changes
from conevo.experiments.teamfile import load_team, save_team
from conevo.seals import check_final_seal, older_note
from conevo.storage import (
    SealError,
    atomic_write,
    is_sealed,
    output_folder,
    output_path,
    read_csv,
    save_json,
    sealed,
    without_seal,
)
from conevo.task import engine
from conevo.task.environments import get_environment
from conevo.task.scenario import draw_scenarios
from conevo.task.trials import Trials
from conevo.validation import InputError

METRICS = ("generation", "best_fitness", "mean_fitness", "best_ever_fitness",
           "best_team_fitness", "mean_team_fitness", "best_cooperative_joins",
           "mean_cooperative_joins", "team_size", "species", "team_trials", "robot_steps",
           "wall_s")
#: Columns that depend on the clock, not on the seed (left out when runs are compared).
CLOCK_COLUMNS = ("wall_s",)
#: Keys of ``final.json`` that say which run wrote it.
FINAL_IDENTITY = ("method", "env", "seed", "generations")
#: The files of a finished run whose checksums ``final.json`` carries (with its own), so that a
#: committed run edited by hand is found, never used.
SEALED_FILES = ("config.json", "metrics.csv", "fittest_team.npz")


class EditedRun(InputError):
    """A finished run whose results or configuration changed after it finished: named, and
    never overwritten (what a resume says then: :data:`NEVER_OVERWRITTEN`)."""


NEVER_OVERWRITTEN = ("a finished run is never overwritten; restore the file, or move the run "
                     "folder away to run the run again")


class StaleMetrics(InputError):
    """A finished run whose ``metrics.csv`` changed or was lost after it finished: its
    ``final`` holds the results a redo must give again."""

    def __init__(self, message: str, final: dict[str, Any]) -> None:
        super().__init__(message)
        self.final = final


def stream(seed: int, *key: int) -> np.random.Generator:
    """The random generator of one named stream of a run."""
    return np.random.default_rng(np.random.SeedSequence([seed, *key]))


#: Stream number of a run's final evaluation (the lifetimes behind ``final.json``); a replay
#: and a re-evaluation of the fittest team draw the same lifetimes from it.
FINAL_EVALUATION_STREAM = 2


def write_metrics(path: Path, rows: list[dict[str, Any]]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=METRICS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(path, buf.getvalue().encode())


def metrics_digest(rows: list[dict[str, Any]]) -> str:
    """SHA-256 of the rows as ``metrics.csv`` holds them, the clock aside: what ties the rows
    to the checkpoint written with them."""
    cells = [["" if row[c] is None else str(row[c]) for c in METRICS if c not in CLOCK_COLUMNS]
             for row in rows]
    return hashlib.sha256(json.dumps(cells).encode()).hexdigest()


def read_metrics(path: Path) -> list[dict[str, Any]]:
    """The rows of a run's ``metrics.csv`` (none if there is none yet), every value a number;
    anything else is named damaged."""
    if not path.exists():
        return []
    rows = read_csv(path, METRICS)
    if rows and list(rows[0]) != list(METRICS):
        raise InputError(f"damaged file {path}: unexpected columns")
    for line, row in enumerate(rows, start=2):
        try:
            for name in METRICS:
                float(row[name])
        except ValueError:
            raise InputError(f"damaged file {path}, line {line}: {name} is not a "
                             "number") from None
    return rows


def finished_result(folder: Path, identity: dict[str, Any]) -> dict[str, Any]:
    """``final.json`` of the finished run in ``folder`` (one without a seal only where an
    older conevo wrote it, :func:`conevo.seals.final_requirement`). Not finished, a
    ``ValueError`` naming the file: it or ``fittest_team.npz`` is missing, damaged, or written
    by another run (``identity`` gives the :data:`FINAL_IDENTITY` values the run must have).
    Finished but changed since: :class:`EditedRun` where ``final.json`` lacks the seal it
    needs or it, the team or ``config.json`` differ from it, :class:`StaleMetrics` where
    ``metrics.csv`` does."""
    path = folder / "final.json"
    if not path.exists():
        raise InputError(f"{path} is missing")
    final = load_record(path, FINAL_IDENTITY)
    wrong = [k for k in FINAL_IDENTITY if final[k] != identity[k]]
    if wrong:
        raise InputError(f"{path} belongs to another run ({wrong[0]} {final[wrong[0]]!r}, "
                         f"not {identity[wrong[0]]!r})")
    team = folder / "fittest_team.npz"
    if not team.exists():
        raise InputError(f"{team} is missing")
    load_team(team)
    try:
        check_final_seal(folder, final)
    except SealError as exc:
        if exc.path.name == "metrics.csv":
            raise StaleMetrics(str(exc), final) from None
        raise EditedRun(str(exc)) from None
    return final


def evaluate_team(cfg: RunConfig, nets, rows: np.ndarray, lifetimes: int,
                  rng: np.random.Generator):
    """A team on ``lifetimes`` fresh lifetimes of the run's environment (no adaptation)."""
    env = get_environment(cfg.env)
    scen = draw_scenarios(cfg.task, env, cfg.max_robots, lifetimes, rng)
    return engine.simulate(cfg.task, env, nets, Trials.build(rows[None, :], scen))


def outcome_summary(out, robots: int) -> dict[str, Any]:
    """The per-lifetime logs of a one-trial outcome as JSON (what the analysis reads).

    Cooperation (docs/analysis.md): ``cooperative_joins`` are joins that required 2 or 3
    robots, ``co_hold_steps`` block-steps with 2 or more holders, ``cooperative_fitness`` the
    part of the team fitness those joins earned; each a mean per lifetime, with the values of
    every lifetime beside it.
    """
    coop = out.cooperative_joins()[0]
    return {
        "team_fitness": float(out.team_fitness[0].mean()),
        "team_fitness_per_lifetime": out.team_fitness[0].tolist(),
        "cooperative_joins": float(coop.mean()),
        "cooperative_joins_per_lifetime": coop.tolist(),
        "co_hold_steps": float(out.co_hold_steps[0].mean()),
        "co_hold_steps_per_lifetime": out.co_hold_steps[0].tolist(),
        "cooperative_fitness": float(out.cooperative_fitness[0].mean()),
        "cooperative_fitness_per_lifetime": out.cooperative_fitness[0].tolist(),
        "joins_by_robots_required": out.joins_by_robots_required()[0].tolist(),
        "robot_cooperative_joins": out.robot_cooperative_joins[0, :, :robots].tolist(),
        "robot_fitness": out.reward[0, :, :robots].mean(axis=0).tolist(),
        "grips": out.grips[0, :, :robots].tolist(),             # [lifetime, robot, A/B/C]
        "switches": out.switches[0, :, :robots].tolist(),       # [lifetime, robot]
        "hold_steps": out.hold_steps[0, :, :robots].tolist(),   # [lifetime, robot, A/B/C]
        "connections": out.connections[0].tolist(),
        "steps": out.steps[0].tolist(),
    }


def run_options(config: dict[str, Any]) -> dict[str, Any]:
    """A configuration of :meth:`RunConfig.to_dict` as option -> value (``--seed``,
    ``run.generations``, ``task.walls``, ``cone2.credit``): what a resume compares."""
    sections = {"run": config["run"], "task": config["task"], config["method"]: config["algorithm"]}
    return {**{f"--{k}": config[k] for k in ("method", "env", "seed", "profile")},
            **flatten(sections)}


def load_config(folder: Path, same_version: bool = True
                ) -> tuple[RunConfig, dict[str, Any]]:
    """The configuration of the run in ``folder``, validated as a profile would be, and the
    record of ``config.json`` it comes from; ``ValueError`` naming the folder when there is
    none, it is damaged, or (with ``same_version``) another version of conevo wrote it."""
    record = read_record(folder, "config.json", "run", ("config",), same_version)
    try:
        cfg = RunConfig.from_dict(record["config"])
        resolve(cfg.to_profile(), cfg.method, cfg.env, cfg.seed)
    except (ValueError, TypeError) as exc:
        raise InputError(f"damaged file {folder / 'config.json'}: {exc}") from None
    return cfg, record


def run_config(folder: str | Path, resume: bool = False, method: str | None = None,
               env: int | None = None, profile: str | None = None, seed: int | None = None,
               overrides: dict[str, Any] | None = None) -> RunConfig:
    """The configuration ``conevo evolve`` runs in ``folder``: from the options (profile
    ``quick`` and seed 0 unless given), or, resuming a run the folder holds, the stored one,
    with which every option given must agree (:meth:`Run.execute` names those that do not).
    Resuming a folder without a run needs ``method`` and ``env`` to start one."""
    folder = output_path(folder)
    if resume and (folder / "config.json").exists():
        stored = load_config(folder)[0]
        if all(v is None for v in (method, env, profile, seed)) and not overrides:
            return stored
        base = load_profile(profile) if profile is not None else stored.to_profile()
        return resolve(apply_overrides(base, overrides or {}),
                       stored.method if method is None else method,
                       stored.env if env is None else env,
                       stored.seed if seed is None else seed)
    if method is None or env is None:
        raise InputError(f"{folder} holds no run (no config.json): give --method "
                         "and --env to start one" if resume else "give --method and --env")
    return resolve(apply_overrides(load_profile(profile or "quick"), overrides or {}),
                   method, env, 0 if seed is None else seed)


class Run:
    """An evolutionary run in a folder; :meth:`execute` runs (or resumes) it to the end."""

    def __init__(self, cfg: RunConfig, folder: str | Path) -> None:
        self.cfg = cfg
        self.folder = output_path(folder)
        self.method = make_method(cfg)
        self.env = get_environment(cfg.env)

    @property
    def final_path(self) -> Path:
        return self.folder / "final.json"

    @property
    def identity(self) -> dict[str, Any]:
        """The :data:`FINAL_IDENTITY` values of this run."""
        return {k: getattr(self.cfg, k) for k in FINAL_IDENTITY}

    def _prepare(self, resume: bool) -> dict[str, str] | None:
        """Write or check ``config.json``; the software stack the run started on (None for a
        folder written before stacks were recorded)."""
        config_path = self.folder / "config.json"
        record = {"config": self.cfg.to_dict(), "version": __version__}
        if config_path.exists():
            if not resume:
                raise InputError(f"{self.folder} already holds a run: use --resume, or "
                                 "another --out")
            stored = load_config(self.folder)[1]
            refuse_changes(self.folder, "run", run_options(stored["config"]),
                           run_options(record["config"]))
            # the same options under another profile name: the run keeps the name it began with
            self.cfg = replace(self.cfg, profile=stored["config"]["profile"])
            return stored.get("stack")
        stray = stray_files(self.folder)
        if stray:
            raise InputError(f"{self.folder} holds files but no config.json ({stray[0]}): "
                             "give an empty or new folder")
        stack = software_stack()
        save_json(config_path, sealed(stamped({**record, "git_commit": git_commit(),
                                               "stack": stack}), self.folder))
        return stack

    def execute(self, resume: bool = False,
                progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
        """Run to the last generation (from the newest good checkpoint when resuming)."""
        output_folder(self.folder)
        with FolderLock(self.folder, ("checkpoints",)):
            clear_leftovers(self.folder, self.folder / "checkpoints")
            started_on = self._prepare(resume)
            expected = None
            if resume and (self.final_path.exists()
                           or (self.folder / "fittest_team.npz").exists()):
                try:
                    final = finished_result(self.folder, self.identity)
                    if not is_sealed(final):
                        sys.stderr.write(older_note(self.folder, ["final.json"]))
                    return final
                except StaleMetrics as exc:
                    expected = exc.final
                    sys.stderr.write(f"conevo: {exc}; redoing {self.folder.name} from its "
                                     "newest checkpoint whose rows it holds (from the start "
                                     "if none), to the results its final.json holds\n")
                except EditedRun as exc:
                    raise InputError(f"{exc}: {NEVER_OVERWRITTEN}") from None
                except ValueError as exc:
                    sys.stderr.write(f"conevo: {exc}; running {self.folder.name} again "
                                     "from its newest checkpoint (from the start if it has "
                                     "none)\n")
            return self._evolve(resume, progress, started_on, expected)

    def _resume_point(self) -> tuple[int, dict[str, Any] | None, list[dict[str, Any]]]:
        """Where a resumed run goes on: the newest checkpoint of this run whose rows
        ``metrics.csv`` holds, as ``(generation, state, rows up to it)``, or ``(0, None, [])``.
        A ``metrics.csv`` that was edited or lost (damaged, rows changed or missing) costs
        the checkpoints whose rows it no longer holds: the run says so and goes on from an
        earlier one, or from the start; the seed gives the same generations again."""
        path = self.folder / "metrics.csv"
        try:
            rows = read_metrics(path)
        except ValueError as exc:
            sys.stderr.write(f"conevo: {exc}: none of its rows is used\n")
            rows = []
        newest = None
        for generation, state in good_checkpoints(self.folder / "checkpoints",
                                                  self.cfg.fingerprint()):
            kept = [r for r in rows if float(r["generation"]) <= generation]
            if len(kept) == generation and metrics_digest(kept) == state["metrics"]:
                if newest is not None:
                    sys.stderr.write(f"conevo: {path} does not hold the rows of the "
                                     f"checkpoint of generation {newest}; resuming "
                                     f"{self.folder.name} from generation {generation}, "
                                     "whose rows it holds\n")
                return generation, state, kept
            newest = generation if newest is None else newest
        if newest is not None:
            sys.stderr.write(f"conevo: {path} does not hold the rows of any checkpoint (edited "
                             f"or lost); running {self.folder.name} again from generation "
                             "0\n")
        return 0, None, []

    def _evolve(self, resume: bool, progress: Callable[[int, int], None] | None,
                started_on: dict[str, str] | None,
                expected: dict[str, Any] | None = None) -> dict[str, Any]:
        cfg = self.cfg
        checkpoints = self.folder / "checkpoints"
        metrics_path = self.folder / "metrics.csv"
        start, state, rows = self._resume_point() if resume else (0, None, [])
        if state is None:
            strategy = self.method.make_strategy(stream(cfg.seed, 0))
            counters = {"team_trials": 0, "robot_steps": 0, "wall_s": 0.0, "best_ever": None}
            fittest = Reevaluated(cfg.reeval_lifetimes) if cfg.reeval_lifetimes else None
        else:
            self._note_stack_changes(started_on)
            strategy = self.method.restore(state["strategy"])
            counters = state["counters"]
            fittest = None if state["fittest"] is None \
                else Reevaluated.from_state_dict(state["fittest"])
        for generation in range(start, cfg.generations):
            tick = time.perf_counter()
            rows.append(self._generation(strategy, generation, counters, fittest))
            counters["wall_s"] += time.perf_counter() - tick
            rows[-1]["wall_s"] = round(counters["wall_s"], 3)
            write_metrics(metrics_path, rows)
            done = generation + 1
            if done % cfg.checkpoint_every == 0 or done == cfg.generations:
                save_state(checkpoint_path(checkpoints, done),
                           {"generation": done, "run": cfg.fingerprint(),
                            "metrics": metrics_digest(rows),
                            "strategy": strategy.state_dict(), "counters": counters,
                            "fittest": None if fittest is None else fittest.state_dict()})
            if progress is not None:
                progress(done, cfg.generations)
        return self._finish(strategy, counters, fittest, expected)

    def _note_stack_changes(self, started_on: dict[str, str] | None) -> None:
        """Say on stderr when the run resumes on another software stack or CPU than
        ``started_on`` (:mod:`conevo.experiments.provenance`)."""
        changes = stack_changes(started_on, software_stack())
        if changes:
            sys.stderr.write(f"conevo: {self.folder.name} started on another software stack "
                             f"({'; '.join(changes)}): the generations it resumes may differ "
                             "in rare trials from those of an uninterrupted run\n")

    def _generation(self, strategy, generation: int, counters: dict[str, Any],
                    fittest: Reevaluated | None) -> dict:
        cfg = self.cfg
        cands = strategy.ask()
        scen = draw_scenarios(cfg.task, self.env, cfg.max_robots, cfg.lifetimes,
                              stream(cfg.seed, 1, generation))
        nets, rows = self.method.teams(strategy, cands)
        outcome = engine.simulate(cfg.task, self.env, nets, Trials.build(rows, scen))
        credit = self.method.credit(outcome, cands)
        team = credit.sum(axis=1) if credit.ndim == 2 else credit
        team_size = self.method.team_size(strategy)
        best = int(np.argmax(team))
        if fittest is not None:
            self._reevaluate(fittest, cands[best], generation)
        strategy.tell(credit)
        coop = outcome.cooperative_joins().mean(axis=1)
        prev = counters["best_ever"]
        counters["best_ever"] = float(team[best]) if prev is None else max(prev, float(team[best]))
        counters["team_trials"] += len(cands)
        counters["robot_steps"] += outcome.robot_steps()
        return {
            "generation": generation + 1,
            "best_fitness": float(team[best]),
            "mean_fitness": float(team.mean()),
            "best_ever_fitness": counters["best_ever"],
            "best_team_fitness": float(outcome.team_fitness[best].mean()),
            "mean_team_fitness": float(outcome.team_fitness.mean()),
            "best_cooperative_joins": float(coop[best]),
            "mean_cooperative_joins": float(coop.mean()),
            "team_size": team_size,
            "species": self.method.species(strategy),
            "team_trials": counters["team_trials"],
            "robot_steps": counters["robot_steps"],
        }

    def _reevaluate(self, fittest: Reevaluated, trial, generation: int) -> None:
        """Offer the generation's best team, re-evaluated on fresh lifetimes, to ``fittest``."""
        nets, rows = compact_team(*self.method.team_of(trial))
        out = evaluate_team(self.cfg, nets, rows, fittest.lifetimes,
                            stream(self.cfg.seed, REEVALUATION_STREAM, generation))
        value = float(out.selection_fitness()[0, : rows.size].sum())
        fittest.offer(generation + 1, value, nets, rows, out.robot_steps())

    def _finish(self, strategy, counters: dict[str, Any], fittest: Reevaluated | None,
                expected: dict[str, Any] | None = None) -> dict[str, Any]:
        """Evaluate the fittest team and write the result files; with ``expected`` (the
        ``final.json`` of a run being redone), refuse to replace it with other results."""
        cfg = self.cfg
        nets, rows = self.method.team_of(strategy.best()) if fittest is None \
            else fittest.team()
        out = evaluate_team(cfg, nets, rows, cfg.eval_lifetimes,
                            stream(cfg.seed, FINAL_EVALUATION_STREAM))
        final = {
            "method": cfg.method, "env": cfg.env, "seed": cfg.seed, "profile": cfg.profile,
            "generations": cfg.generations, "team_size": int(rows.size),
            "populations": self.method.team_size(strategy),
            "evaluations": counters["team_trials"], "robot_steps": counters["robot_steps"],
            "wall_s": round(counters["wall_s"], 3),
            "eval_lifetimes": cfg.eval_lifetimes,
            "best_selection_fitness": counters["best_ever"],
            **outcome_summary(out, int(rows.size)),
        }
        if fittest is not None:
            final["reevaluation"] = fittest.summary()
        if expected is not None:
            changed = [k for k in sorted(set(final) | set(without_seal(expected)))
                       if k not in (*CLOCK_COLUMNS, FORMAT_KEY)
                       and final.get(k) != expected.get(k)]
            if changed:
                raise InputError(f"{self.final_path}: redoing the run gave another "
                                 f"{changed[0]} than it holds, so it and fittest_team.npz are "
                                 "kept (is this another software stack?)")
        save_team(self.folder / "fittest_team.npz", nets, rows, cfg.task)
        save_json(self.final_path, sealed(stamped(final), self.folder, SEALED_FILES))
        return final
