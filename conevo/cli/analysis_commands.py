"""``conevo report`` (a study's verdicts), ``conevo replay`` (a team's animation) and
``conevo reproduce`` (study and report in one resumable command)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from conevo.cli.experiment_commands import add_study_arguments, default_runs, progress_bar
from conevo.cli.options import parse_assignments

if TYPE_CHECKING:
    from conevo.analysis.report import Report

#: Name of the report folder inside a ``reproduce`` study folder.
REPORT_FOLDER = "report"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="figures, tables, statistics and verdicts of a study")
    p.add_argument("study_dir", metavar="STUDY_DIR", help="a folder written by conevo study")
    p.add_argument("--out", required=True, help="folder for report.md and the figures")
    p.set_defaults(func=cmd_report)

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

    p = sub.add_parser("reproduce", help="a study and its report in one resumable command")
    add_study_arguments(p)
    p.set_defaults(func=cmd_reproduce)


def cmd_report(args: argparse.Namespace) -> int:
    from conevo.analysis.report import write_report

    print_verdicts(write_report(args.study_dir, args.out))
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


def cmd_reproduce(args: argparse.Namespace) -> int:
    from conevo.analysis.report import write_report
    from conevo.experiments.config import apply_overrides, load_profile
    from conevo.experiments.executors import make_executor
    from conevo.experiments.study import Study

    profile = apply_overrides(load_profile(args.profile), parse_assignments(args.set))
    study = Study(profile, args.envs, args.methods, default_runs(args), args.seed, args.out)
    executor = make_executor(args.workers, args.ray)
    total = len(study.specs) + 1  # every run, then the report
    with progress_bar(args.quiet, "reproduce") as bar:
        task = bar.add_task("runs", total=total)
        study.execute(executor, resume=args.resume,
                      progress=lambda done, _: bar.update(task, completed=done))
        report = write_report(study.out, study.out / REPORT_FOLDER)
        bar.update(task, completed=total)
    print_verdicts(report)
    return 0


def print_verdicts(report: Report) -> None:
    """One line per claim, and where the report is; on stderr, what it could not judge."""
    for claim in report.claims:
        print(f"{claim.key} {claim.verdict}: {claim.statement}")
    print(f"report: {report.files[0]}")
    for note in report.notes:
        print(f"conevo: warning: {note}", file=sys.stderr)
