"""What one generation costs, and how much of it is the engine (``conevo speed generation``).

A generation of a run is: ask the strategy, draw the scenes, one engine call, tell the
strategy, write the metrics row. This module times a generation of a real run and, on the
very same trials, the engine call alone, so the overhead of everything that is not simulation
is measured side by side.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from conevo.experiments.config import RunConfig, apply_overrides, load_profile, resolve
from conevo.experiments.fittest import Reevaluated
from conevo.experiments.run import Run, stream
from conevo.task import engine
from conevo.task.scenario import draw_scenarios
from conevo.task.trials import Trials
from conevo.validation import check_int_option


def generation_speed(method: str, env: int = 3, profile: str = "paper", seed: int = 0,
                     warm: int = 1, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """:func:`time_generation` of the run that ``profile`` with ``overrides`` (the grammar of
    :mod:`conevo.overrides`) gives ``method`` in ``env``."""
    check_int_option("warm", warm, 0)
    cfg = resolve(apply_overrides(load_profile(profile), overrides or {}), method, env, seed)
    return time_generation(cfg, warm)


def time_generation(cfg: RunConfig, warm_generations: int = 1) -> dict[str, Any]:
    """Seconds of one full generation and of the engine alone on the same team trials.

    ``warm_generations`` generations run first (untimed) so that the strategy's population is
    past its first, atypical, generation and every kernel is compiled.
    """
    engine.warm_up()
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(cfg, Path(tmp))
        strategy = run.method.make_strategy(stream(cfg.seed, 0))
        counters = {"team_trials": 0, "robot_steps": 0, "wall_s": 0.0, "best_ever": None}
        fittest = Reevaluated(cfg.reeval_lifetimes) if cfg.reeval_lifetimes else None
        for g in range(warm_generations):
            run._generation(strategy, g, counters, fittest)
        generation = warm_generations
        cands = strategy.ask()
        scen = draw_scenarios(cfg.task, run.env, cfg.max_robots, cfg.lifetimes,
                              stream(cfg.seed, 1, generation))
        nets, rows = run.method.teams(strategy, cands)
        trials = Trials.build(rows, scen)
        start = time.perf_counter()
        out = engine.simulate(cfg.task, run.env, nets, trials)
        engine_s = time.perf_counter() - start
        steps = out.robot_steps()
        start = time.perf_counter()
        run._generation(strategy, generation, counters, fittest)
        generation_s = time.perf_counter() - start
    return {
        "method": cfg.method, "env": cfg.env, "profile": cfg.profile,
        "team_trials": len(cands), "team_size": int(trials.n_robots.max()),
        "robot_steps": steps, "engine_s": engine_s, "generation_s": generation_s,
        "overhead": generation_s / engine_s - 1.0,
        "robot_steps_per_s": steps / engine_s, "threads": engine.threads(),
    }
