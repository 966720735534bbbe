"""A team on disk: its networks, which robot runs which, and the task options it was made for.

``fittest_team.npz`` of a run holds the arrays of a :mod:`conevo.networks` batch (prefixed
``net_``), ``team`` (the network row of each robot: :attr:`TeamFile.rows`) and
``task_options`` (JSON of the :class:`~conevo.task.params.TaskParams` the team was evolved
under).

A team file is bounded as a profile is: at most :data:`MAX_ROBOTS` robots and networks, each
with the task's inputs, its three outputs and at most ``MAX_HIDDEN_NEURONS`` hidden neurons
(:mod:`conevo.task.params`), and its arrays no larger than those sizes allow; the memory its
arrays need is checked before they are read.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from conevo.experiments.config import RUN_KEYS
from conevo.networks import DenseNets, GraphNets, load_nets
from conevo.storage import load_npz, parse_json, save_npz
from conevo.task.params import MAX_HIDDEN_NEURONS, TaskParams
from conevo.task.sizes import memory_limit
from conevo.validation import InputError

#: Most robots, and networks, a team file may hold: a run's largest team (``run.max_robots``).
MAX_ROBOTS = RUN_KEYS["max_robots"][1]


@dataclass(frozen=True)
class TeamFile:
    """A loaded team file: the networks, the row each robot runs, the task options."""

    nets: DenseNets | GraphNets
    rows: np.ndarray          # [robots] network rows
    params: TaskParams

    def rows_for(self, robots: int) -> np.ndarray:
        """Network rows of ``robots`` robots: a one-network team is cloned, else truncated."""
        if robots < 1:
            raise InputError("a team needs at least one robot")
        if self.rows.size == 1:
            return np.repeat(self.rows, robots)
        if robots > self.rows.size:
            raise InputError(f"the team file holds {self.rows.size} robots, asked for {robots}")
        return self.rows[:robots]


def save_team(path: str | Path, nets: DenseNets | GraphNets, rows: np.ndarray,
              params: TaskParams) -> Path:
    """Write a team file (atomically): ``nets`` and the row of each robot."""
    arrays = {f"net_{k}": v for k, v in nets.arrays().items()}
    arrays["team"] = np.asarray(rows, np.int64)
    arrays["task_options"] = np.array(json.dumps(params.to_dict(), sort_keys=True))
    return save_npz(path, arrays)


def load_team(path: str | Path) -> TeamFile:
    """The team in ``path``; anything that is not a whole, consistent team file (a missing
    array, networks whose indices or weights are wrong, rows outside them) is refused with a
    ``ValueError`` naming the file."""
    arrays = load_npz(path, max_bytes=memory_limit() // 2)
    try:
        nets = load_nets({k[4:]: v for k, v in arrays.items() if k.startswith("net_")})
        rows = arrays["team"]
        params = TaskParams.from_dict(parse_json(str(arrays["task_options"]), "task_options"))
    except KeyError as exc:
        raise InputError(f"{path} is not a team file (missing {exc})") from None
    except (ValueError, TypeError) as exc:
        raise InputError(f"{path} is not a usable team file: {exc}") from None
    if rows.ndim != 1 or rows.size == 0 or rows.dtype.kind not in "iu" or rows.min() < 0 \
            or rows.max() >= nets.size:
        raise InputError(f"{path}: team rows do not fit its networks")
    oversize = _oversize(nets, rows.size, params)
    if oversize:
        raise InputError(f"{path}: {oversize}")
    return TeamFile(nets, rows.astype(np.int64), params)


def _oversize(nets: DenseNets | GraphNets, robots: int, params: TaskParams) -> str | None:
    """What in a team's sizes exceeds the bounds of the module docstring, or None."""
    if robots > MAX_ROBOTS or nets.size > MAX_ROBOTS:
        return f"{max(robots, nets.size):,} robots or networks, more than the {MAX_ROBOTS:,} " \
               "a run may have"
    if (nets.n_inputs, nets.n_outputs) != (params.n_inputs, 3):
        return f"networks of {nets.n_inputs} inputs and {nets.n_outputs} outputs, not the " \
               f"{params.n_inputs} and 3 of its task options"
    if isinstance(nets, DenseNets):
        hidden = nets.n_hidden
    else:
        fixed = nets.n_inputs + 1 + nets.n_outputs      # inputs, bias, outputs
        hidden = nets.n_slots - fixed
        computed, links = nets.order.shape[1], nets.in_src.shape[1]
        if computed > nets.n_outputs + hidden or links > computed * nets.n_slots:
            return f"graph arrays wider ({computed:,} nodes, {links:,} links) than " \
                   f"{nets.n_slots:,} slots allow"
    if hidden > MAX_HIDDEN_NEURONS:
        return f"networks of {hidden:,} hidden neurons, more than the " \
               f"{MAX_HIDDEN_NEURONS:,} of task.hidden_neurons"
    return None
