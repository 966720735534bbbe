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
    PROFILE_HELP,
    add_command,
    add_json_flag,
    add_set_argument,
    as_set_value,
    int_list,
    name_list,
    parse_assignments,
    print_json,
    progress_bar,
)
from conevo.registry import method_names, method_spec

#: The keys of ``final.json`` that ``conevo evolve`` prints.
SUMMARY = ("method", "env", "seed", "team_fitness", "team_size", "evaluations", "robot_steps",
           "wall_s")
RESUME_HELP = ("continue what --out holds, with its stored configuration (options given "
               "must agree with it)")


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "evolve", "evolve a team for one environment with one method",
                    "One run of CONE-2 or NEAT under a profile. It writes a checkpoint every "
                    "few generations; --resume --out DIR continues it after a crash, bit for "
                    "bit. Prints a summary of the fittest team (--json: as JSON).",
                    ["conevo evolve --method neat --env 1 --profile first --out runs/neat-1",
                     "conevo evolve --method cone2 --env 6 --set task.model=literal "
                     "--out runs/literal-6",
                     "conevo evolve --resume --out runs/neat-1"])
    p.add_argument("--method", choices=method_names(), help="needed unless resuming")
    p.add_argument("--env", type=int, help="environment 1-10 (needed unless resuming)")
    p.add_argument("--profile", help=PROFILE_HELP)
    p.add_argument("--seed", type=int, help="the run's seed (default 0)")
    p.add_argument("--out", required=True, help="the run folder")
    add_set_argument(p, "run, task, cone2, neat")
    p.add_argument("--resume", action="store_true", help=RESUME_HELP)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_json_flag(p, "the summary as JSON")
    p.set_defaults(func=cmd_evolve)

    p = add_command(sub, "study", "a grid of runs: environments x methods x runs",
                    "Every run of the grid, then the controls a report compares with (the "
                    "random floor, the scripted ceiling, the homogeneous control). Resumable; "
                    "--workers K or --ray spread the runs, with the same results.",
                    ["conevo study --profile quick --envs 1,6 --runs 3 --workers 2 "
                     "--out studies/q",
                     "conevo study --resume --out studies/q"])
    add_study_arguments(p, "all ten")
    p.add_argument("--controls-only", action="store_true",
                   help="evaluate the controls of the runs finished so far and start no run "
                        "(to report a study in progress)")
    p.set_defaults(func=cmd_study)

    p = add_command(sub, "sweep", "a study per model reading, with floors and ceilings",
                    "One study per reading (a set of task options: the paper's silences read "
                    "one way or another), all with the same seeds, and a summary of every "
                    "reading against its random floor (readings.csv, readings.png).",
                    ["conevo sweep --readings literal,plausible,cooperative --profile first "
                     "--out sweeps/presets",
                     "conevo sweep --readings my-readings.toml --envs 1,6 --out sweeps/mine"])
    p.add_argument("--readings", help="a .toml file, 'standard' (default), or reading names "
                   "(e.g. literal,plausible)")
    add_study_arguments(p, "1,6")
    p.set_defaults(func=cmd_sweep)

    p = add_command(sub, "reproduce", "a study and its report in one resumable command",
                    "The study (conevo study), then its report (conevo report) in "
                    "OUT/report/: where each method beats the random floor, the verdict on "
                    "each of the paper's claims C1-C5, Figure 4, Table IV, the statistics.",
                    ["conevo reproduce --profile first --envs 1,6 --out results/first",
                     "conevo reproduce --profile quick --workers 2 --out results/quick",
                     "conevo reproduce --resume --out results/quick"])
    add_study_arguments(p, "all ten")
    p.set_defaults(func=cmd_reproduce)

    p = add_command(sub, "replay", "animate a run's fittest team for one lifetime",
                    "A GIF of the fittest team of a finished run: robots coloured by their "
                    "specialisation, blocks by type, the zone in green. Written to --gif, or "
                    "to replay-RUN.gif in the current folder (never into the run folder).",
                    ["conevo replay results/first/runs/env06-neat-run00",
                     "conevo replay RUN_DIR --gif env6.gif --seed 3 --frames 300"])
    p.add_argument("run_dir", metavar="RUN_DIR", help="a finished run folder")
    p.add_argument("--gif", default=None,
                   help="the animation (default: replay-RUN.gif in the current folder)")
    p.add_argument("--seed", type=int, default=None,
                   help="a fresh scene from this seed (default: the run's first evaluation "
                        "lifetime)")
    p.add_argument("--labels", choices=("evaluation", "lifetime"), default="evaluation",
                   help="colour robots by their labels over the run's evaluation (default) "
                        "or over the replayed lifetime")
    p.add_argument("--frames", type=int, default=200, help="frames of the GIF (default 200)")
    add_json_flag(p)
    p.set_defaults(func=cmd_replay)

    p = add_command(sub, "options", "list every --set key with its value under a profile",
                    "The keys of the four sections the experiment commands take (run, task, "
                    "cone2, neat), at their values under --profile (default quick): the "
                    "profile's own, else the package default; the task's under the profile's "
                    "model reading. simulate and speed engine take the task keys; benchmark "
                    "has its own (conevo benchmark --help).",
                    ["conevo options", "conevo options --profile first",
                     "conevo options --json"])
    p.add_argument("--profile", default="quick", help=PROFILE_HELP)
    add_json_flag(p)
    p.set_defaults(func=cmd_options)


def add_study_arguments(p: argparse.ArgumentParser, envs: str) -> None:
    """Options shared by ``study``, ``sweep`` and ``reproduce`` (``envs``: their default)."""
    p.add_argument("--profile", help=PROFILE_HELP)
    p.add_argument("--envs", type=int_list, help=f"environments, e.g. 1,6,10 (default {envs})")
    p.add_argument("--methods", type=name_list, help="default cone2,neat")
    p.add_argument("--runs", type=int, help="runs per environment and method (default: 20 "
                   "for paper, 5 for quick, 4 for first, 2 otherwise)")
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
    if args.json:
        print(json.dumps({k: final[k] for k in SUMMARY}))
        return 0
    print(f"{method_spec(cfg.method).label}, environment {cfg.env}, seed {cfg.seed}: team fitness "
          f"{final['team_fitness']:.3f} with {final['team_size']} robots, after "
          f"{final['evaluations']:,} team trials ({final['robot_steps']:.3g} robot-steps, "
          f"{final['wall_s']:.1f} s)")
    print(f"run folder: {args.out} (fittest_team.npz: conevo simulate --controller, "
          "or conevo replay)")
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


def cmd_options(args: argparse.Namespace) -> int:
    from conevo.experiments.config import profile_values
    from conevo.task.params import CHOICES, model_names

    values = profile_values(args.profile)
    if print_json(args, values):
        return 0
    choices = {**{f"task.{k}": ", ".join(v) for k, v in CHOICES.items()},
               "task.model": model_names()}
    print(f"--set keys of the experiment commands, at their values under profile "
          f"{args.profile} (reading {values['task']['model']}):")
    for section, keys in values.items():
        for key, value in keys.items():
            name = f"{section}.{key}"
            also = f"   ({choices[name]})" if name in choices else ""
            print(f"  {name}={as_set_value(value)}{also}")
    return 0



def cmd_replay(args: argparse.Namespace) -> int:
    from conevo.experiments.replay import replay

    gif = args.gif or f"replay-{Path(args.run_dir).resolve().name}.gif"
    result = replay(args.run_dir, gif, seed=args.seed, labels=args.labels, frames=args.frames)
    if print_json(args, result):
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
