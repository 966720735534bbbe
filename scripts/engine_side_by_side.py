"""The compiled engine of two (or more) source trees, measured side by side in one sitting.

Each tree runs in its own process (``PYTHONPATH`` = the tree), on the same batches, in
alternating rounds so that a change of machine load hits every tree alike; the best round of
each is reported. The batches are those of ``conevo bench`` (600 trials of 10 robots, one
lifetime of 3000 iterations, environment 3) for random teams, the same for each evolved team
file given, each under the literal and the plausible reading, and, for each ``--fixture``,
the engine call of the generation a committed late-generation population would run next
(its own trials, reading and scenes)::

    git worktree add /tmp/before <commit>
    python scripts/engine_side_by_side.py --tree before=/tmp/before --tree after=. \\
        --team docs/results/engine-teams/env06-neat-run00.npz:6 --json

With ``--paired N`` the trees instead take turns batch by batch, N times, in long-lived
processes, and the median of the N paired ratios is reported with its quartiles: on a busy
machine whole rounds drift apart, a pair of batches run back to back hardly does.

Only public functions that both trees have are used, so an older tree can be measured too.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

MEASURE = r"""
import json, os, sys, time
import numpy as np
import conevo
from conevo.task import engine
try:
    from conevo.task.random_team import random_team_batch
except ImportError:  # an older tree
    from conevo.task.bench import random_team_batch
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.scenario import draw_scenarios
from conevo.task.trials import Trials

case = json.loads(sys.argv[1])
params = TaskParams.from_model(case["model"], iterations=case["iterations"])
env = get_environment(case["env"])
rng = np.random.default_rng(case["seed"])
if case.get("fixture"):  # a late-generation population: the generation it would run next
    import tempfile
    from pathlib import Path
    from conevo.experiments.checkpoints import load_state
    from conevo.experiments.run import Run, load_config, stream
    folder = Path(case["fixture"])
    cfg = load_config(folder, same_version=False)[0]
    state = load_state(folder / "population.npz")
    run = Run(cfg, Path(tempfile.mkdtemp()))
    strategy = run.method.restore(state["strategy"])
    cands = strategy.ask()
    if hasattr(run.method, "teams"):
        nets, rows = run.method.teams(strategy, cands)
    else:  # an older tree
        nets, rows = cands.nets, run.method.team_rows(cands)
    params, env = cfg.task, run.env
    trials = Trials.build(rows, draw_scenarios(params, env, cfg.max_robots, cfg.lifetimes,
                                               stream(cfg.seed, 1, state["generation"])))
elif case["team"] is None:
    env, nets, trials = random_team_batch(params, case["env"], case["trials"], 10, 1, rng)
else:  # the team file's arrays only: an older tree may not know its task options
    from conevo.networks import load_nets
    with np.load(case["team"], allow_pickle=False) as arrays:
        nets = load_nets({k[4:]: arrays[k] for k in arrays.files if k.startswith("net_")})
        rows = np.asarray(arrays["team"], np.int64)
    rows = np.repeat(rows, 10) if rows.size == 1 else rows
    scen = draw_scenarios(params, env, rows.size, case["trials"], rng)
    trials = Trials(np.tile(rows[None], (case["trials"], 1)), scen.robots[:, None],
                    scen.blocks[:, None], scen.keys[:, None])
engine.warm_up()
first = trials.rows if hasattr(trials, "rows") else trials.team
engine.simulate(params, env, nets, Trials(first[:2], trials.robots[:2], trials.blocks[:2],
                                         trials.keys[:2]))
clock = time.process_time if case["cpu"] else time.perf_counter
for _ in sys.stdin if case["paired"] else [None]:  # paired: one batch per line read
    start = clock()
    out = engine.simulate(params, env, nets, trials)
    wall = clock() - start
    skipped = out.skipped_share() if hasattr(out, "skipped_share") else None
    print(json.dumps({"robot_steps": int(out.robot_steps()), "wall_s": wall,
                      "team_fitness": float(out.team_fitness.mean()),
                      "skipped_share": skipped, "threads": engine.threads(),
                      "package": os.path.abspath(conevo.__file__)}), flush=True)
