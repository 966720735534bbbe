"""The readings sweep at a glance: ``readings.csv`` and a heat map, read from the sweep folder.

For every reading x environment x method: the final team fitness of the runs (mean, sd, the
fraction of runs above zero), the reading's random floor, solo ceiling and scripted ceiling,
and a one-sided Welch t-test of the runs against the floor's random teams (H1: evolved >
random); then the same for cooperation: cooperative joins per lifetime of the fittest teams
(joins that required 2 or 3 robots), co-held block-steps per lifetime, the team fitness
earned by cooperative joins, and the test of the joins against those of the random teams.
Columns a sweep written before conevo recorded cooperation cannot fill are NaN. The summary is
written from studies checked as the report checks them (:func:`write_summary`).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from conevo.analysis.loading import load_study
from conevo.analysis.statistics import p_greater, welch
from conevo.storage import atomic_write, load_json

COLUMNS = ("reading", "env", "method", "runs", "mean", "sd", "frac_positive", "random_floor",
           "solo_ceiling", "scripted_ceiling", "p_vs_floor", "cooperative_joins",
           "co_hold_steps", "cooperative_fitness", "floor_cooperative_joins",
           "p_cooperation_vs_floor", "evaluations", "wall_s")


def _json(path: Path) -> dict[str, Any] | None:
    return load_json(path) if path.exists() else None


def _rows(path: Path) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def summarise(sweep: Path, names: list[str]) -> list[dict[str, Any]]:
    """One row per reading x environment x method of a sweep folder."""
    out = []
    for name in names:
        folder = sweep / "readings" / name
        results = _rows(folder / "results.csv")
        for env in sorted({int(r["env"]) for r in results}):
            floor = _json(folder / "controls" / f"floor_env{env:02d}.json") or {}
            ceiling = _json(folder / "controls" / f"ceiling_env{env:02d}.json") or {}
            floor_values = np.asarray(floor.get("team_fitness_per_team", []), float)
            floor_coop = floor.get("cooperative_joins_per_team")
            for method in ("cone2", "neat"):
                rows = _cell(results, env, method)
                if not rows:
                    continue
                values = np.array([float(r["team_fitness"]) for r in rows])
                coop = {k: _column(rows, k) for k in
                        ("cooperative_joins", "co_hold_steps", "cooperative_fitness")}
                out.append({
                    "reading": name, "env": env, "method": method, "runs": len(values),
                    "mean": values.mean(), "sd": values.std(ddof=1) if len(values) > 1 else 0.0,
                    "frac_positive": float((values > 0).mean()),
                    "random_floor": floor.get("team_fitness", math.nan),
                    "solo_ceiling": ceiling.get("solo_ceiling", math.nan),
                    "scripted_ceiling": ceiling.get("team_fitness", math.nan),
                    "p_vs_floor": p_greater(values, floor_values),
                    **{k: float(v.mean()) for k, v in coop.items()},
                    "floor_cooperative_joins": (math.nan if floor_coop is None
                                                else float(np.mean(floor_coop))),
                    "p_cooperation_vs_floor": (
                        math.nan if floor_coop is None
                        or np.isnan(coop["cooperative_joins"]).any()
                        else p_greater(coop["cooperative_joins"], floor_coop)),
                    "evaluations": sum(int(r["evaluations"]) for r in rows),
                    "wall_s": round(sum(float(r["wall_s"]) for r in rows), 1),
                })
    return out


def _column(rows: list[dict[str, str]], key: str) -> np.ndarray:
    """A numeric ``results.csv`` column (NaN where the run did not record it)."""
    return np.array([float(r[key]) if r.get(key) not in (None, "") else math.nan
                     for r in rows])


#: Columns of ``gaps.csv``: per reading, environment and measure, CONE-2 against NEAT.
GAP_COLUMNS = ("reading", "env", "measure", "cone2_mean", "neat_mean", "n_cone2", "n_neat",
               "difference", "ci_low", "ci_high", "p_value", "neat_from", "cone2_change",
               "p_cone2_change", "neat_change", "p_neat_change")
#: The measures compared (columns of ``results.csv``).
GAP_MEASURES = ("team_fitness", "cooperative_joins")


def method_gaps(sweep: Path, names: list[str]) -> list[dict[str, Any]]:
    """CONE-2 minus NEAT per reading, environment and measure: the difference of the means
    over runs, its 95 % interval and the two-sided Welch p-value (docs/analysis.md).

    A reading that ran CONE-2 only (an option of CONE-2's alone) is compared with the NEAT
    runs of the first reading, the sweep's baseline, which are the same runs NEAT would
    make under it (same task options, same seeds); ``neat_from`` names the reading used.
    ``cone2_change`` and ``neat_change`` are each method's mean under the reading minus its
    mean under the baseline, with two-sided Welch p-values: what moved the gap, and which way.
    """
    results = {name: _rows(sweep / "readings" / name / "results.csv") for name in names}
    out = []
    for name in names:
        for env in sorted({int(r["env"]) for r in results[name]}):
            cone2 = _cell(results[name], env, "cone2")
            neat_from = name if _cell(results[name], env, "neat") else names[0]
            neat = _cell(results[neat_from], env, "neat")
            if not cone2 or not neat:
                continue
            for measure in GAP_MEASURES:
                a, b = _column(cone2, measure), _column(neat, measure)
                if np.isnan(a).any() or np.isnan(b).any():
                    continue
                c = welch(a, b)
                out.append({"reading": name, "env": env, "measure": measure,
                            "cone2_mean": c.mean_a, "neat_mean": c.mean_b, "n_cone2": c.n_a,
                            "n_neat": c.n_b, "difference": c.difference, "ci_low": c.ci_low,
                            "ci_high": c.ci_high, "p_value": c.p_value,
                            "neat_from": neat_from,
                            **_change(a, results[names[0]], env, "cone2", measure),
                            **_change(b, results[names[0]], env, "neat", measure)})
    return out


def _change(values: np.ndarray, baseline: list[dict[str, str]], env: int, method: str,
            measure: str) -> dict[str, float]:
    """``values`` against the baseline reading's runs of the same cell: the difference of the
    means and its two-sided Welch p-value (NaN where the baseline lacks the cell)."""
    base = _column(_cell(baseline, env, method), measure)
    if base.size == 0 or np.isnan(base).any():
        return {f"{method}_change": math.nan, f"p_{method}_change": math.nan}
    c = welch(values, base)
    return {f"{method}_change": float(values.mean() - base.mean()),
            f"p_{method}_change": c.p_value}


def _cell(rows: list[dict[str, str]], env: int, method: str) -> list[dict[str, str]]:
    """The ``results.csv`` rows of one environment and method."""
    return [r for r in rows if int(r["env"]) == env and r["method"] == method]


def write_csv(path: Path, rows: list[dict[str, Any]], columns: tuple[str, ...] = COLUMNS
              ) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write(path, buf.getvalue().encode())


#: The heat maps of ``readings.png``: the column of ``readings.csv`` each shows, its p-value
#: column (a star marks p < 0.05 against the random teams), its title and colour-bar label.
PANELS = (("mean", "p_vs_floor", "final team fitness", "normalised team fitness"),
          ("cooperative_joins", "p_cooperation_vs_floor",
           "cooperative joins per lifetime", "joins by 2 or 3 robots"))


def heat_map(path: Path, rows: list[dict[str, Any]]) -> None:
    """Heat maps of each reading (rows) and env x method (columns): the final team fitness
    and, where the sweep recorded it, the cooperative joins per lifetime; a star marks
    p < 0.05 against the random floor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    readings = list(dict.fromkeys(r["reading"] for r in rows))
    cols = sorted({(r["env"], r["method"]) for r in rows})
    panels = [p for p in PANELS if any(not math.isnan(r[p[0]]) for r in rows)]
    # a panel stays wide enough for its two-line title when the sweep has one column
    fig, axes = plt.subplots(1, len(panels), squeeze=False, dpi=110, figsize=(
        len(panels) * max(3.2, 1.6 + 1.1 * len(cols)) + 0.5 * (len(panels) - 1),
        1.2 + 0.32 * len(readings)))
    for ax, (key, p_key, title, label) in zip(axes[0], panels):
        grid = np.full((len(readings), len(cols)), np.nan)
        sig = np.zeros_like(grid, bool)
        for r in rows:
            i, j = readings.index(r["reading"]), cols.index((r["env"], r["method"]))
            grid[i, j] = r[key]
            sig[i, j] = r[p_key] < 0.05
        top = max(0.05, np.nanmax(grid)) if not np.isnan(grid).all() else 1.0
        im = ax.imshow(grid, cmap="viridis", vmin=0, vmax=top, aspect="auto")
        for i in range(len(readings)):
            for j in range(len(cols)):
                if not np.isnan(grid[i, j]):
                    colour = "white" if grid[i, j] < 0.6 * top else "black"
                    ax.text(j, i, f"{grid[i, j]:.2f}{'*' if sig[i, j] else ''}", ha="center",
                            va="center", fontsize=7, color=colour)
        ax.set_xticks(range(len(cols)), [f"env {e}\n{m}" for e, m in cols], fontsize=8)
        ax.set_yticks(range(len(readings)), readings, fontsize=8)
        ax.set_title(f"{title}\n(* p < 0.05 vs random floor)", fontsize=9)
        fig.colorbar(im, ax=ax, fraction=0.04, label=label)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_summary(sweep: str | Path, names: list[str]) -> Path:
    """Write ``readings.csv``, ``gaps.csv`` and ``readings.png`` into the sweep folder;
    returns the path of ``readings.csv``. Every reading's study with results is read and
    checked first as the report reads it (:func:`~conevo.analysis.loading.load_study`: sealed
    runs and controls, ``results.csv`` copying them), so an edited file stops the summary."""
    sweep = Path(sweep)
    for name in names:
        if (sweep / "readings" / name / "results.csv").exists():
            load_study(sweep / "readings" / name)
    rows = summarise(sweep, names)
    write_csv(sweep / "readings.csv", rows)
    write_csv(sweep / "gaps.csv", method_gaps(sweep, names), GAP_COLUMNS)
    if rows:
        heat_map(sweep / "readings.png", rows)
    return sweep / "readings.csv"
