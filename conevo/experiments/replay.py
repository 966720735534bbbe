"""Replaying a run's fittest team for one lifetime, as an animation.

The team of ``fittest_team.npz`` runs one lifetime in the NumPy reference world (which the
engine matches bit for bit), recorded step by step and drawn by
:func:`conevo.task.animation.render_gif`: blocks coloured by type, the zone, the structure's
progress, and each robot coloured by its specialisation label.

The scene. By default the replay is the first of the run's evaluation lifetimes: the scenes
drawn from the evaluation stream ``SeedSequence([seed, 2])`` exactly as the run's final
evaluation drew them (see :mod:`conevo.experiments.run`), so the replay must score what
``final.json`` recorded for that lifetime, and says whether it does. With ``seed`` the scene
is a fresh one drawn from ``numpy.random.default_rng(seed)``.

The run must be finished and whole: its ``final.json`` belongs to it and its seal vouches for
the team, the configuration and the metrics (a team copied from another run is refused).

The labels. ``evaluation`` (default) colours robots by the labels of the run's evaluation
lifetimes (``final.json``, as in Table IV); ``lifetime`` by the grips of the replayed lifetime
alone.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from conevo.analysis.specialization import team_behaviour
from conevo.experiments.run import (
    FINAL_EVALUATION_STREAM,
    FINAL_IDENTITY,
    finished_result,
    load_config,
    outcome_summary,
    stream,
)
from conevo.experiments.teamfile import load_team
from conevo.seals import older_note
from conevo.storage import is_sealed
from conevo.task import reference
from conevo.task.animation import Recorder, check_gif_path, render_gif
from conevo.task.environments import get_environment
from conevo.task.scenario import Scenarios, draw_scenarios
from conevo.task.trials import Trials
from conevo.validation import InputError, check_int_option

LABEL_SOURCES = ("evaluation", "lifetime")


def replay(run_dir: str | Path, gif: str | Path, seed: int | None = None,
           labels: str = "evaluation", frames: int = 200) -> dict[str, Any]:
    """Replay the fittest team of the run in ``run_dir`` and write the animation to ``gif``."""
    run_dir = Path(run_dir)
    if labels not in LABEL_SOURCES:
        raise InputError(f"--labels must be one of {', '.join(LABEL_SOURCES)}, got {labels!r}")
    if seed is not None:
        check_int_option("seed", seed, 0)
    check_int_option("frames", frames, 2)
    check_gif_path(gif)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"no such run folder: {run_dir}")
    if not (run_dir / "final.json").exists():
        raise InputError(f"{run_dir} holds no final.json: the run has not finished")
    cfg = load_config(run_dir, same_version=False)[0]
    final = finished_result(run_dir, {k: getattr(cfg, k) for k in FINAL_IDENTITY})
    if not is_sealed(final):
        sys.stderr.write(older_note(run_dir, ["final.json"]))
    for key in ("team_fitness_per_lifetime", "grips"):
        if key not in final:
            raise InputError(f"damaged file {run_dir / 'final.json'}: no {key!r}")
    team = load_team(run_dir / "fittest_team.npz")
    env = get_environment(cfg.env)
    if seed is None:
        scenes = draw_scenarios(cfg.task, env, cfg.max_robots, cfg.eval_lifetimes,
                                stream(cfg.seed, FINAL_EVALUATION_STREAM))
        scenes = Scenarios(scenes.robots[:1], scenes.blocks[:1], scenes.keys[:1])
    else:
        scenes = draw_scenarios(cfg.task, env, cfg.max_robots, 1, np.random.default_rng(seed))
    recorder = Recorder()
    out = reference.simulate(cfg.task, env, team.nets, Trials.build(team.rows[None, :], scenes),
                             recorder=recorder)
    summary = outcome_summary(out, int(team.rows.size))
    source = final if labels == "evaluation" else summary
    robot_labels = [b.label for b in team_behaviour(source)]
    scene = "evaluation lifetime 1" if seed is None else f"seed {seed}"
    render_gif(recorder, gif, robot_labels=robot_labels, frames=frames,
               title=f"env {cfg.env} {cfg.method}, {scene}")
    expected = final["team_fitness_per_lifetime"][0] if seed is None else None
    return {"run": str(run_dir), "env": cfg.env, "method": cfg.method, "scene": scene,
            "robots": int(team.rows.size), "team_fitness": summary["team_fitness"],
            "connections": summary["connections"][0], "steps": summary["steps"][0],
            "labels": robot_labels, "label_source": labels, "gif": str(gif),
            "matches_final": None if expected is None
            else math.isclose(summary["team_fitness"], expected, abs_tol=1e-12)}
