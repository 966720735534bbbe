"""``conevo benchmark``: the classic benchmarks (XOR, double pole balancing) for NEAT and ESP:
how many evaluations each needs against the published figures (the speed of conevo itself is
``conevo speed``)."""

from __future__ import annotations

import argparse
from typing import Any

from conevo.benchmarks.runner import (
    ALGOS,
    COUNTS,
    DEFAULT_RUNS,
    TASKS,
    RunResult,
    benchmark,
    split_settings,
)
from conevo.cli.options import add_command, add_json_flag, parse_assignments, print_json
from conevo.validation import check_int_option


def register(subparsers: argparse._SubParsersAction) -> None:
    p = add_command(subparsers, "benchmark",
                    "run a classic benchmark and compare with the published figures",
                    "Run NEAT or ESP on XOR or double pole balancing (with velocities: dpv; "
                    "without: dpnv) and compare the evaluations they need with Stanley & "
                    "Miikkulainen (2002).",
                    ["conevo benchmark xor --algo neat",
                     "conevo benchmark dpnv --algo esp --runs 5 --json"])
    p.add_argument("task", choices=sorted(TASKS), help="benchmark")
    p.add_argument("--algo", choices=ALGOS, default="neat", help="algorithm (default: neat)")
    p.add_argument("--runs", type=int, default=None,
                   help="independent runs (default: the publication's: "
                        + ", ".join(f"{k} {v}" for k, v in DEFAULT_RUNS.items()) + ")")
    p.add_argument("--seed", type=int, default=0, help="base seed of the runs (default: 0)")
    add_json_flag(p, "the results as JSON on stdout")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="change the preset: neat.FIELD or esp.FIELD (a field of the "
                        "algorithm's configuration), task.OPTION (all: budget; dpv, dpnv: "
                        "graph_bias, start_angle (code: 0.07 rad, text: 1 degree, or "
                        "radians); dpnv: champion, count), or a bare KEY that one of them "
                        "has; repeatable")
    p.set_defaults(func=cmd_benchmark)


def cmd_benchmark(args: argparse.Namespace) -> int:
    runs = DEFAULT_RUNS[args.task] if args.runs is None else args.runs
    check_int_option("runs", runs)
    check_int_option("seed", args.seed, 0)
    overrides, options = split_settings(args.task, args.algo, parse_assignments(args.set))
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    err = Console(stderr=True)
    columns = ("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn())
    with Progress(*columns, console=err, transient=True) as bar:
        job = bar.add_task(f"{args.task} {args.algo}", total=runs)
        solved = 0

        def advance(result: RunResult) -> None:
            nonlocal solved
            solved += result.solved
            bar.update(job, advance=1, description=f"{args.task} {args.algo}: {solved} solved")

        result = benchmark(args.task, args.algo, runs, args.seed, progress=advance,
                           overrides=overrides, task_options=options)
    if not print_json(args, result):
        Console().print(table(result))
    return 0


def table(result: dict[str, Any]):
    """The measured figures beside the published ones."""
    from rich.table import Table

    published = result.get("published") or {}
    t = Table(title=f"{result['task']} · {result['algo']} · {result['runs']} runs · "
                    f"seed {result['seed']} · budget {result['budget']:,} evaluations")
    changed = {**{f"{result['algo']}.{k}": v for k, v in result.get("overrides", {}).items()},
               **{f"task.{k}": v for k, v in result.get("task_options", {}).items()}}
    if changed:
        t.caption = "preset changed: " + ", ".join(f"{k}={v}" for k, v in changed.items())
    t.add_column("figure")
    t.add_column("measured", justify="right")
    t.add_column(published.get("source", "published"), justify="right")
    rows = [("success rate", "success_rate", "{:.0%}"),
            ("mean evaluations (up to the first solver)", "mean_evaluations", "{:,.0f}"),
            ("mean evaluations (whole generations)", "mean_generation_evaluations",
             "{:,.0f}"),
            ("median evaluations", "median_evaluations", "{:,.0f}"),
            ("sd evaluations", "std_evaluations", "{:,.0f}"),
            ("worst run evaluations", "max_evaluations", "{:,.0f}"),
            ("mean generations", "mean_generations", "{:.1f}"),
            ("winner hidden nodes", "mean_hidden_nodes", "{:.2f}"),
            ("winner enabled connections", "mean_enabled_connections", "{:.2f}")]
    rows += [(k[5:].replace("_", " "), k, "{:.1f}") for k in result
             if k.startswith("mean_") and k not in {r[1] for r in rows}]
    rows.append(("wall time per run (s)", "wall_s_per_run", "{:.3f}"))
    same = result.get("compared") or {}
    for label, key, fmt in rows:
        figure = published.get(key)
        if key.endswith("evaluations") and key.startswith("mean_") and same:
            # the published mean stands beside the measured one of its own count
            figure = same["published"] if key == f"mean_{COUNTS[same['count']]}" else None
        t.add_row(label, *("—" if v is None else fmt.format(v)
                           for v in (result.get(key), figure)))
    return t
