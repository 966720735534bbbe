"""``conevo report`` and ``conevo ladder``: a study's figures, tables, statistics and verdicts,
and a budget ladder's summary, read from disk."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from conevo.analysis.report import Report


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="figures, tables, statistics and verdicts of a study")
    p.add_argument("study_dir", metavar="STUDY_DIR", help="a folder written by conevo study")
    p.add_argument("--out", required=True, help="folder for report.md and the figures")
    p.set_defaults(func=cmd_report)
    p = sub.add_parser("ladder", help="a budget ladder (a study per rung) against its budget")
    p.add_argument("ladder_dir", metavar="LADDER_DIR",
                   help="a folder holding one study folder per rung")
    p.add_argument("--out", help="folder for ladder.csv and the figures (default LADDER_DIR)")
    p.set_defaults(func=cmd_ladder)


def cmd_report(args: argparse.Namespace) -> int:
    from conevo.analysis.report import write_report

    print_verdicts(write_report(args.study_dir, args.out))
    return 0


def cmd_ladder(args: argparse.Namespace) -> int:
    from conevo.analysis.budget import write_ladder

    for path in write_ladder(args.ladder_dir, args.out):
        print(path)
    return 0


def print_verdicts(report: Report) -> None:
    """One line per claim, and where the report is; on stderr, what it could not judge."""
    for claim in report.claims:
        print(f"{claim.key} {claim.verdict}: {claim.statement}")
    print(f"report: {report.files[0]}")
    for note in report.notes:
        print(f"conevo: warning: {note}", file=sys.stderr)
