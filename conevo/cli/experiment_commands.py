"""The commands that run experiments: ``evolve`` (one run), ``study`` (a grid of runs),
``sweep`` (a study per model reading), ``reproduce`` (a study and its report) and ``replay``
(a run's fittest team, animated).

``--resume --out DIR`` alone continues what DIR holds with the configuration stored there;
the options that are given must agree with it (docs/experiments.md, Crash safety and
``--resume``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from conevo.cli.analysis_commands import print_verdicts
from conevo.cli.options import (
    add_set_argument,
    int_list,
    name_list,
    parse_assignments,
    progress_bar,
)

#: The keys of ``final.json`` that ``conevo evolve`` prints.
SUMMARY = ("method", "env", "seed", "team_fitness", "team_size", "evaluations", "robot_steps",
           "wall_s")
RESUME_HELP = ("continue what --out holds, with its stored configuration (options given "
               "must agree with it)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evolve", help="evolve a team for one environment with one method")
    p.add_argument("--method", choices=("cone2", "neat"), help="needed unless resuming")
    p.add_argument("--env", type=int, help="environment 1-10 (needed unless resuming)")
    p.add_argument("--profile", help="paper, quick (default), smoke, or a .toml file")
    p.add_argument("--seed", type=int, help="the run's seed (default 0)")
    p.add_argument("--out", required=True, help="the run folder")
    add_set_argument(p, "run, task, cone2, neat")
    p.add_argument("--resume", action="store_true", help=RESUME_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_evolve)

    p = sub.add_parser("study", help="a grid of runs: environments x methods x runs")
    add_study_arguments(p, "all ten")
    p.add_argument("--controls-only", action="store_true",
                   help="evaluate the controls of the runs finished so far and start no run "
                        "(to report a study in progress)")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("sweep", help="a study per model reading, with floors and ceilings")
    p.add_argument("--readings", help="a .toml file, 'standard' (default), or reading names "
                   "(e.g. literal,plausible)")
    add_study_arguments(p, "1,6")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("reproduce", help="a study and its report in one resumable command")
    add_study_arguments(p, "all ten")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("replay", help="animate a run's fittest team for one lifetime")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a finished run folder")
    p.add_argument("--gif", default=None, help="the animation (default RUN_DIR/replay.gif)")
    p.add_argument("--seed", type=int, default=None,
                   help="a fresh scene from this seed (default: the run's first evaluation "
                        "lifetime)")
    p.add_argument("--labels", choices=("evaluation", "lifetime"), default="evaluation",
                   help="colour robots by their labels over the run's evaluation (default) "
                        "or over the replayed lifetime")
    p.add_argument("--frames", type=int, default=200, help="frames of the GIF (default 200)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_replay)


def add_study_arguments(p: argparse.ArgumentParser, envs: str) -> None:
    """Options shared by ``study``, ``sweep`` and ``reproduce`` (``envs``: their default)."""
    p.add_argument("--profile", help="paper, quick (default), smoke, or a .toml file")
    p.add_argument("--envs", type=int_list, help=f"environments, e.g. 1,6,10 (default {envs})")
    p.add_argument("--methods", type=name_list, help="default cone2,neat")
    p.add_argument("--runs", type=int, help="runs per environment and method (default: 20 "
                   "for paper, 5 for quick, 2 otherwise)")
    p.add_argument("--seed", type=int, help="study seed, each run's derives (default 0)")
    p.add_argument("--out", required=True, help="the study folder")
    add_set_argument(p, "run, task, cone2, neat")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, default=None, help="K local processes")
    group.add_argument("--ray", metavar="local|ADDRESS", default=None,
                       help="run on Ray (pip install 'conevo[ray]')")
    p.add_argument("--resume", action="store_true", help=RESUME_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def given_grid(args: argparse.Namespace) -> dict[str, Any]:
    """The options of a study, sweep or reproduction as given (None where not)."""
    return {"profile": args.profile, "envs": args.envs, "methods": args.methods,
            "runs": args.runs, "seed": args.seed, "overrides": parse_assignments(args.set)}


def cmd_evolve(args: argparse.Namespace) -> int:
    from conevo.experiments.run import Run, run_config

    cfg = run_config(args.out, args.resume, args.method, args.env, args.profile, args.seed,
                     parse_assignments(args.set))
    with progress_bar(args.quiet, f"{cfg.method} env {cfg.env}", "generations") as progress:
        final = Run(cfg, args.out).execute(resume=args.resume, progress=progress)
    print(json.dumps({k: final[k] for k in SUMMARY}))
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from conevo.experiments.executors import make_executor
    from conevo.experiments.study import Study

    study = Study.from_options(args.out, args.resume, **given_grid(args))
    with progress_bar(args.quiet, "study", "runs") as progress:
        rows = study.execute(make_executor(args.workers, args.ray), resume=args.resume,
                             progress=progress, start_runs=not args.controls_only)
    left = len(study.specs) - len(rows)
    print(f"{len(rows)} runs finished" + (f", {left} not finished" if left else "")
          + f"; results in {study.results_path}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from conevo.experiments.executors import make_executor
    from conevo.experiments.sweep import Sweep

    sweep = Sweep.from_options(args.out, args.resume, args.readings, **given_grid(args))
    with progress_bar(args.quiet, "sweep", "runs") as progress:
        path = sweep.execute(make_executor(args.workers, args.ray), resume=args.resume,
                             progress=progress)
    print(f"{sweep.total_runs} runs; summary in {path} and {path.with_suffix('.png')}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from conevo.experiments.executors import make_executor
    from conevo.experiments.reproduce import reproduce
    from conevo.experiments.study import Study

    study = Study.from_options(args.out, args.resume, **given_grid(args))
    with progress_bar(args.quiet, "reproduce", "runs") as progress:
        report = reproduce(study, make_executor(args.workers, args.ray), resume=args.resume,
                           progress=progress)
    print_verdicts(report)
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from conevo.experiments.replay import replay

    gif = args.gif or str(Path(args.run_dir) / "replay.gif")
    result = replay(args.run_dir, gif, seed=args.seed, labels=args.labels, frames=args.frames)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"env {result['env']} {result['method']}, {result['scene']}: team fitness "
          f"{result['team_fitness']:.3f}, {result['connections']} connections in "
          f"{result['steps']} iterations")
    print(f"labels ({result['label_source']}): {' '.join(result['labels'])}")
    if result["matches_final"] is False:
        print("warning: final.json recorded another fitness for this lifetime (the code "
              "changed since the run?)")
    print(f"animation: {result['gif']}")
    return 0
