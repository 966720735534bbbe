"""``conevo evolve`` (one run) and ``conevo study`` (a grid of runs)."""

from __future__ import annotations

import argparse
import json

from conevo.cli.options import parse_assignments


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evolve", help="evolve a team for one environment with one method")
    p.add_argument("--method", required=True, choices=("cone2", "neat"))
    p.add_argument("--env", type=int, required=True, help="environment 1-10")
    p.add_argument("--profile", default="quick", help="paper, quick, smoke, or a .toml file")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="the run folder")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a profile key (run key, or task./cone2./neat. key)")
    p.add_argument("--resume", action="store_true", help="continue from the newest checkpoint")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_evolve)

    p = sub.add_parser("study", help="a grid of runs: environments x methods x runs")
    add_study_arguments(p)
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("timing", help="one generation of a run against the engine alone")
    p.add_argument("--method", required=True, choices=("cone2", "neat"))
    p.add_argument("--env", type=int, default=3)
    p.add_argument("--profile", default="paper")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--warm", type=int, default=1, help="untimed generations first (default 1)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_timing)

    p = sub.add_parser("sweep", help="a study per model reading, with floors and ceilings")
    p.add_argument("--readings", default="standard",
                   help="a .toml file, 'standard', or reading names (e.g. literal,plausible)")
    add_study_arguments(p)
    p.set_defaults(func=cmd_sweep, envs=[1, 6])


def int_list(text: str) -> list[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers like 1,2,3, got {text!r}") from None


def name_list(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def add_study_arguments(p: argparse.ArgumentParser, runs_default: int = 20) -> None:
    """Options shared by ``study``, ``sweep`` and ``reproduce``."""
    p.add_argument("--profile", default="quick", help="paper, quick, smoke, or a .toml file")
    p.add_argument("--envs", type=int_list, default=list(range(1, 11)),
                   help="environments, e.g. 1,6,10 (default: all ten)")
    p.add_argument("--methods", type=name_list, default=["cone2", "neat"])
    p.add_argument("--runs", type=int, default=None,
                   help=f"runs per environment and method (default {runs_default}; the quick "
                        "profile: 5)")
    p.add_argument("--seed", type=int, default=0, help="study seed (each run's seed derives)")
    p.add_argument("--out", required=True, help="the study folder")
    p.add_argument("--set", action="append", metavar="KEY=VALUE")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, default=None, help="K local processes")
    group.add_argument("--ray", metavar="local|ADDRESS", default=None,
                       help="run on Ray (pip install 'conevo[ray]')")
    p.add_argument("--resume", action="store_true",
                   help="skip finished runs and resume the others")
    p.add_argument("--quiet", action="store_true")


def default_runs(args: argparse.Namespace, paper_runs: int = 20) -> int:
    if args.runs is not None:
        return args.runs
    return 5 if args.profile == "quick" else paper_runs if args.profile == "paper" else 2


def cmd_study(args: argparse.Namespace) -> int:
    from conevo.experiments.config import apply_overrides, load_profile
    from conevo.experiments.executors import make_executor
    from conevo.experiments.study import Study

    profile = apply_overrides(load_profile(args.profile), parse_assignments(args.set))
    study = Study(profile, args.envs, args.methods, default_runs(args), args.seed, args.out)
    executor = make_executor(args.workers, args.ray)
    with progress_bar(args.quiet, "study") as bar:
        task = bar.add_task("runs", total=len(study.specs))
        rows = study.execute(executor, resume=args.resume,
                             progress=lambda done, total: bar.update(task, completed=done))
    print(f"{len(rows)} runs finished; results in {study.results_path}")
    return 0


def progress_bar(quiet: bool, label: str):
    """A rich progress bar on stderr (a no-op context when ``quiet``)."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TextColumn("ETA"), TimeRemainingColumn(), disable=quiet, transient=False)


def cmd_evolve(args: argparse.Namespace) -> int:
    from conevo.experiments.config import apply_overrides, load_profile, resolve
    from conevo.experiments.run import Run

    profile = apply_overrides(load_profile(args.profile), parse_assignments(args.set))
    cfg = resolve(profile, args.method, args.env, args.seed)
    run = Run(cfg, args.out)
    with progress_bar(args.quiet, f"{args.method} env {args.env}") as bar:
        task = bar.add_task("generations", total=cfg.generations)
        final = run.execute(resume=args.resume,
                            progress=lambda done, total: bar.update(task, completed=done))
    summary = {k: final[k] for k in ("method", "env", "seed", "team_fitness", "team_size",
                                     "evaluations", "robot_steps", "wall_s")}
    print(json.dumps(summary))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from conevo.experiments.config import apply_overrides, load_profile
    from conevo.experiments.executors import make_executor
    from conevo.experiments.sweep import Sweep, load_readings

    profile = apply_overrides(load_profile(args.profile), parse_assignments(args.set))
    sweep = Sweep(profile, load_readings(args.readings), args.envs, args.methods,
                  default_runs(args), args.seed, args.out)
    executor = make_executor(args.workers, args.ray)
    with progress_bar(args.quiet, "sweep") as bar:
        task = bar.add_task("runs", total=sweep.total_runs)
        path = sweep.execute(executor, resume=args.resume,
                             progress=lambda done, total: bar.update(task, completed=done))
    print(f"{sweep.total_runs} runs; summary in {path} and {path.with_suffix('.png')}")
    return 0


def cmd_timing(args: argparse.Namespace) -> int:
    from conevo.experiments.config import apply_overrides, load_profile, resolve
    from conevo.experiments.timing import time_generation

    if args.warm < 0:
        raise ValueError(f"--warm must be >= 0, got {args.warm}")
    profile = apply_overrides(load_profile(args.profile), parse_assignments(args.set))
    result = time_generation(resolve(profile, args.method, args.env, args.seed), args.warm)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{args.method}: {result['team_trials']} team trials of {result['team_size']} "
              f"robots, {result['robot_steps'] / 1e6:.1f} M robot-steps")
        print(f"  engine alone  {result['engine_s']:8.2f} s "
              f"({result['robot_steps_per_s'] / 1e6:.2f} M robot-steps/s)")
        print(f"  generation    {result['generation_s']:8.2f} s "
              f"(overhead {100 * result['overhead']:+.1f} %)")
    return 0