"""


def _child(tree: str, case: dict, threads: int) -> dict:
    """How a tree's child is started: in the tree, because ``python -c`` puts its working
    folder ahead of ``PYTHONPATH`` (started in another checkout, every tree would import
    that checkout's package)."""
    return {"args": [sys.executable, "-c", MEASURE, json.dumps(case)],
            "cwd": os.path.abspath(tree),
            "env": {**os.environ, "PYTHONPATH": os.path.abspath(tree),
                    "NUMBA_NUM_THREADS": str(threads)}}


def _checked(tree: str, line: str) -> dict:
    """The child's result, once it is sure the child ran the tree's package."""
    result = json.loads(line)
    if not result["package"].startswith(os.path.join(os.path.abspath(tree), "")):
        raise SystemExit(f"{tree}: the child imported {result['package']} instead")
    return result


def measure(tree: str, case: dict, threads: int) -> dict:
    done = subprocess.run(**_child(tree, case, threads), capture_output=True, text=True,
                          check=False)
    if done.returncode != 0:
        raise SystemExit(f"{tree}: {done.stderr.strip().splitlines()[-1]}")
    return _checked(tree, done.stdout.strip().splitlines()[-1])


def measure_paired(trees: dict[str, str], case: dict, threads: int, batches: int
                   ) -> dict[str, list[dict]]:
    """Each tree's batch ``batches`` times in one long-lived process per tree, the trees
    taking turns batch by batch (the order reversed every other turn), so that a change of
    load hits both members of each pair alike."""
    procs = {name: subprocess.Popen(**_child(tree, case, threads), stdin=subprocess.PIPE,
                                    stdout=subprocess.PIPE, text=True)
             for name, tree in trees.items()}
    results: dict[str, list[dict]] = {name: [] for name in trees}
    try:
        for k in range(batches):
            for name in (list(trees) if k % 2 == 0 else list(trees)[::-1]):
                procs[name].stdin.write("\n")
                procs[name].stdin.flush()
                line = procs[name].stdout.readline()
                if not line:
                    raise SystemExit(f"{trees[name]}: the batch process stopped")
                results[name].append(_checked(trees[name], line))
    finally:
        for proc in procs.values():
            proc.stdin.close()
            proc.wait()
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="NAME=PATH")
    parser.add_argument("--team", action="append", default=[], metavar="FILE:ENV")
    parser.add_argument("--fixture", action="append", default=[], metavar="DIR",
                        help="a late-generation population (docs/results/engine-fixtures/): "
                             "the engine call of the generation it would run next, under its "
                             "own reading and settings")
    parser.add_argument("--trials", type=int, default=600)
    parser.add_argument("--iterations", type=int, default=3000)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--models", default="literal,plausible",
                        help="model readings, comma-separated")
    parser.add_argument("--no-random", action="store_true", help="evolved teams only")
    parser.add_argument("--cpu", action="store_true",
                        help="time by CPU seconds (process_time), for a machine that is busy")
    parser.add_argument("--paired", type=int, default=0, metavar="N",
                        help="N batches per tree, taking turns in long-lived processes; "
                             "reports medians and the median of the pairs' ratios")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    trees = dict(t.split("=", 1) for t in args.tree)
    cases = []
    for model in args.models.split(","):
        if not args.no_random:
            cases.append({"name": f"random, {model}", "model": model, "env": 3, "team": None})
        for spec in args.team:
            path, _, env = spec.rpartition(":")
            cases.append({"name": f"{os.path.basename(path)}, {model}", "model": model,
                          "env": int(env), "team": os.path.abspath(path)})
    cases += [{"name": os.path.basename(os.path.normpath(d)), "model": "literal", "env": 1,
               "team": None, "fixture": os.path.abspath(d)} for d in args.fixture]
    rows = []
    for case in cases:
        case.update(trials=args.trials, iterations=args.iterations, seed=0, cpu=args.cpu,
                    paired=args.paired > 0)
        names = list(trees)
        if args.paired:
            runs = measure_paired(trees, case, args.threads, args.paired)
            chosen = {name: sorted(r, key=lambda x: x["wall_s"])[len(r) // 2]
                      for name, r in runs.items()}
            ratios = [a["wall_s"] / b["wall_s"] for a, b in zip(runs[names[0]],
                                                                 runs[names[-1]])]
            quartiles = statistics.quantiles(ratios, n=4)
        else:
            chosen = {}
            for _ in range(args.rounds):
                for name, tree in trees.items():
                    result = measure(tree, case, args.threads)
                    if name not in chosen or result["wall_s"] < chosen[name]["wall_s"]:
                        chosen[name] = result
        row = {"case": case["name"]}
        for name, result in chosen.items():
            row[name] = result["robot_steps"] / result["wall_s"]
            row[f"{name}_skipped_share"] = result["skipped_share"]
            row[f"{name}_team_fitness"] = result["team_fitness"]
        if args.paired:
            row["ratio"] = statistics.median(ratios)
            row["ratio_quartiles"] = [quartiles[0], quartiles[2]]
        else:
            row["ratio"] = row[names[-1]] / row[names[0]]
        rows.append(row)
        if not args.json:
            cells = "  ".join(f"{n} {row[n] / 1e6:6.2f} M/s" for n in names)
            spread = ("  quartiles {:.3f}-{:.3f}".format(*row["ratio_quartiles"])
                      if args.paired else "")
            print(f"{case['name']:40s} {cells}  ratio {row['ratio']:.3f}{spread}", flush=True)
    if args.json:
        print(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
