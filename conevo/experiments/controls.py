"""Evaluations a report needs beside the evolved teams; each writes files the analysis reads.

* **Homogeneous control** (paper §VI, decisions I4): for every CONE-2 run, one controller of
  its fittest team, picked at random, cloned to that team's size and run on fresh lifetimes
  with no adaptation: ``runs/<run>/homogeneous.json``.
* **Random floor**: teams of random controllers (the CONE-2 network with weights drawn as
  evolution initialises them, U(-1, 1), one per robot, ``max_robots`` robots):
  ``controls/floor_envNN.json``.
* **Scripted ceiling** (decisions Z2): the privileged scripted team with ``max_robots``
  robots: ``controls/ceiling_envNN.json`` (``team_fitness`` is null where the reading's move
  mode cannot be steered by the script). Beside it the *solo ceiling*: the fitness of the
  schema's 1-robot part computed from the rules (``solo_ceiling``) and measured by the
  scripted team that never puts two robots on a block (``solo_team_fitness``).

Every value is a mean normalised team fitness (lambda = 0) over ``eval_lifetimes`` lifetimes.

Each control is sealed with what it was computed for: a floor or ceiling with the study's
``study.json``, a homogeneous control with its run's ``fittest_team.npz``; one that was edited,
or copied from elsewhere, is named and evaluated again. One without a seal is taken as it is
where its record (``study.json``, the run's ``config.json``) carries none either: an older
conevo wrote it (decisions P10).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from conevo.contract import load_record, stamped
from conevo.experiments.config import RunConfig, resolve
from conevo.experiments.footprint import FLOOR_TEAMS
from conevo.experiments.run import evaluate_team, outcome_summary, stream
from conevo.experiments.teamfile import load_team
from conevo.registry import method_spec
from conevo.seals import requirement
from conevo.storage import check_seal, is_sealed, save_json, sealed
from conevo.task import engine
from conevo.task.environments import get_environment
from conevo.task.random_team import random_team_batch
from conevo.task.rules import solo_ceiling
from conevo.task.scenario import draw_scenarios
from conevo.task.scripted import run_scripted
from conevo.task.trials import Trials

#: What a control's seal covers beside itself (paths from its folder), by where it lies.
STUDY_SEAL = ("../study.json",)
RUN_SEAL = ("fittest_team.npz",)


def _once(path: Path, compute: Callable[[], dict[str, Any]], files: tuple[str, ...],
          required: str | None) -> dict[str, Any]:
    """The result stored at ``path``, or ``compute()`` stored there first, sealed with
    ``files`` (so a re-run of a study, or of its report, evaluates each control once); a
    damaged or edited one (or one without a seal, where ``required`` says why it needs one)
    is named and computed again (a control is seeded: the same values come back)."""
    if path.exists():
        try:
            result = load_record(path, ("team_fitness",))
            check_seal(path, result, required)
            return result
        except ValueError as exc:
            sys.stderr.write(f"conevo: {exc}; evaluating it again\n")
    result = sealed(stamped(compute()), path.parent, files)
    save_json(path, result)
    return result


def homogeneous_control(cfg: RunConfig, run_folder: Path) -> dict[str, Any]:
    """The homogeneous re-run of one CONE-2 run's fittest team (written next to it)."""
    record = load_record(run_folder / "config.json")

    def compute() -> dict[str, Any]:
        team = load_team(run_folder / "fittest_team.npz")
        rng = stream(cfg.seed, 3)
        pick = int(rng.integers(team.rows.size))
        rows = np.full(team.rows.size, team.rows[pick])
        out = evaluate_team(cfg, team.nets, rows, cfg.eval_lifetimes, rng)
        return {"env": cfg.env, "seed": cfg.seed, "controller": pick,
                "team_size": int(rows.size), **outcome_summary(out, int(rows.size))}

    return _once(run_folder / "homogeneous.json", compute, RUN_SEAL,
                 requirement(record, "config.json"))


