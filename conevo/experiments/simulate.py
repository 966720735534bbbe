"""``conevo simulate``: a named controller, or the team of a team file, in one environment.

A team file (``fittest_team.npz``) brings the task options it was evolved under; ``model``
and the overrides change them. A team of one network is cloned to the robots asked for, a
larger one cut to them (:meth:`~conevo.experiments.teamfile.TeamFile.rows_for`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from conevo.experiments.teamfile import load_team
from conevo.task.options import task_params
from conevo.task.simulation import NAMED_CONTROLLERS, simulate_team
from conevo.validation import did_you_mean


def simulate(env_id: int, controller: str, robots: int = 10, lifetimes: int = 1, seed: int = 0,
             model: str | None = None, overrides: Mapping[str, Any] | None = None,
             gif: str | Path | None = None) -> dict[str, Any]:
    """:func:`~conevo.task.simulation.simulate_team` for ``controller``: a name of
    :data:`~conevo.task.simulation.NAMED_CONTROLLERS` (under ``model``, default literal), or
    the path of a team file (under its own options, or ``model``'s)."""
    overrides = overrides or {}
    if controller in NAMED_CONTROLLERS:
        return simulate_team(task_params(overrides, model), env_id, controller,
                             robots, lifetimes, seed, gif=gif)
    if not Path(controller).exists():
        raise FileNotFoundError(f"no controller or team file {controller!r}"
                                f"{did_you_mean(controller, NAMED_CONTROLLERS)}: give "
                                f"{', '.join(NAMED_CONTROLLERS)} or the path of a "
                                "fittest_team.npz")
    saved = load_team(Path(controller))
    params = task_params(overrides, model, base=saved.params)
    return simulate_team(params, env_id, controller, robots, lifetimes, seed,
                         team=(saved.nets, saved.rows_for(robots)), gif=gif)
