"""``conevo speed engine`` and ``conevo speed generation``: how fast conevo runs.

``speed engine`` times the compiled engine and the NumPy reference on random teams
(robot-steps per second); ``speed generation`` times one generation of a real run against the
engine call alone inside it. ``bench`` and ``timing`` are their former names, kept as
aliases. (``conevo benchmark`` is another thing: how many evaluations NEAT and ESP need on the
classic problems.)
"""

from __future__ import annotations

import argparse
import json
import sys

from conevo.cli.options import add_command, add_set_argument, model_help, parse_assignments

ENGINE_HELP = "engine throughput at paper settings, in robot-steps per second"
ENGINE_ABOUT = ("Random teams in one batch, as a generation of the paper's protocol runs them, "
                "through the compiled engine and through the NumPy reference; the speed-up and "
                "the share of network evaluations the engine skips.")
ENGINE_EXAMPLES = ("conevo speed engine", "conevo speed engine --trials 60 --model cooperative",
                   "NUMBA_NUM_THREADS=1 conevo speed engine --json")
GENERATION_HELP = "one generation of a run against the engine alone"
GENERATION_ABOUT = ("One generation of a real run (after untimed ones), and the engine call "
                    "alone on the very same team trials: what the algorithms cost beside the "
                    "simulation.")
GENERATION_EXAMPLES = ("conevo speed generation --method neat",
                       "conevo speed generation --method cone2 --set "
                       "cone2.initial_populations=10 --json")


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "speed", "how fast: the engine, or a generation of a run",
                    "speed engine times the compiled engine and the NumPy reference on random "
                    "teams; speed generation times one generation of a real run against the "
                    "engine call inside it. (How many evaluations NEAT and ESP need on the "
                    "classic problems is conevo benchmark.)",
                    ["conevo speed engine", "conevo speed generation --method neat"])
    what = p.add_subparsers(dest="what", metavar="WHAT", parser_class=type(p))
    what.required = True
    engine_arguments(add_command(what, "engine", ENGINE_HELP, ENGINE_ABOUT, ENGINE_EXAMPLES))
    generation_arguments(add_command(what, "generation", GENERATION_HELP, GENERATION_ABOUT,
                                     GENERATION_EXAMPLES))
    # the former names still work, unlisted
    engine_arguments(add_command(sub, "bench", ENGINE_HELP, ENGINE_ABOUT, ENGINE_EXAMPLES,
                                 listed=False))
    generation_arguments(add_command(sub, "timing", GENERATION_HELP, GENERATION_ABOUT,
                                     GENERATION_EXAMPLES, listed=False))


def engine_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trials", type=int, default=600, help="team trials (default 600)")
    p.add_argument("--robots", type=int, default=10, help="robots per team (default 10)")
    p.add_argument("--iterations", type=int, default=3000,
                   help="iterations per lifetime (default 3000)")
    p.add_argument("--env", type=int, default=3, help="environment (default 3)")
    p.add_argument("--repeats", type=int, default=1, help="engine runs; the best is reported")
    p.add_argument("--model", default="literal", help=model_help("literal"))
    add_set_argument(p, "task")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_speed_engine)


def generation_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", required=True, choices=("cone2", "neat"))
    p.add_argument("--env", type=int, default=3, help="environment (default 3)")
    p.add_argument("--profile", default="paper", help="paper (default), quick, first, smoke, "
                   "or a .toml file")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--warm", type=int, default=1, help="untimed generations first (default 1)")
    add_set_argument(p, "run, task, cone2, neat")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_speed_generation)


def cmd_speed_engine(args: argparse.Namespace) -> int:
    from conevo.task.throughput import engine_speed

    result = engine_speed(args.env, args.trials, args.robots, args.iterations, args.repeats,
                          args.model, parse_assignments(args.set),
                          announce=lambda text: print(text, file=sys.stderr))
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"engine     {result['robot_steps_per_s'] / 1e6:8.2f} M robot-steps/s "
          f"({result['threads']} threads, compile/load {result['compile_s']:.1f} s)")
    print(f"reference  {result['reference_robot_steps_per_s'] / 1e6:8.3f} M robot-steps/s")
    print(f"speed-up   {result['speedup']:8.1f} x")
    print(f"network evaluations skipped: {100 * result['skipped_share']:.1f} %")
    return 0


def cmd_speed_generation(args: argparse.Namespace) -> int:
    from conevo.experiments.timing import generation_speed

    result = generation_speed(args.method, args.env, args.profile, args.seed, args.warm,
                              parse_assignments(args.set))
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{args.method}: {result['team_trials']} team trials of {result['team_size']} "
          f"robots, {result['robot_steps'] / 1e6:.1f} M robot-steps")
    print(f"  engine alone  {result['engine_s']:8.2f} s "
          f"({result['robot_steps_per_s'] / 1e6:.2f} M robot-steps/s)")
    print(f"  generation    {result['generation_s']:8.2f} s "
          f"(overhead {100 * result['overhead']:+.1f} %)")
    return 0
