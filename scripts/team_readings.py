"""Each method's two readings of its team side by side (issue 31, item 2; decisions P9): NEAT's
genome as ten clones or as one robot among copies of the fittest genome so far, CONE-2's robots
credited with their own reward or the team's. The default readings' runs come from a study
(the ladder's rung), the others from a sweep of ``team-readings.toml`` with the same profile and
seed, so run k of every cell starts from the same seed::

    python scripts/team_readings.py --study docs/results/paper-robot/x1 \
        --sweep docs/results/paper-robot/team-readings/x1 --envs 1,6,10 \
        --out docs/results/paper-robot/team-readings/x1

Writes ``cells.csv`` (one row per environment x cell: runs, fitness and cooperative joins per
lifetime as mean and sd, the one-sided Welch p of the joins against the random floor's, and the
two-sided Welch p of the other reading against the default in fitness and in joins) and prints
it as a Markdown table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from conevo.analysis.loading import StudyResults, load_study
from conevo.analysis.readings import write_csv
from conevo.analysis.statistics import mean_sd, p_greater, welch

#: (method, reading, sweep reading or None for the study's own runs).
CELLS = (("neat", "clones", None), ("neat", "champion", "neat_champion"),
         ("cone2", "individual", None), ("cone2", "team", "cone2_team"))
COLUMNS = ("env", "method", "reading", "runs", "fitness_mean", "fitness_sd",
           "cooperative_joins_mean", "cooperative_joins_sd", "p_cooperation_vs_floor",
           "p_fitness_vs_default", "p_cooperation_vs_default")


def values(study: StudyResults, env: int, method: str) -> tuple[list[float], list[float]]:
    """Final team fitness and cooperative joins per lifetime of a cell's finished runs."""
    runs = study.select(env, method)
    return [r.team_fitness for r in runs], [r.cooperation("cooperative_joins") for r in runs]


def rows(study: StudyResults, sweep: Path, envs: list[int]) -> list[dict]:
    """One row per environment x cell (:data:`COLUMNS`)."""
    others = {name: load_study(sweep / "readings" / name)
              for _, _, name in CELLS if name is not None}
    found = []
    for env in envs:
        floor = study.floors.get(env, {}).get("cooperative_joins_per_team")
        for method, reading, name in CELLS:
            fitness, joins = values(study if name is None else others[name], env, method)
            default_fitness, default_joins = values(study, env, method)
            fit_mean, fit_sd, n = mean_sd(fitness)
            coop_mean, coop_sd, _ = mean_sd(joins)
            found.append({
                "env": env, "method": method, "reading": reading, "runs": n,
                "fitness_mean": fit_mean, "fitness_sd": fit_sd,
                "cooperative_joins_mean": coop_mean, "cooperative_joins_sd": coop_sd,
                "p_cooperation_vs_floor": p_greater(joins, floor) if floor else float("nan"),
                "p_fitness_vs_default": (float("nan") if name is None else
                                         welch(fitness, default_fitness).p_value),
                "p_cooperation_vs_default": (float("nan") if name is None else
                                             welch(joins, default_joins).p_value)})
    return found


def markdown(found: list[dict]) -> str:
    """The rows as the Markdown table of the README."""
    def num(v: float, digits: int = 3) -> str:
        return "-" if v != v else (f"{v:.{digits}f}" if v >= 0.001 else "< 0.001")

    lines = ["| env | method | reading | runs | fitness | cooperative joins | p (joins > floor) "
             "| p (fitness vs default) | p (joins vs default) |", "|" + "---|" * 9]
    for r in found:
        lines.append(
            f"| {r['env']} | {r['method']} | {r['reading']} | {r['runs']} | "
            f"{r['fitness_mean']:.3f} ({r['fitness_sd']:.3f}) | "
            f"{r['cooperative_joins_mean']:.2f} ({r['cooperative_joins_sd']:.2f}) | "
            f"{num(r['p_cooperation_vs_floor'])} | {num(r['p_fitness_vs_default'])} | "
            f"{num(r['p_cooperation_vs_default'])} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--study", required=True, help="the study of the default readings")
    parser.add_argument("--sweep", required=True, help="the sweep of team-readings.toml")
    parser.add_argument("--envs", default="1,6,10", help="environments (default 1,6,10)")
    parser.add_argument("--out", required=True, help="folder for cells.csv")
    args = parser.parse_args()
    envs = [int(e) for e in args.envs.split(",")]
    found = rows(load_study(args.study), Path(args.sweep), envs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "cells.csv", found, COLUMNS)
    print(markdown(found))


if __name__ == "__main__":
    main()
