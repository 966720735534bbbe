"""The report's figures, rendered to PNG bytes with Matplotlib's Agg canvas (no display).

* :func:`figure4_png`: the paper's Figure 4, mean normalised team fitness per environment for
  CONE-2, NEAT and the homogeneous control, error bars +- one sample standard deviation over
  runs (decisions I2), with the random-team floor, the solo ceiling (1-robot joins only) and
  the scripted ceiling of each environment drawn as short reference lines across its group of
  bars, each labelled with what it is: the floor and the scripted ceiling are measured, the solo
  ceiling is computed from the rules (so a short lifetime can put the scripted ceiling below
  the solo one, :func:`scripted_below_solo`).
* :func:`curves_png`: per environment, the team fitness (normalised, lambda = 0) of the
  generation's best team over generations, mean +- sd over runs, both methods.
* :func:`team_size_png`: per environment, the number of CONE-2 robots over generations,
  mean +- sd over runs, with the paper's sizes (3 in environment 1, else 10) for reference.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from conevo.analysis.loading import RunResult, StudyResults
from conevo.analysis.statistics import mean_sd
from conevo.registry import method_names, method_spec

#: How the homogeneous control is drawn beside the methods (:class:`~conevo.registry.MethodSpec`
#: gives theirs).
CONTROL_STYLE = ("homogeneous control", "#7f7f7f")
#: Team sizes the paper reports for CONE-2 (§VI): 3 robots in environment 1, else 10.
PAPER_TEAM_SIZE = {1: 3}


def series_style(series: str) -> tuple[str, str]:
    """(label, colour) of a series: a method, or ``control``."""
    if series == "control":
        return CONTROL_STYLE
    spec = method_spec(series)
    return spec.label, spec.color


def run_values(study: StudyResults, env: int) -> dict[str, list[float]]:
    """Per-run final team fitness of each series of an environment: every registered method,
    then the control (the homogeneous re-runs of the runs that have one)."""
    values = {m: [r.team_fitness for r in study.select(env, m)] for m in method_names()}
    values["control"] = [float(r.homogeneous["team_fitness"]) for m in method_names()
                         for r in study.select(env, m) if r.homogeneous is not None]
    return values


def scripted_below_solo(study: StudyResults) -> list[int]:
    """Environments whose scripted ceiling lies below their solo ceiling: the scripted team is
    measured on finite lifetimes (it may not finish the schema in time), the solo ceiling is
    computed from the rules, so a short lifetime can put the first below the second."""
    below = []
    for env in study.envs:
        ceiling = study.ceilings.get(env, {})
        scripted, solo = ceiling.get("team_fitness"), ceiling.get("solo_ceiling")
        if scripted is not None and solo is not None and scripted < solo - 1e-9:
            below.append(env)
    return below


def reference_labels(study: StudyResults) -> dict[str, str]:
    """What each reference line of Figure 4 is, as its legend says: the floor and the scripted
    ceiling are measured (on how many teams or lifetimes), the solo ceiling is computed."""
    floor = next(iter(study.floors.values()), {})
    iterations = study.run_record.get("config", {}).get("task", {}).get("iterations")
    lifetimes = study.profile.get("run", {}).get("eval_lifetimes")  # the controls' lifetimes
    length = f" of {iterations} iterations" if iterations else ""
    over = (f"{lifetimes} lifetime{'' if lifetimes == 1 else 's'}{length}" if lifetimes
            else "its lifetimes")
    return {"floor": f"random floor (measured: {floor.get('teams', 'the')} random teams)",
            "solo": "solo ceiling (computed: every 1-robot join made)",
            "scripted": f"scripted ceiling (measured: a scripted team, {over})"}


def figure4_png(study: StudyResults) -> bytes:
    """Figure 4: bars of mean team fitness per environment, +- 1 sd, floor and ceilings, each
    reference line labelled with what it is (and a note where the measured scripted ceiling
    lies below the computed solo ceiling)."""
    envs = study.envs
    fig = Figure(figsize=(max(7.5, 1.0 * len(envs) + 2), 4.6), dpi=110)
    ax = fig.add_subplot()
    every = (*method_names(), "control")
    width = 0.81 / len(every)  # 0.27 for two methods and the control
    x = np.arange(len(envs))
    for k, series in enumerate(every):
        stats = [mean_sd(run_values(study, env)[series]) for env in envs]
        means = np.array([s[0] for s in stats])
        sds = np.nan_to_num(np.array([s[1] for s in stats]))
        label, color = series_style(series)
        ax.bar(x + (k - (len(every) - 1) / 2) * width, np.nan_to_num(means), width, yerr=sds,
               capsize=2, color=color, label=label, error_kw={"lw": 0.8})
    labels = reference_labels(study)
    for series, key, kind, color, style in (
            (study.floors, "team_fitness", labels["floor"], "k", "-"),
            (study.ceilings, "solo_ceiling", labels["solo"], "#9467bd", ":"),
            (study.ceilings, "team_fitness", labels["scripted"], "g", "--")):
        labelled = False
        for i, env in enumerate(envs):
            value = series.get(env, {}).get(key)
            if value is None:
                continue
            half = len(every) / 2 * width
            ax.plot([i - half, i + half], [value, value], color=color, ls=style, lw=1.6,
                    label=None if labelled else kind)
            labelled = True
    ax.set_xticks(x, [str(e) for e in envs])
    ax.set_xlabel("environment")
    ax.set_ylabel("normalised team fitness")
    ax.set_ylim(0, 1.1)
    ax.set_title("Mean team fitness of the fittest teams (error bars: +-1 sd over runs)",
                 fontsize=9)
    ax.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    below = scripted_below_solo(study)
    if below:
        fig.text(0.5, 0.01, f"environment{'s' if len(below) > 1 else ''} "
                 f"{', '.join(map(str, below))}: the scripted ceiling (measured on finite "
                 "lifetimes, where the script did not always finish) lies below the solo "
                 "ceiling (computed)", ha="center", fontsize=6.5)
    fig.tight_layout(rect=(0, 0.03 if below else 0, 1, 1))
    return png_bytes(fig)


def curves_png(study: StudyResults) -> bytes:
    """Team fitness of each generation's best team, mean +- sd over runs, per environment."""
    def draw(ax, env: int) -> None:
        for method in study.methods:
            label, color = series_style(method)
            _band(ax, study.select(env, method), "best_team_fitness", color, label)
        ax.set_ylim(0, 1.05)

    return _panels(study.envs, draw, "best team's fitness (normalised)",
                   "Team fitness of each generation's best team (mean +-1 sd over runs)")


