"""``conevo envs``, ``conevo simulate`` and ``conevo bench``: the task on its own."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from conevo.cli.options import parse_assignments


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("envs", help="list the ten environments of Table I")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_envs)

    p = sub.add_parser("simulate", help="run a team in an environment and report its fitness")
    p.add_argument("--env", type=int, required=True, help="environment 1-10")
    p.add_argument("--controller", required=True,
                   help="scripted, scripted-solo (never two robots on a block), random, "
                   "or the path of a team file (fittest_team.npz)")
    p.add_argument("--robots", type=int, default=10, help="team size (default 10)")
    p.add_argument("--epochs", type=int, default=1, help="lifetimes to run (default 1)")
    p.add_argument("--seed", type=int, default=0, help="seed of the scenes (default 0)")
    p.add_argument("--model", default=None, help="model reading (default: literal, or the "
                   "team file's own options)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a task option (repeatable)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--gif", metavar="FILE", help="write an animation of the first lifetime")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("bench", help="engine throughput at paper settings")
    p.add_argument("--trials", type=int, default=600)
    p.add_argument("--robots", type=int, default=10)
    p.add_argument("--iterations", type=int, default=3000)
    p.add_argument("--env", type=int, default=3)
    p.add_argument("--repeats", type=int, default=1, help="engine runs; the best is reported")
    p.add_argument("--model", default="literal")
    p.add_argument("--set", action="append", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench)


def _positive(name: str, value: int) -> int:
    if value < 1:
        raise ValueError(f"--{name} must be >= 1, got {value}")
    return value


def cmd_envs(args: argparse.Namespace) -> int:
    from conevo.task.environments import ENVIRONMENTS
    from conevo.task.rules import solo_ceiling

    rows = [{**e.to_json(), "solo_ceiling": solo_ceiling(e)} for e in ENVIRONMENTS.values()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'env':>3}  {'schema':<10}  {'A':>2} {'B':>2} {'C':>2}  {'R_max':>5}  "
          "solo ceiling (1-robot joins only)")
    for r in rows:
        b = r["blocks"]
        print(f"{r['id']:>3}  {r['schema']:<10}  {b['A']:>2} {b['B']:>2} {b['C']:>2}  "
              f"{r['r_max']:>5.0f}  {r['solo_ceiling']:.3f}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from conevo.task import engine, reference
    from conevo.task.animation import Recorder, check_gif_path, render_gif
    from conevo.task.environments import get_environment
    from conevo.task.params import TaskParams
    from conevo.task.scenario import check_placeable, draw_scenarios
    from conevo.task.scripted import run_scripted
    from conevo.task.sizes import batch_bytes, check_fits, recording_bytes
    from conevo.task.trials import Trials

    env = get_environment(args.env)
    robots = _positive("robots", args.robots)
    epochs = _positive("epochs", args.epochs)
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    if args.gif:
        check_gif_path(args.gif)
    overrides = parse_assignments(args.set)
    rng = np.random.default_rng(args.seed)
    nets = team = None
    scripted = args.controller in ("scripted", "scripted-solo")
    if scripted or args.controller == "random":
        params = TaskParams.from_model(args.model or "literal", **overrides)
    else:
        from conevo.experiments.teamfile import load_team

        saved = load_team(Path(args.controller))
        params = (TaskParams.from_model(args.model, **overrides) if args.model
                  else saved.params.replace(**overrides))
        nets, team = saved.nets, saved.rows_for(robots)
    check_placeable(params, env, robots)
    check_fits(batch_bytes(env, 1, epochs, robots)
               + (recording_bytes(env, params.iterations, robots) if args.gif else 0),
               f"--epochs {epochs:,} with --robots {robots:,}")
    scen = draw_scenarios(params, env, robots, epochs, rng)
    recorder = Recorder() if args.gif else None
    if scripted:
        trials = Trials.build(np.zeros((1, robots), np.int64), scen)
        out = run_scripted(params, env, trials, np.random.default_rng(args.seed + 1), recorder,
                           cooperate=args.controller == "scripted")
    else:
        if args.controller == "random":
            layout = params.network_layout()
            nets = layout.assemble(rng.uniform(-1, 1, (robots, layout.n_hidden,
                                                       layout.neuron_genes)))
            team = np.arange(robots)
        trials = Trials.build(team[None, :], scen)
        out = engine.simulate(params, env, nets, trials)
        if recorder is not None:
            first = Trials.build(team[None, :], type(scen)(scen.robots[:1], scen.blocks[:1],
                                                           scen.keys[:1]))
            reference.simulate(params, env, nets, first, recorder=recorder)
    result = {
        "env": env.id,
        "controller": args.controller,
        "robots": robots,
        "epochs": epochs,
        "seed": args.seed,
        "model": params.model,
        "team_fitness": float(out.team_fitness.mean()),
        "team_fitness_per_epoch": out.team_fitness[0].tolist(),
        "robot_fitness": out.reward[0].mean(axis=0).tolist(),
        "robot_fitness_decayed": out.fitness[0].mean(axis=0).tolist(),
        "grips": {t: out.grips[0, :, :, k].sum(axis=0).tolist() for k, t in enumerate("ABC")},
        "connections": out.connections[0].tolist(),
        "cooperative_joins": out.cooperative_joins()[0].tolist(),
        "joins_by_robots_required": out.joins_by_robots_required()[0].tolist(),
        "co_hold_steps": out.co_hold_steps[0].tolist(),
        "cooperative_fitness": out.cooperative_reward[0].tolist(),
        "robot_cooperative_joins": out.robot_cooperative_joins[0].sum(axis=0).tolist(),
        "steps": out.steps[0].tolist(),
    }
    if args.gif:
        render_gif(recorder, args.gif, title=f"env {env.id}, {args.controller}")
        result["gif"] = args.gif
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        per = ", ".join(f"{v:.3f}" for v in result["team_fitness_per_epoch"])
        print(f"env {env.id}  {args.controller}  {robots} robots  team fitness "
              f"{result['team_fitness']:.3f}  (per lifetime: {per})")
        print(f"connections per lifetime: {result['connections']} (cooperative: "
              f"{result['cooperative_joins']}), iterations: {result['steps']}")
        if args.gif:
            print(f"animation: {args.gif}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from conevo.task.bench import check_random_batch, measure
    from conevo.task.environments import get_environment
    from conevo.task.params import TaskParams

    get_environment(args.env)
    for name in ("trials", "robots", "iterations", "repeats"):
        _positive(name, getattr(args, name))
    params = TaskParams.from_model(args.model, iterations=args.iterations,
                                   **parse_assignments(args.set))
    check_random_batch(params, args.env, args.trials, args.robots, 1)
    print(f"benchmarking {args.trials} trials x {args.robots} robots x {args.iterations} "
          "iterations ...", file=sys.stderr)
    result = measure(params, args.env, args.trials, args.robots, repeats=args.repeats)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"engine     {result['robot_steps_per_s'] / 1e6:8.2f} M robot-steps/s "
              f"({result['threads']} threads, compile/load {result['compile_s']:.1f} s)")
        print(f"reference  {result['reference_robot_steps_per_s'] / 1e6:8.3f} M robot-steps/s")
        print(f"speed-up   {result['speedup']:8.1f} x")
        print(f"network evaluations skipped: {100 * result['skipped_share']:.1f} %")
    return 0
