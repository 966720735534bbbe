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
from conevo.validation import InputError, check_int_option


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


#: The checkpoint a fixture folder holds beside its ``config.json``.
FIXTURE_CHECKPOINT = "population.npz"


def load_fixture(folder: Path) -> tuple[RunConfig, dict[str, Any]]:
    """A fixture's run configuration and checkpointed state; ``ValueError`` names a fixture
    that is missing, damaged or of another run."""
    from conevo.experiments.checkpoints import load_state
    from conevo.experiments.run import load_config

    if not folder.is_dir():
        raise InputError(f"no such fixture folder: {folder}")
    cfg = load_config(folder, same_version=False)[0]
    path = folder / FIXTURE_CHECKPOINT
    if not path.exists():
        raise InputError(f"{folder} is not a fixture: it holds no {FIXTURE_CHECKPOINT}")
    state = load_state(path)
    if state.get("run") != cfg.fingerprint() or not isinstance(state.get("generation"), int):
        raise InputError(f"{path} does not belong to the run of {folder / 'config.json'}")
    return cfg, state


def fixture_speed(folder: str | Path, repeats: int = 1) -> dict[str, Any]:
    """One generation of a committed late-generation population, phase by phase.

    A fixture (``docs/results/engine-fixtures/``) is a run's ``config.json`` and one of its
    checkpoints, renamed :data:`FIXTURE_CHECKPOINT`: the population the studies actually pay
    for. The strategy is restored from it and runs its next generation as the run would
    (the same scenes, team trials and engine call), ``repeats`` times from the same state;
    the fastest repeat of each phase is reported: ``ask`` (the candidates and their
    networks), ``engine`` (the simulation), ``tell`` (credit and breeding), with the engine's
    robot-steps per second, the share of network evaluations it skipped, and the networks'
    sizes. ``ValueError`` names a fixture that is missing, damaged or of another run.
    """
    check_int_option("repeats", repeats, 1)
    folder = Path(folder)
    cfg, state = load_fixture(folder)
    engine.warm_up()
    best: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(cfg, Path(tmp))
        for _ in range(repeats):
            strategy = run.method.restore(state["strategy"])
            times, out, nets = _one_generation(run, strategy, state["generation"])
            best = {k: min(v, best.get(k, v)) for k, v in times.items()}
    sizes = _network_sizes(nets)
    return {
        "fixture": str(folder), "method": cfg.method, "env": cfg.env,
        "model": cfg.task.model, "generation": state["generation"] + 1,
        "team_trials": int(out.team_fitness.shape[0]), "robots": int(out.fitness.shape[2]),
        "lifetimes": cfg.lifetimes, "robot_steps": int(out.robot_steps()),
        "robot_steps_per_s": out.robot_steps() / best["engine"],
        "skipped_share": float(out.skipped_share()), "threads": engine.threads(),
        **{f"{k}_s": v for k, v in best.items()}, **sizes,
    }


def _one_generation(run: Run, strategy, generation: int):
    """Seconds of each phase of one generation, its outcome and its networks."""
    cfg = run.cfg
    start = time.perf_counter()
    cands = strategy.ask()
    nets, rows = run.method.teams(strategy, cands)
    scen = draw_scenarios(cfg.task, run.env, cfg.max_robots, cfg.lifetimes,
                          stream(cfg.seed, 1, generation))
    trials = Trials.build(rows, scen)
    asked = time.perf_counter()
    out = engine.simulate(cfg.task, run.env, nets, trials)
    simulated = time.perf_counter()
    strategy.tell(run.method.credit(out, cands))
    told = time.perf_counter()
    return {"ask": asked - start, "engine": simulated - asked, "tell": told - simulated}, out, nets


def _network_sizes(nets) -> dict[str, float]:
    """Mean units and weights per network; for graphs also the share of their nodes that no
    output depends on (which the engine leaves out)."""
    from conevo.networks import GraphNets

    if not isinstance(nets, GraphNets):
        return {"units_per_network": float(nets.n_hidden + nets.n_outputs),
                "weights_per_network": float(nets.w_in[0].size + nets.w_out[0].size)}
    live = nets.live()
    return {"units_per_network": float(nets.n_compute.mean()),
            "weights_per_network": float(nets.in_start[:, -1].mean()),
            "dead_unit_share": float(1 - live.n_compute.sum() / nets.n_compute.sum()),
            "dead_weight_share": float(1 - live.in_start[:, -1].sum()
                                       / nets.in_start[:, -1].sum())}
