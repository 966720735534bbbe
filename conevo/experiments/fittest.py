"""Which team a run reports as its fittest: two rules, the same for both methods.

* ``run.reeval_lifetimes = 0`` (the default; decisions Z3): the best single team trial ever
  told to the strategy, its own ``best()`` (CONE-2: the best team of decisions G4; NEAT: the
  best genome ever, H1). One trial of ``run.lifetimes`` lifetimes decides, so a lucky trial
  can win, for CONE-2 one of a smaller team early in the run.
* ``run.reeval_lifetimes = K`` (decisions P7): after each generation, its best team trial
  (the largest selection fitness told) is run again on K fresh lifetimes from a stream of its
  own, ``SeedSequence([seed, 4, generation])``; the fittest team is the one with the largest
  mean over its K lifetimes of the same quantity selection ranked it by (the team's summed
  selection fitness), the earliest on a tie.

The re-evaluation only chooses what is reported: the strategy never sees it, so evolution
(selection, CONE-2's stagnation and growth) runs exactly as with the default rule, and it does
not count toward the evaluation budget of decisions A10 (``evaluations`` counts the team trials
told). It costs one team on K lifetimes per generation, the same for both methods; ``final.json``
records it under ``reevaluation``. Either way the fittest team is then evaluated on
``run.eval_lifetimes`` fresh lifetimes (stream ``[seed, 2]``), which is what a run reports.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from conevo.networks import DenseNets, GraphNets, load_nets
from conevo.validation import InputError

#: Stream number of the re-evaluation lifetimes (0-3 are the strategy, the scenes, the final
#: evaluation and the homogeneous control: ``conevo.experiments.run``).
REEVALUATION_STREAM = 4


def compact_team(nets: DenseNets | GraphNets,
                 rows: np.ndarray) -> tuple[DenseNets | GraphNets, np.ndarray]:
    """Only the networks a team uses, and each robot's row among them (a NEAT team of clones
    keeps one graph)."""
    used, inverse = np.unique(np.asarray(rows, np.int64), return_inverse=True)
    return nets.take(used), inverse.astype(np.int64)


class Reevaluated:
    """The team with the best mean over its re-evaluation so far (``run.reeval_lifetimes``)."""

    def __init__(self, lifetimes: int) -> None:
        self.lifetimes = lifetimes
        self.fitness: float | None = None
        self.generation = 0
        self.nets: DenseNets | GraphNets | None = None
        self.rows: np.ndarray | None = None
        self.teams = 0          # teams re-evaluated
        self.robot_steps = 0    # robot-steps they cost

    def offer(self, generation: int, fitness: float, nets: DenseNets | GraphNets,
              rows: np.ndarray, robot_steps: int) -> bool:
        """Record one re-evaluated team (``nets`` and each robot's row, as
        :func:`compact_team` gives them; its mean ``fitness``); keep it if it beats the best
        so far. Returns whether it was kept."""
        self.teams += 1
        self.robot_steps += int(robot_steps)
        if self.fitness is not None and not fitness > self.fitness:
            return False
        self.fitness, self.generation = float(fitness), int(generation)
        self.nets, self.rows = nets, np.asarray(rows, np.int64)
        return True

    def team(self) -> tuple[DenseNets | GraphNets, np.ndarray]:
        """Networks and the row of each robot of the fittest team."""
        if self.nets is None:
            raise InputError("no team has been re-evaluated yet")
        return self.nets, self.rows

    def summary(self) -> dict[str, Any]:
        """What ``final.json`` records of the rule (JSON values)."""
        return {"lifetimes": self.lifetimes, "fitness": self.fitness,
                "generation": self.generation, "teams": self.teams,
                "robot_steps": self.robot_steps}

    def state_dict(self) -> dict[str, Any]:
        """JSON values and NumPy arrays: everything a resumed run needs."""
        return {**self.summary(),
                "nets": None if self.nets is None else self.nets.arrays(),
                "rows": None if self.rows is None else self.rows.copy()}

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> Reevaluated:
        self = cls(int(state["lifetimes"]))
        self.fitness = None if state["fitness"] is None else float(state["fitness"])
        self.generation, self.teams = int(state["generation"]), int(state["teams"])
        self.robot_steps = int(state["robot_steps"])
        if state["nets"] is not None:
            self.nets = load_nets(state["nets"])
            self.rows = np.asarray(state["rows"], np.int64)
        return self
