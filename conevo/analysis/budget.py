"""The budget ladder at a glance: the same cells at growing budgets, read from disk.

A ladder folder holds one study folder per rung (any names: ``x1``, ``x5``, ``paper``), each
written by ``conevo study`` with the same environments, methods, seeds and task reading and its
own budget. A rung's budget is its team trials per run (generations x team trials per
generation, the paper's evaluation count, decisions A10); rungs are ordered by it.

* ``ladder.csv``: per rung x environment x method, the finished runs' final team fitness and
  cooperative joins per lifetime (mean, sd), CONE-2's final team size, the wall time per run,
  and three two-sided Welch tests: CONE-2 against NEAT in fitness at that rung, and each
  method's fitness and cooperative joins against the first rung's (the smallest budget).
* ``ladder.png``: fitness and cooperative joins per lifetime against team trials per run (log
  scale), each run a dot and the mean a line, with the random floor, the solo ceiling and the
  scripted ceiling of each environment.
* ``ladder_team_size.png`` and ``ladder_curves.png``: CONE-2's robots, and each method's best
  team fitness, over generations at each rung (mean over runs).

Every study is read with :func:`~conevo.analysis.loading.load_study`, so a damaged or edited
run stops the summary with an error naming it, and a rung still running counts the runs it
has finished.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from conevo.analysis.figures import metrics_table, png_bytes, shared_legend
from conevo.analysis.loading import RunResult, StudyResults, load_study
from conevo.analysis.readings import write_csv
from conevo.analysis.statistics import mean_sd, welch
from conevo.registry import method_names, method_spec
from conevo.storage import atomic_write, output_folder, output_path
from conevo.validation import InputError, check_distinct

COLUMNS = ("rung", "team_trials", "env", "method", "runs", "planned", "fitness_mean",
           "fitness_sd", "cooperative_joins_mean", "cooperative_joins_sd", "team_size_mean",
           "wall_s_per_run", "p_cone2_vs_neat", "p_fitness_vs_first",
           "p_cooperation_vs_first")
#: Reference lines of ``ladder.png``: (control, key, label, colour, line style); each label
#: says whether the line is measured or computed (a measured scripted ceiling can lie below
#: the computed solo one where lifetimes are short).
REFERENCES = (("floors", "team_fitness", "random floor (measured)", "k", "-"),
              ("ceilings", "solo_ceiling", "solo ceiling (computed)", "#9467bd", ":"),
              ("ceilings", "team_fitness", "scripted ceiling (measured)", "g", "--"))
RUNG_SHADES = ("#9ecae1", "#4292c6", "#08519c", "#08306b")


@dataclass(frozen=True)
class Rung:
    """One rung: its study and its budget in team trials per run."""

    name: str
    study: StudyResults
    team_trials: int


def team_trials_per_run(study: StudyResults) -> int:
    """Generations x team trials per generation of a study's profile."""
    run = study.profile.get("run", {})
    try:
        return int(run["generations"]) * int(run["team_trials_per_generation"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"damaged file {study.folder / 'study.json'}: its profile has no "
                         "generations or team trials per generation") from None


def load_ladder(folder: str | Path, envs: Sequence[int] | None = None) -> list[Rung]:
    """Every rung of a ladder folder (a sub-folder with a ``study.json``), by budget; with
    ``envs``, each rung seen through those environments only (a rung that is also a
    ten-environment study, the quick reproduction, beside rungs of three)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no such ladder folder: {folder}")
    rungs, planned = [], set()
    for sub in sorted(p for p in folder.iterdir() if (p / "study.json").exists()):
        study = load_study(sub)
        planned.update(study.envs)
        rungs.append(Rung(sub.name, study if envs is None else study.restricted(envs),
                          team_trials_per_run(study)))
    if not rungs:
        raise InputError(f"{folder} holds no study folder (a sub-folder with study.json)")
    if envs is not None:
        check_distinct("--envs", list(envs))
        held = sorted(planned)
        absent = [e for e in envs if e not in held]
        if absent:
            raise InputError(f"--envs: environment {absent[0]} is in no rung of {folder} "
                             f"(its rungs plan {', '.join(map(str, held))})")
    return sorted(rungs, key=lambda r: (r.team_trials, r.name))


def _values(runs: list[RunResult], key: str) -> list[float]:
    if key == "team_fitness":
        return [r.team_fitness for r in runs]
    return [v for v in (r.cooperation(key) for r in runs) if v is not None]


def ladder_rows(rungs: list[Rung]) -> list[dict[str, Any]]:
    """One row per rung x environment x method with finished runs (:data:`COLUMNS`)."""
    rows = []
    first = rungs[0].study
    for rung in rungs:
        study = rung.study
        for env in study.envs:
            fitness = {m: _values(study.select(env, m), "team_fitness") for m in method_names()}
            for method in study.methods:
                runs = study.select(env, method)
                if not runs:
                    continue
                coop = _values(runs, "cooperative_joins")
                base = first.select(env, method)
                fit_mean, fit_sd, _ = mean_sd(fitness[method])
                coop_mean, coop_sd, _ = mean_sd(coop)
                rows.append({
                    "rung": rung.name, "team_trials": rung.team_trials, "env": env,
                    "method": method, "runs": len(runs),
                    "planned": study.planned_runs(env, method),
                    "fitness_mean": fit_mean, "fitness_sd": fit_sd,
                    "cooperative_joins_mean": coop_mean, "cooperative_joins_sd": coop_sd,
                    "team_size_mean": float(np.mean([r.final["team_size"] for r in runs])),
                    "wall_s_per_run": round(float(np.mean([r.final["wall_s"] for r in runs])),
                                            1),
                    "p_cone2_vs_neat": welch(fitness["cone2"], fitness["neat"]).p_value,
                    "p_fitness_vs_first": (
                        math.nan if study is first else
                        welch(fitness[method], _values(base, "team_fitness")).p_value),
                    "p_cooperation_vs_first": (
                        math.nan if study is first else
                        welch(coop, _values(base, "cooperative_joins")).p_value),
                })
    return rows


def _envs(rungs: list[Rung]) -> list[int]:
    """The environments with a finished run in some rung (a rung just started has none)."""
    return sorted({run.env for r in rungs for run in r.study.runs})


def ladder_png(rungs: list[Rung]) -> bytes:
    """Fitness and cooperative joins against team trials per run, a row per environment."""
    envs = _envs(rungs)
    fig = Figure(figsize=(8.0, 2.6 * len(envs) + 0.8), dpi=100)
    axes = fig.subplots(len(envs), 2, squeeze=False)
    budgets = [r.team_trials for r in rungs]
    for (ax_fit, ax_coop), env in zip(axes, envs):
        for method in method_names():
            for ax, key in ((ax_fit, "team_fitness"), (ax_coop, "cooperative_joins")):
                xs, means = [], []
                for rung in rungs:
                    values = _values(rung.study.select(env, method), key)
                    if values:
                        ax.scatter([rung.team_trials] * len(values), values, s=10,
                                   color=method_spec(method).color, alpha=0.5, lw=0)
                        xs.append(rung.team_trials)
                        means.append(float(np.mean(values)))
                if xs:
                    ax.plot(xs, means, color=method_spec(method).color, marker="o", ms=3, lw=1.2,
                            label=method_spec(method).label)
        controls = next((r.study for r in rungs if env in r.study.floors), rungs[0].study)
        for attr, key, label, color, style in REFERENCES:
            value = getattr(controls, attr).get(env, {}).get(key)
            if value is not None:
                ax_fit.axhline(value, color=color, ls=style, lw=1, label=label)
        floor_coop = controls.floors.get(env, {}).get("cooperative_joins_per_team")
        if floor_coop is not None:
            ax_coop.axhline(float(np.mean(floor_coop)), color="k", lw=1, label=REFERENCES[0][2])
        for ax, label in ((ax_fit, "team fitness"), (ax_coop, "cooperative joins / lifetime")):
            ax.set_xscale("log")
            ax.set_xticks(budgets, [f"{b:,}\n{r.name}" for b, r in zip(budgets, rungs)],
                          fontsize=7)
            ax.minorticks_off()
            ax.set_ylabel(label, fontsize=8)
            ax.set_title(f"environment {env}", fontsize=8)
            ax.tick_params(labelsize=7)
        ax_fit.set_ylim(0, 1.05)
        ax_coop.set_ylim(bottom=0)
    for ax in axes[-1]:
        ax.set_xlabel("team trials per run (log)", fontsize=8)
    shared_legend(fig, axes)
    fig.suptitle("Final fittest teams against the budget (dots: runs; lines: means)",
                 fontsize=9)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    return png_bytes(fig)


def _over_generations(rungs: list[Rung], methods: tuple[str, ...], column: str, ylabel: str,
                      title: str, ylim: tuple[float, float]) -> bytes:
    """Per environment and method, a metrics column over generations, a line per rung."""
    envs = _envs(rungs)
    fig = Figure(figsize=(4.0 * len(methods) + 0.5, 2.4 * len(envs) + 0.8), dpi=100)
    axes = fig.subplots(len(envs), len(methods), squeeze=False)
    for row, env in zip(axes, envs):
        for ax, method in zip(row, methods):
            drawn = False
            for k, rung in enumerate(rungs):
                runs = rung.study.select(env, method)
                if not runs:
                    continue
                drawn = True
                table = metrics_table(runs, column)
                # rungs share seeds, so a run's first generations coincide at every rung:
                # the smaller rungs are drawn wider, underneath
                ax.plot(np.arange(1, table.shape[1] + 1), np.nanmean(table, axis=0),
                        lw=max(0.8, 3.2 - 1.6 * k),
                        color=RUNG_SHADES[min(k, len(RUNG_SHADES) - 1)],
                        label=f"{rung.name} ({len(runs)} runs)")
            ax.set_xscale("log")
            ax.set_ylim(*ylim)
            ax.set_title(f"{method_spec(method).label}, environment {env}", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_ylabel(ylabel, fontsize=8)
            if drawn:
                ax.legend(fontsize=6)
            else:  # a cell no rung has finished yet (a third environment just started)
                ax.text(0.5, 0.5, "no finished run yet", ha="center", va="center",
                        transform=ax.transAxes, fontsize=8, color="0.5")
    for ax in axes[-1]:
        ax.set_xlabel("generation (log)", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return png_bytes(fig)


def write_ladder(folder: str | Path, out: str | Path | None = None,
                 envs: Sequence[int] | None = None) -> list[Path]:
    """Write ``ladder.csv`` and the three figures into ``out`` (the ladder folder by default),
    of ``envs`` only where given; everything is read before anything is written. Returns the
    paths written."""
    out = output_path(folder if out is None else out)
    rungs = load_ladder(folder, envs)
    if not _envs(rungs):
        raise InputError(f"{folder}: no rung has a finished run yet")
    rows = ladder_rows(rungs)
    figures = {
        "ladder.png": ladder_png(rungs),
        "ladder_team_size.png": _over_generations(
            rungs, ("cone2",), "team_size", "robots",
            "CONE-2 team size over generations at each rung (mean over runs; the rungs share "
            "seeds)", (0, 11)),
        "ladder_curves.png": _over_generations(
            rungs, method_names(), "best_team_fitness", "best team's fitness",
            "Best team fitness over generations at each rung (mean over runs; the rungs share "
            "seeds)", (0, 1.05)),
    }
    output_folder(out)
    write_csv(out / "ladder.csv", rows, COLUMNS)
    for name, data in figures.items():
        atomic_write(out / name, data)
    return [out / "ladder.csv", *(out / name for name in figures)]
