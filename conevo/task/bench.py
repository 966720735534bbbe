"""Throughput of the engines, measured the way ``conevo bench`` reports it."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from conevo.task import engine, reference
from conevo.task.environments import get_environment
from conevo.task.params import TaskParams
from conevo.task.scenario import check_placeable, draw_scenarios
from conevo.task.sizes import batch_bytes, check_fits, dense_bytes
from conevo.task.trials import Trials


def check_random_batch(params: TaskParams, env_id: int, trials: int, robots: int,
                       lifetimes: int) -> None:
    """Raise ``ValueError`` when the robots of :func:`random_team_batch` cannot be placed or
    its arrays cannot fit in memory (checked before anything is drawn)."""
    env = get_environment(env_id)
    check_placeable(params, env, robots)
    check_fits(batch_bytes(env, trials, lifetimes, robots)
               + dense_bytes(params.network_layout(), trials * robots),
               f"{trials:,} team trials x {robots:,} robots x {lifetimes:,} lifetimes")


def random_team_batch(params: TaskParams, env_id: int, trials: int, robots: int,
                      lifetimes: int, rng: np.random.Generator):
    """Random CONE-2 controllers (weights U(-1, 1)), one per robot, on common scenes."""
    env = get_environment(env_id)
    layout = params.network_layout()
    check_random_batch(params, env_id, trials, robots, lifetimes)
    nets = layout.assemble(rng.uniform(-1, 1, (trials * robots, layout.n_hidden,
                                               layout.neuron_genes)))
    scen = draw_scenarios(params, env, robots, lifetimes, rng)
    return env, nets, Trials.build(np.arange(trials * robots).reshape(trials, robots), scen)


def measure(params: TaskParams, env_id: int = 3, trials: int = 600, robots: int = 10,
            reference_iterations: int = 50, seed: int = 0, repeats: int = 1) -> dict[str, Any]:
    """Robot-steps per second of the engine and of the NumPy reference on the same trials.

    The engine runs full lifetimes of ``params.iterations``; the reference, being slow, runs
    the first ``reference_iterations`` of the same trials. The engine's robot-steps include
    those it did not have to compute one by one (a world that stands still ends its lifetime
    at once, which long lifetimes without motor noise reach more often), so its figure is
    the throughput of whole lifetimes. ``skipped_share`` is the share of robot-steps whose
    network evaluation was skipped. The best of ``repeats`` engine runs is reported.
    """
    compile_s = engine.warm_up()
    env, nets, batch = random_team_batch(params, env_id, trials, robots, 1,
                                         np.random.default_rng(seed))
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        out = engine.simulate(params, env, nets, batch)
        best = min(best, time.perf_counter() - start)
    steps = out.robot_steps()
    short = params.replace(iterations=min(reference_iterations, params.iterations))
    start = time.perf_counter()
    ref = reference.simulate(short, env, nets, batch)
    ref_s = time.perf_counter() - start
    fast = steps / best
    slow = ref.robot_steps() / ref_s
    return {
        "robot_steps_per_s": fast,
        "reference_robot_steps_per_s": slow,
        "speedup": fast / slow,
        "threads": engine.threads(),
        "compile_s": compile_s,
        "engine_wall_s": best,
        "trials": trials,
        "robots": robots,
        "iterations": params.iterations,
        "reference_iterations": short.iterations,
        "robot_steps": steps,
        "skipped_share": out.skipped_share(),
        "environment": env_id,
        "model": params.model,
    }
