"""One team for a few lifetimes, and what it did (``conevo simulate``).

The team is the scripted one (``scripted``; ``scripted-solo`` never puts two robots on a
block), random controllers (``random``, :mod:`conevo.task.random_team`), or given networks
and the row each robot runs (a team file's). The engine runs every lifetime; for an
animation the first lifetime runs again in the NumPy reference, recorded step by step (the two
agree bit for bit, ``tests/task/test_equivalence.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from conevo.networks import DenseNets, GraphNets
from conevo.task import engine, reference
from conevo.task.animation import Recorder, check_gif_path, render_gif
from conevo.task.environments import get_environment
from conevo.task.outcome import Outcome
from conevo.task.params import TaskParams
from conevo.task.random_team import random_nets
from conevo.task.scenario import Scenarios, check_placeable, draw_scenarios
from conevo.task.scripted import run_scripted
from conevo.task.sizes import batch_bytes, check_fits, recording_bytes
from conevo.task.trials import Trials
from conevo.validation import InputError, check_int_option

#: The controllers named rather than loaded.
NAMED_CONTROLLERS = ("scripted", "scripted-solo", "random")


def simulate_team(params: TaskParams, env_id: int, controller: str, robots: int = 10,
                  lifetimes: int = 1, seed: int = 0,
                  team: tuple[DenseNets | GraphNets, np.ndarray] | None = None,
                  gif: str | Path | None = None) -> dict[str, Any]:
    """``robots`` robots of ``controller`` for ``lifetimes`` lifetimes drawn from ``seed``, as
    JSON values; ``team`` gives the networks and rows of a controller that is not named."""
    env = get_environment(env_id)
    check_int_option("robots", robots)
    check_int_option("lifetimes", lifetimes)
    check_int_option("seed", seed, 0)
    if (team is None) != (controller in NAMED_CONTROLLERS):
        raise InputError(f"controller {controller!r}: give networks for it, or one of "
                         f"{', '.join(NAMED_CONTROLLERS)}")
    if gif:
        check_gif_path(gif)
    check_placeable(params, env, robots)
    check_fits(batch_bytes(env, 1, lifetimes, robots)
               + (recording_bytes(env, params.iterations, robots) if gif else 0),
               f"--lifetimes {lifetimes:,} with --robots {robots:,}")
    rng = np.random.default_rng(seed)
    scen = draw_scenarios(params, env, robots, lifetimes, rng)
    recorder = Recorder() if gif else None
    if controller.startswith("scripted"):
        trials = Trials.build(np.zeros((1, robots), np.int64), scen)
        out = run_scripted(params, env, trials, np.random.default_rng(seed + 1), recorder,
                           cooperate=controller == "scripted")
    else:
        nets, rows = team or (random_nets(params.network_layout(), robots, rng),
                              np.arange(robots))
        out = engine.simulate(params, env, nets, Trials.build(rows[None, :], scen))
        if recorder is not None:
            first = Scenarios(scen.robots[:1], scen.blocks[:1], scen.keys[:1])
            reference.simulate(params, env, nets, Trials.build(rows[None, :], first),
                               recorder=recorder)
    result = {"env": env.id, "controller": controller, "robots": robots, "lifetimes": lifetimes,
              "seed": seed, "model": params.model, "task_options": params.to_dict(),
              **lifetime_summary(out)}
    if recorder is not None:
        render_gif(recorder, gif, title=f"env {env.id}, {controller}")
        result["gif"] = str(gif)
    return result


def lifetime_summary(out: Outcome) -> dict[str, Any]:
    """What the one team trial of ``out`` did, per robot and per lifetime."""
    return {
        "team_fitness": float(out.team_fitness.mean()),
        "team_fitness_per_lifetime": out.team_fitness[0].tolist(),
        "robot_fitness": out.reward[0].mean(axis=0).tolist(),
        "robot_fitness_decayed": out.fitness[0].mean(axis=0).tolist(),
        "grips": {t: out.grips[0, :, :, k].sum(axis=0).tolist() for k, t in enumerate("ABC")},
        "connections": out.connections[0].tolist(),
        "cooperative_joins": out.cooperative_joins()[0].tolist(),
        "joins_by_robots_required": out.joins_by_robots_required()[0].tolist(),
        "co_hold_steps": out.co_hold_steps[0].tolist(),
        "cooperative_fitness": out.cooperative_fitness[0].tolist(),
        "robot_cooperative_joins": out.robot_cooperative_joins[0].sum(axis=0).tolist(),
        "steps": out.steps[0].tolist(),
    }
