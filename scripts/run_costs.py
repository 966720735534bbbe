"""What finished runs cost, from their own ``metrics.csv`` (docs/scaling.md): per run, the wall
time, the seconds per generation over the first and the last ``--window`` generations, and the
robot-steps per second over the last ones, as a Markdown table with the mean of each cell::

    python scripts/run_costs.py docs/results/budget/x25 docs/results/paper-robot/x25 --envs 1,6

Reads study folders (their ``runs/*/final.json``: finished runs only); writes nothing.
"""

from __future__ import annotations

import argparse
import csv
import statistics
from pathlib import Path


def run_cost(folder: Path, window: int) -> dict[str, float]:
    """Wall time and early and late generation costs of the finished run in ``folder``."""
    with open(folder / "metrics.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    wall = [float(r["wall_s"]) for r in rows]
    steps = [float(r["robot_steps"]) for r in rows]
    per_gen = [b - a for a, b in zip([0.0, *wall], wall)]
    late_steps = steps[-1] - steps[-window - 1]
    late_wall = wall[-1] - wall[-window - 1]
    return {"wall_s": wall[-1], "early_s": statistics.mean(per_gen[:window]),
            "late_s": statistics.mean(per_gen[-window:]),
            "late_steps_per_s": late_steps / late_wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("studies", nargs="+", type=Path, help="study folders")
    parser.add_argument("--envs", default=None, help="environments, e.g. 1,6 (default all)")
    parser.add_argument("--window", type=int, default=100, help="generations (default 100)")
    args = parser.parse_args()
    envs = None if args.envs is None else {int(e) for e in args.envs.split(",")}
    print("| study | env | method | runs | wall s per run | s per generation, first / last "
          f"{args.window} | M robot-steps/s, last {args.window} |")
    print("|---|---|---|---|---|---|---|")
    for study in args.studies:
        cells: dict[tuple[int, str], list[dict[str, float]]] = {}
        for final in sorted(study.glob("runs/*/final.json")):
            env, method, _ = final.parent.name.split("-")
            if envs is None or int(env[3:]) in envs:
                cells.setdefault((int(env[3:]), method), []).append(
                    run_cost(final.parent, args.window))
        for (env, method), costs in sorted(cells.items()):
            mean = {k: statistics.mean(c[k] for c in costs) for k in costs[0]}
            print(f"| {study} | {env} | {method} | {len(costs)} | {mean['wall_s']:,.0f} | "
                  f"{mean['early_s']:.2f} / {mean['late_s']:.2f} | "
                  f"{mean['late_steps_per_s'] / 1e6:.2f} |")


if __name__ == "__main__":
    main()
