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
two-sided Welch p of the other reading against the default in fitness and in joins) and
``pairings.csv`` (one row per environment x NEAT reading x CONE-2 reading: NEAT's mean fitness
minus CONE-2's and its two-sided Welch p, the order of the methods under each pairing), and
prints both as Markdown tables.
"""

from __future__ import annotations

import argparse
from itertools import product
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


def readings(sweep: Path) -> dict[str, StudyResults]:
    """The sweep's study of each other reading, by name."""
    return {name: load_study(sweep / "readings" / name)
            for _, _, name in CELLS if name is not None}


def cell_study(study: StudyResults, others: dict[str, StudyResults], name: str | None
               ) -> StudyResults:
    """Where a cell's runs are: the study for a default reading, else the sweep's reading."""
    return study if name is None else others[name]


def rows(study: StudyResults, others: dict[str, StudyResults], envs: list[int]) -> list[dict]:
    """One row per environment x cell (:data:`COLUMNS`)."""
    found = []
    for env in envs:
        floor = study.floors.get(env, {}).get("cooperative_joins_per_team")
        for method, reading, name in CELLS:
            fitness, joins = values(cell_study(study, others, name), env, method)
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


PAIRING_COLUMNS = ("env", "neat_reading", "cone2_reading", "neat_minus_cone2", "p_fitness")


def pairings(study: StudyResults, others: dict[str, StudyResults], envs: list[int]
             ) -> list[dict]:
    """One row per environment x NEAT reading x CONE-2 reading (:data:`PAIRING_COLUMNS`)."""
    found = []
    for env in envs:
        fitness = {reading: values(cell_study(study, others, name), env, method)[0]
                   for method, reading, name in CELLS}
        for neat_reading, cone2_reading in product(*(
                [reading for m, reading, _ in CELLS if m == method] for method in ("neat",
                                                                                  "cone2"))):
            neat, cone2 = fitness[neat_reading], fitness[cone2_reading]
            if neat and cone2:
                found.append({"env": env, "neat_reading": neat_reading,
                              "cone2_reading": cone2_reading,
                              "neat_minus_cone2": mean_sd(neat)[0] - mean_sd(cone2)[0],
                              "p_fitness": welch(neat, cone2).p_value})
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--study", required=True, help="the study of the default readings")
    parser.add_argument("--sweep", required=True, help="the sweep of team-readings.toml")
    parser.add_argument("--envs", default="1,6,10", help="environments (default 1,6,10)")
    parser.add_argument("--out", required=True, help="folder for cells.csv")
    args = parser.parse_args()
    envs = [int(e) for e in args.envs.split(",")]
    study, others = load_study(args.study), readings(Path(args.sweep))
    found = rows(study, others, envs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "cells.csv", found, COLUMNS)
    paired = pairings(study, others, envs)
    write_csv(out / "pairings.csv", paired, PAIRING_COLUMNS)
    print(markdown(found))
    print("\n| env | NEAT reading | CONE-2 reading | NEAT - CONE-2 fitness | p |\n"
          "|---|---|---|---|---|")
    for r in paired:
        print(f"| {r['env']} | {r['neat_reading']} | {r['cone2_reading']} | "
              f"{r['neat_minus_cone2']:+.3f} | {r['p_fitness']:.3f} |")


if __name__ == "__main__":
    main()