def random_floor(cfg: RunConfig, folder: Path, seed: int, required: str | None = None
                 ) -> dict[str, Any]:
    """Random-controller teams in ``cfg.env``: the fitness evolution must beat (``folder``
    is the study's ``controls``; ``required``: why a stored one must carry a seal)."""

    def compute() -> dict[str, Any]:
        rng = np.random.default_rng(np.random.SeedSequence([seed, cfg.env, 7]))
        env, nets, trials = random_team_batch(cfg.task, cfg.env, FLOOR_TEAMS, cfg.max_robots,
                                              cfg.eval_lifetimes, rng)
        out = engine.simulate(cfg.task, env, nets, trials)
        values = out.team_fitness.mean(axis=1)
        coop = out.cooperative_joins().mean(axis=1)
        return {"env": cfg.env, "robots": cfg.max_robots, "teams": FLOOR_TEAMS,
                "lifetimes": cfg.eval_lifetimes, "team_fitness": float(values.mean()),
                "team_fitness_per_team": values.tolist(),
                "cooperative_joins": float(coop.mean()),
                "cooperative_joins_per_team": coop.tolist(),
                "co_hold_steps_per_team": out.co_hold_steps.mean(axis=1).tolist()}

    return _once(folder / f"floor_env{cfg.env:02d}.json", compute, STUDY_SEAL, required)


def scripted_ceiling(cfg: RunConfig, folder: Path, seed: int, required: str | None = None
                     ) -> dict[str, Any]:
    """The scripted team in ``cfg.env``: what the rules allow within a lifetime (``folder``
    and ``required`` as for :func:`random_floor`)."""
    return _once(folder / f"ceiling_env{cfg.env:02d}.json",
                 lambda: _scripted(cfg, seed), STUDY_SEAL, required)


def _scripted(cfg: RunConfig, seed: int) -> dict[str, Any]:
    """The scripted team on fresh lifetimes, or why it cannot run under this reading."""
    env = get_environment(cfg.env)
    result: dict[str, Any] = {"env": cfg.env, "robots": cfg.max_robots,
                              "lifetimes": cfg.eval_lifetimes,
                              "solo_ceiling": solo_ceiling(env, cfg.task.build_mode,
                                                           cfg.task.rewards)}
    if cfg.task.move_mode != "formula":
        result.update(team_fitness=None, solo_team_fitness=None,
                      reason="the script steers move_mode = formula only")
        return result
    for cooperate, key in ((True, "team_fitness"), (False, "solo_team_fitness")):
        rng = np.random.default_rng(np.random.SeedSequence([seed, cfg.env, 8]))
        scen = draw_scenarios(cfg.task, env, cfg.max_robots, cfg.eval_lifetimes, rng)
        out = run_scripted(cfg.task, env,
                           Trials.build(np.zeros((1, cfg.max_robots), np.int64), scen), rng,
                           cooperate=cooperate)
        result[key] = float(out.team_fitness.mean())
        if cooperate:
            result.update(team_fitness_per_lifetime=out.team_fitness[0].tolist(),
                          cooperative_joins=float(out.cooperative_joins().mean()),
                          steps=out.steps[0].tolist())
    return result


def study_controls(profile: dict[str, Any], specs: list, seed: int, out: Path,
                   record: dict[str, Any]) -> list[str]:
    """Every control of a study (``record``: its ``study.json``): floors and ceilings per
    environment, and the homogeneous re-run of every finished CONE-2 run. Returns the
    controls taken without a seal, as paths from ``out`` (an older conevo wrote them)."""
    folder, required = out / "controls", requirement(record, "study.json")
    results = {}
    for env in sorted({s.env for s in specs}):
        cfg = resolve(profile, specs[0].method, env, seed)
        results[f"controls/floor_env{env:02d}.json"] = random_floor(cfg, folder, seed, required)
        results[f"controls/ceiling_env{env:02d}.json"] = scripted_ceiling(cfg, folder, seed,
                                                                          required)
    for s in specs:
        controlled = method_spec(s.method).homogeneous_control
        if controlled and (Path(s.folder) / "final.json").exists():
            results[f"{Path(s.folder).relative_to(out)}/homogeneous.json"] = \
                homogeneous_control(resolve(profile, s.method, s.env, s.seed), Path(s.folder))
    return [name for name, result in results.items() if not is_sealed(result)]
