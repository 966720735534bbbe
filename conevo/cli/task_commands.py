"""``conevo envs`` and ``conevo simulate``: the task on its own."""

from __future__ import annotations

import argparse

from conevo.cli.options import (
    add_command,
    add_json_flag,
    add_task_options,
    parse_assignments,
    print_json,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "envs", "list the ten environments of Table I",
                    "Each environment's construction schema, its blocks of each type, its "
                    "largest reward R_max, and its solo ceiling: the fitness a team reaches "
                    "with 1-robot joins alone (above it, a team has cooperated).",
                    ["conevo envs", "conevo envs --json"])
    add_json_flag(p)
    p.set_defaults(func=cmd_envs)

    p = add_command(sub, "simulate", "run a team in an environment and report its fitness",
                    "The team is a named one (scripted: the privileged scripted team that "
                    "shows an environment can be solved; scripted-solo: the same, never two "
                    "robots on one block; random: random controllers) or the fittest team of "
                    "a run (its fittest_team.npz, under the options it was evolved with). "
                    "--gif animates the first lifetime.",
                    ["conevo simulate --env 6 --controller scripted",
                     "conevo simulate --env 3 --controller random --model plausible --lifetimes 5",
                     "conevo simulate --env 1 --controller RUN/fittest_team.npz --gif team.gif"])
    p.add_argument("--env", type=int, required=True, help="environment 1-10")
    p.add_argument("--controller", required=True,
                   help="scripted, scripted-solo (never two robots on a block), random, "
                   "or the path of a team file (fittest_team.npz)")
    p.add_argument("--robots", type=int, default=10, help="team size (default 10)")
    p.add_argument("--lifetimes", "--epochs", dest="lifetimes", type=int, default=1,
                   help="lifetimes to run (default 1; --epochs, the paper's word, is the same)")
    p.add_argument("--seed", type=int, default=0, help="seed of the scenes (default 0)")
    add_task_options(p, None, "literal, or the team file's own options")
    add_json_flag(p)
    p.add_argument("--gif", metavar="FILE", help="write an animation of the first lifetime")
    p.set_defaults(func=cmd_simulate)


def cmd_envs(args: argparse.Namespace) -> int:
    from conevo.task.environments import ENVIRONMENTS
    from conevo.task.rules import solo_ceiling

    rows = [{**e.to_json(), "solo_ceiling": solo_ceiling(e)} for e in ENVIRONMENTS.values()]
    if print_json(args, rows):
        return 0
    print(f"{'env':>3}  {'schema':<10}  {'A':>2} {'B':>2} {'C':>2}  {'R_max':>5}  "
          "solo ceiling (1-robot joins only)")
    for r in rows:
        b = r["blocks"]
        print(f"{r['id']:>3}  {r['schema']:<10}  {b['A']:>2} {b['B']:>2} {b['C']:>2}  "
              f"{r['r_max']:>5.0f}  {r['solo_ceiling']:.3f}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from conevo.experiments.simulate import simulate

    result = simulate(args.env, args.controller, args.robots, args.lifetimes, args.seed,
                      args.model, parse_assignments(args.set), args.gif)
    if print_json(args, result):
        return 0
    per = ", ".join(f"{v:.3f}" for v in result["team_fitness_per_lifetime"])
    print(f"env {result['env']}  {args.controller}  {args.robots} robots  team fitness "
          f"{result['team_fitness']:.3f}  (per lifetime: {per})")
    print(f"connections per lifetime: {result['connections']} (cooperative: "
          f"{result['cooperative_joins']}), iterations: {result['steps']}")
    if args.gif:
        print(f"animation: {args.gif}")
    return 0
