"""``conevo report`` and ``conevo ladder``: a study's figures, tables, statistics and verdicts,
and a budget ladder's summary, read from disk."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from conevo.cli.options import add_command, int_list

if TYPE_CHECKING:
    from conevo.analysis.report import Report


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "report", "figures, tables, statistics and verdicts of a study",
                    "Reads a study folder (what conevo study or conevo reproduce wrote: "
                    "study.json, runs/, controls/) and writes report.md with where each "
                    "method beats the random floor and a verdict on each of the paper's claims "
                    "C1-C5, Figure 4, Table IV, the statistics and the curves. A folder of "
                    "docs/results/ that holds only a report is not a study folder.",
                    ["conevo report results/first --out reports/first",
                     "conevo report docs/results/budget/x1 --out /tmp/x1 --s-reading pooled"])
    p.add_argument("study_dir", metavar="STUDY_DIR", help="a folder written by conevo study")
    p.add_argument("--out", required=True, help="folder for report.md and the figures")
    from conevo.analysis.heterogeneity import RULES
    from conevo.analysis.specialization import S_READINGS

    p.add_argument("--s-reading", choices=S_READINGS, default=S_READINGS[0],
                   help="how a robot's specialisation S is read from its lifetimes: the mean "
                        "of per-lifetime S (the paper's), S pooled over lifetimes, or N = "
                        "iterations (docs/analysis.md)")
    p.add_argument("--heterogeneity", choices=RULES, default=RULES[0],
                   help="when a team is heterogeneous (Table IV, C4): two specialisations "
                        "among the labels and a permutation test that clones pass (test), "
                        "or the labels alone (labels)")
    p.set_defaults(func=cmd_report)
    p = add_command(sub, "ladder", "a budget ladder (a study per rung) against its budget",
                    "Reads a folder holding one study folder per rung (the same grid at "
                    "growing budgets) and writes ladder.csv and the figures of fitness, "
                    "cooperation and team size against the budget.",
                    ["conevo ladder docs/results/budget --out /tmp/ladder"])
    p.add_argument("ladder_dir", metavar="LADDER_DIR",
                   help="a folder holding one study folder per rung")
    p.add_argument("--out", help="folder for ladder.csv and the figures (default LADDER_DIR)")
    p.add_argument("--envs", type=int_list,
                   help="these environments only, e.g. 1,6,10 (default: every rung's)")
    p.set_defaults(func=cmd_ladder)


def cmd_report(args: argparse.Namespace) -> int:
    from conevo.analysis.report import write_report
    from conevo.analysis.tables import Labelling

    print_verdicts(write_report(args.study_dir, args.out,
                                Labelling(args.s_reading, args.heterogeneity)))
    return 0


def cmd_ladder(args: argparse.Namespace) -> int:
    from conevo.analysis.budget import write_ladder

    for path in write_ladder(args.ladder_dir, args.out, args.envs):
        print(path)
    return 0


def print_verdicts(report: Report) -> None:
    """Where the methods beat the random floor, one line per claim, and where the report is;
    on stderr, what it could not judge."""
    from conevo.analysis.report import floor_summary

    print(f"above the random floor (p < 0.05): {floor_summary(report.floors)}")
    for claim in report.claims:
        print(f"{claim.key} {claim.verdict}: {claim.statement}")
    print(f"report: {report.files[0]}")
    for note in report.notes:
        print(f"conevo: warning: {note}", file=sys.stderr)
