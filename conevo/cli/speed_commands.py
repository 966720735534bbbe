"""``conevo speed engine``, ``speed generation`` and ``speed fixture``: how fast conevo runs.

``speed engine`` times the compiled engine and the NumPy reference on random teams
(robot-steps per second); ``speed generation`` times one generation of a real run against the
engine call alone inside it; ``speed fixture`` one generation of a committed late-generation
population, the work the studies pay for. ``bench`` and ``timing`` are the former names of the
first two, kept as aliases. (``conevo benchmark`` is another thing: how many evaluations NEAT
and ESP need on the classic problems.)
"""

from __future__ import annotations

import argparse
import sys

from conevo.cli.options import (
    add_command,
    add_json_flag,
    add_set_argument,
    add_task_options,
    parse_assignments,
    print_json,
)
from conevo.registry import method_names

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
FIXTURE_HELP = ("one generation of a committed late-generation population, phase by phase")
FIXTURE_ABOUT = ("A committed population (docs/results/engine-fixtures/: a run's config.json "
                 "and one of its checkpoints) runs the generation it would run next, as the "
                 "run would: the time of each phase (ask, engine, tell), the engine's "
                 "robot-steps per second, the share of network evaluations it skipped, and "
                 "the networks' sizes.")
FIXTURE_EXAMPLES = ("conevo speed fixture docs/results/engine-fixtures/x25-env06-neat-gen500",
                    "conevo speed fixture docs/results/engine-fixtures/x5-env06-cone2-gen300 "
                    "--repeats 3 --json")


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "speed", "how fast: the engine, or a generation of a run",
                    "speed engine times the compiled engine and the NumPy reference on random "
                    "teams; speed generation times one generation of a real run against the "
                    "engine call inside it; speed fixture one generation of a committed "
                    "late-generation population, the work the studies pay for. (How many "
                    "evaluations NEAT and ESP need on the classic problems is conevo "
                    "benchmark.)",
                    ["conevo speed engine", "conevo speed generation --method neat"])
    what = p.add_subparsers(dest="what", metavar="WHAT", parser_class=type(p))
    what.required = True
    engine_arguments(add_command(what, "engine", ENGINE_HELP, ENGINE_ABOUT, ENGINE_EXAMPLES))
    generation_arguments(add_command(what, "generation", GENERATION_HELP, GENERATION_ABOUT,
                                     GENERATION_EXAMPLES))
    p = add_command(what, "fixture", FIXTURE_HELP, FIXTURE_ABOUT, FIXTURE_EXAMPLES)
    p.add_argument("fixture", metavar="DIR", help="a fixture folder (config.json and "
                   "population.npz)")
    p.add_argument("--repeats", type=int, default=1, help="generations from the same state; "
                   "the fastest of each phase is reported (default 1)")
    add_json_flag(p)
    p.set_defaults(func=cmd_speed_fixture)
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
    add_task_options(p, "literal", "literal")
    add_json_flag(p)
    p.set_defaults(func=cmd_speed_engine)


def generation_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", required=True, choices=method_names())
    p.add_argument("--env", type=int, default=3, help="environment (default 3)")
    p.add_argument("--profile", default="paper", help="paper (default), quick, first, smoke, "
                   "or a .toml file")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--warm", type=int, default=1, help="untimed generations first (default 1)")
    add_set_argument(p, "run, task, cone2, neat")
    add_json_flag(p)
    p.set_defaults(func=cmd_speed_generation)


def _threads(n: int) -> str:
    return "1 thread" if n == 1 else f"{n} threads"


def cmd_speed_engine(args: argparse.Namespace) -> int:
    from conevo.task.throughput import engine_speed

    result = engine_speed(args.env, args.trials, args.robots, args.iterations, args.repeats,
                          args.model, parse_assignments(args.set),
                          announce=lambda text: print(text, file=sys.stderr))
    if print_json(args, result):
        return 0
    print(f"engine     {result['robot_steps_per_s'] / 1e6:8.2f} M robot-steps/s "
          f"({_threads(result['threads'])}, compile/load {result['compile_s']:.1f} s)")
    print(f"reference  {result['reference_robot_steps_per_s'] / 1e6:8.3f} M robot-steps/s")
    print(f"speed-up   {result['speedup']:8.1f} x")
    print(f"network evaluations skipped: {100 * result['skipped_share']:.1f} %")
    return 0


def cmd_speed_fixture(args: argparse.Namespace) -> int:
    from conevo.experiments.timing import fixture_speed

    result = fixture_speed(args.fixture, args.repeats)
    if print_json(args, result):
        return 0
    print(f"{result['method']} env {result['env']} ({result['model']}), generation "
          f"{result['generation']}: {result['team_trials']} team trials of "
          f"{result['robots']} robots, {result['robot_steps'] / 1e6:.1f} M robot-steps")
    print(f"  ask     {result['ask_s']:8.2f} s")
    print(f"  engine  {result['engine_s']:8.2f} s ({result['robot_steps_per_s'] / 1e6:.2f} M "
          f"robot-steps/s, {_threads(result['threads'])}, {100 * result['skipped_share']:.1f} % "
          "of network evaluations skipped)")
    print(f"  tell    {result['tell_s']:8.2f} s")
    print(f"  networks: {result['units_per_network']:.1f} units, "
          f"{result['weights_per_network']:.1f} weights each")
    return 0


def cmd_speed_generation(args: argparse.Namespace) -> int:
    from conevo.experiments.timing import generation_speed

    result = generation_speed(args.method, args.env, args.profile, args.seed, args.warm,
                              parse_assignments(args.set))
    if print_json(args, result):
        return 0
    print(f"{args.method}: {result['team_trials']} team trials of {result['team_size']} "
          f"robots, {result['robot_steps'] / 1e6:.1f} M robot-steps")
    print(f"  engine alone  {result['engine_s']:8.2f} s "
          f"({result['robot_steps_per_s'] / 1e6:.2f} M robot-steps/s)")
    print(f"  generation    {result['generation_s']:8.2f} s "
          f"(overhead {100 * result['overhead']:+.1f} %)")
    return 0
