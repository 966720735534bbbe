"""A team on disk: its networks, which robot runs which, and the task options it was made for.

``fittest_team.npz`` of a run holds the arrays of a :mod:`conevo.networks` batch (prefixed
``net_``), ``team`` (the network row of each robot: :attr:`TeamFile.rows`) and
``task_options`` (JSON of the :class:`~conevo.task.params.TaskParams` the team was evolved
under).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from conevo.networks import DenseNets, GraphNets, load_nets
from conevo.storage import load_npz, save_npz
from conevo.task.params import TaskParams


@dataclass(frozen=True)
class TeamFile:
    """A loaded team file: the networks, the row each robot runs, the task options."""

    nets: DenseNets | GraphNets
    rows: np.ndarray          # [robots] network rows
    params: TaskParams

    def rows_for(self, robots: int) -> np.ndarray:
        """Network rows of ``robots`` robots: a one-network team is cloned, else truncated."""
        if robots < 1:
            raise ValueError("a team needs at least one robot")
        if self.rows.size == 1:
            return np.repeat(self.rows, robots)
        if robots > self.rows.size:
            raise ValueError(f"the team file holds {self.rows.size} robots, asked for {robots}")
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
    arrays = load_npz(path)
    try:
        nets = load_nets({k[4:]: v for k, v in arrays.items() if k.startswith("net_")})
        rows = arrays["team"]
        params = TaskParams.from_dict(json.loads(str(arrays["task_options"])))
    except KeyError as exc:
        raise ValueError(f"{path} is not a team file (missing {exc})") from None
    except (ValueError, TypeError) as exc:  # JSONDecodeError is a ValueError
        raise ValueError(f"{path} is not a usable team file: {exc}") from None
    if rows.ndim != 1 or rows.size == 0 or rows.dtype.kind not in "iu" or rows.min() < 0 \
            or rows.max() >= nets.size:
        raise ValueError(f"{path}: team rows do not fit its networks")
    return TeamFile(nets, rows.astype(np.int64), params)