def team_size_png(study: StudyResults) -> bytes:
    """CONE-2 robots over generations, mean +- sd over runs, per environment."""
    def draw(ax, env: int) -> None:
        _band(ax, study.select(env, "cone2"), "team_size", series_style("cone2")[1], "CONE-2")
        ax.axhline(PAPER_TEAM_SIZE.get(env, 10), color="k", ls=":", lw=1, label="paper")
        ax.set_ylim(0, 11)

    return _panels(study.envs, draw, "robots",
                   "CONE-2 team size over generations (mean +-1 sd over runs)")


def metrics_table(runs: Sequence[RunResult], column: str) -> np.ndarray:
    """One metrics column of each run, a row per run aligned by generation (NaN after a
    run's last generation)."""
    length = max(len(r.metrics[column]) for r in runs)
    table = np.full((len(runs), length), np.nan)
    for i, r in enumerate(runs):
        table[i, : len(r.metrics[column])] = r.metrics[column]
    return table


def _band(ax, runs: Sequence[RunResult], column: str, color: str, label: str) -> None:
    """Mean +- sd over runs of one metrics column, aligned by generation."""
    if not runs:
        return
    table = metrics_table(runs, column)
    length = table.shape[1]
    count = np.sum(np.isfinite(table), axis=0)
    mean = np.nanmean(table, axis=0)
    sd = np.array([np.nanstd(col, ddof=1) if n >= 2 else 0.0
                   for col, n in zip(table.T, count)])
    gens = np.arange(1, length + 1)
    ax.plot(gens, mean, color=color, lw=1.2, label=label)
    ax.fill_between(gens, mean - sd, mean + sd, color=color, alpha=0.2, lw=0)


def _panels(envs: Sequence[int], draw, ylabel: str, title: str) -> bytes:
    """One small plot per environment, five to a row."""
    cols = min(5, max(1, len(envs)))
    rows = (len(envs) + cols - 1) // cols
    fig = Figure(figsize=(max(2.6 * cols, 5.5), 2.2 * rows + 0.9), dpi=100)
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True)
    for ax, env in zip(axes.flat, envs):
        draw(ax, env)
        ax.set_title(f"environment {env}", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[len(envs):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("generation", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel, fontsize=8)
    shared_legend(fig, axes)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    return png_bytes(fig)


def shared_legend(fig: Figure, axes: np.ndarray) -> None:
    """One legend below the panels: each label once, with the first handle drawn for it."""
    legend = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            legend.setdefault(label, handle)
    if legend:
        fig.legend(list(legend.values()), list(legend), loc="lower center", fontsize=7,
                   ncol=len(legend))


def png_bytes(fig: Figure) -> bytes:
    """A figure as PNG bytes (the Agg canvas: no display needed)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
