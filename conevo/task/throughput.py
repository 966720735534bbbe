"""Throughput of the engines in robot-steps per second (``conevo speed engine``)."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from conevo.task import engine, reference
from conevo.task.environments import get_environment
from conevo.task.options import task_params
from conevo.task.params import TaskParams
from conevo.task.random_team import check_random_batch, random_team_batch
from conevo.validation import InputError, check_int_option


def engine_speed(env_id: int = 3, trials: int = 600, robots: int = 10, iterations: int = 3000,
                 repeats: int = 1, model: str = "literal",
                 overrides: Mapping[str, Any] | None = None,
                 announce: Callable[[str], None] | None = None) -> dict[str, Any]:
    """:func:`measure` on random teams under ``model`` with ``overrides`` (the grammar of
    :mod:`conevo.overrides`), every input checked first; ``announce`` is told what is about
    to be timed."""
    get_environment(env_id)
    for name, value in (("trials", trials), ("robots", robots), ("iterations", iterations),
                        ("repeats", repeats)):
        check_int_option(name, value)
    overrides = dict(overrides or {})
    if {"iterations", "task.iterations"} & set(overrides):
        raise InputError("give the iterations as --iterations, not --set")
    params = task_params({**overrides, "iterations": iterations}, model)
    check_random_batch(params, env_id, trials, robots, 1)
    if announce is not None:
        announce(f"timing {trials} trials x {robots} robots x {iterations} iterations ...")
    return measure(params, env_id, trials, robots, repeats=repeats)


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
