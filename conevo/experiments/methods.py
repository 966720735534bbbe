"""How each method meets the task: teams from candidates, fitness back to the strategy.

This is the only place where the task and the algorithms are joined:

* CONE-2 (decisions G, F5): a candidate is a team with one controller per population (robot);
  robot ``p`` of a trial is credited with its own selection fitness ``g_p`` (time-decayed
  share of the blocks it connected, plus any delivery credit, over R_max, lifetime mean).
* NEAT (decisions H1, F5): a candidate is one genome, run as a homogeneous team of
  ``max_robots`` clones; it is credited with the team's selection fitness ``sum_p g_p``.
  With ``neat.team = "champion"`` (decisions P9) a genome is instead one robot of a team
  whose other robots are copies of the fittest genome so far, and is credited with its own
  ``g``; the run's fittest team is still the fittest genome cloned.

Both methods' networks take their sigmoid slope from the task option ``sigmoid_slope`` when
it is set, one value for both (decisions P4); unset, each keeps its own unit (D1, H6).

Both see the same number of team trials per generation (decisions A10).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from conevo.algorithms.base import Candidate, Candidates, Strategy
from conevo.networks import DenseNets, GraphNets
from conevo.registry import method_spec
from conevo.task.outcome import Outcome
from conevo.task.sizes import NUMBER, dense_bytes
from conevo.validation import InputError


class Method:
    """A method's side of the join; subclasses fill in the strategy and the credit."""

    name = "method"

    def __init__(self, cfg) -> None:
        self.cfg = cfg

    @staticmethod
    def keys() -> frozenset[str]:
        """The keys of the method's section of a profile."""
        raise NotImplementedError

    def config(self) -> Any:
        """The strategy's validated configuration (``ValueError`` naming a bad option)."""
        raise NotImplementedError

    def join_options(self) -> dict[str, Any]:
        """The options of the method's section that set how it meets the task rather than
        the strategy (NEAT's ``team``), at their values."""
        return {}

    def make_strategy(self, seed: int | np.random.Generator) -> Strategy:
        raise NotImplementedError

    def restore(self, state: dict[str, Any]) -> Strategy:
        raise NotImplementedError

    def teams(self, strategy: Strategy, cands: Candidates) -> tuple[DenseNets | GraphNets,
                                                                     np.ndarray]:
        """The networks and the ``[trials, robots]`` rows of every team trial of the
        generation ``cands`` (a candidate's team may borrow networks of the strategy's)."""
        raise NotImplementedError

    def credit(self, outcome: Outcome, cands: Candidates) -> np.ndarray:
        """What ``tell`` receives."""
        raise NotImplementedError

    def team_of(self, best: Candidate) -> tuple[DenseNets | GraphNets, np.ndarray]:
        """Networks and the row of each robot of a candidate's team."""
        return best.nets, np.asarray(best.rows, np.int64)

    def team_size(self, strategy: Strategy) -> int:
        """Robots in this generation's teams."""
        raise NotImplementedError

    def memory(self, algorithm: Any) -> tuple[int, int, tuple[str, int]]:
        """The method's cost model (:mod:`conevo.experiments.footprint`), for its resolved
        configuration ``algorithm``: the robots of its largest team, the bytes of a
        generation's candidates, and (what a message names, bytes) of the arrays it holds
        throughout the run."""
        raise NotImplementedError

    @staticmethod
    def species(strategy: Strategy) -> int:
        """NEAT's species count (0 for methods without species)."""
        return int(getattr(strategy, "species_count", 0))


class Cone2Method(Method):
    name = "cone2"

    @staticmethod
    def keys() -> frozenset[str]:
        """``CONE2Config`` and ``Breeding`` fields, less those the run and the task set."""
        from conevo.algorithms.cone2 import CONE2Config
        from conevo.algorithms.esp import Breeding

        own = {f.name for f in dataclasses.fields(CONE2Config)}
        own -= {"layout", "breeding", "team_trials_per_generation"}
        return frozenset(own | {f.name for f in dataclasses.fields(Breeding)})

    def config(self):
        from conevo.algorithms.cone2 import CONE2Config

        section = dict(self.cfg.algorithm)
        section.setdefault("max_populations", self.cfg.max_robots)
        if not isinstance(section["max_populations"], int):
            raise InputError(f"cone2.max_populations must be an integer, got "
                             f"{section['max_populations']!r}")
        if section["max_populations"] > self.cfg.max_robots:
            raise InputError(f"cone2.max_populations ({section['max_populations']}) exceeds "
                             f"run.max_robots ({self.cfg.max_robots})")
        return CONE2Config.paper(layout=self.cfg.task.network_layout(),
                                 team_trials_per_generation=self.cfg.team_trials_per_generation,
                                 **section)

    def make_strategy(self, seed: int | np.random.Generator) -> Strategy:
        from conevo.algorithms.cone2 import CONE2

        return CONE2(self.config(), seed=seed)

    def restore(self, state: dict[str, Any]) -> Strategy:
        from conevo.algorithms.cone2 import CONE2

        return CONE2.from_state_dict(state)

    def teams(self, strategy: Strategy, cands: Candidates) -> tuple[DenseNets, np.ndarray]:
        return cands.nets, np.asarray(cands.rows, np.int64)

    def credit(self, outcome: Outcome, cands: Candidates) -> np.ndarray:
        return outcome.selection_fitness()[:, : cands.team_size]

    def team_size(self, strategy: Strategy) -> int:
        return int(strategy.team_size)

    def memory(self, algorithm: Any) -> tuple[int, int, tuple[str, int]]:
        layout, team = algorithm.layout, algorithm.max_populations
        trials = self.cfg.team_trials_per_generation
        # every trial's team: its genotypes, then the networks assembled from them; the
        # populations, the offspring bred from them, and the checkpoint's copy
        return team, dense_bytes(layout, trials * team), (
            "CONE-2's populations: cone2.max_populations x task.hidden_neurons x "
            "cone2.subpop_size",
            NUMBER * 3 * team * layout.n_hidden * algorithm.subpop_size * layout.neuron_genes)


#: Bytes a NEAT genome's Python objects take beyond its gene arrays (an upper estimate).
GENOME_OVERHEAD = 2048

#: How a NEAT genome meets the task (``neat.team``, decisions H1 and P9): as a team of clones
#: credited with the team's fitness, or as one robot among copies of the fittest genome so far
#: credited with its own.
NEAT_TEAMS = ("clones", "champion")


def neat_team(section: dict[str, Any]) -> str:
    """The team reading of a ``neat`` section (``ValueError`` naming the choices)."""
    team = section.get("team", NEAT_TEAMS[0])
    if team not in NEAT_TEAMS:
        raise InputError(f"neat.team must be one of {', '.join(NEAT_TEAMS)}, got {team!r}")
    return team


class NeatMethod(Method):
    name = "neat"

    @staticmethod
    def keys() -> frozenset[str]:
        """``NEATConfig`` fields, less the network's inputs and outputs (the task's), and
        ``team`` (:data:`NEAT_TEAMS`)."""
        from conevo.algorithms.neat import NEATConfig

        return frozenset({f.name for f in dataclasses.fields(NEATConfig)}
                         - {"num_inputs", "num_outputs"} | {"team"})

    @property
    def team(self) -> str:
        """The team reading (``neat.team``)."""
        return neat_team(self.cfg.algorithm)

    def join_options(self) -> dict[str, Any]:
        return {"team": self.team}

    def config(self):
        from conevo.algorithms.neat import NEATConfig

        neat_team(self.cfg.algorithm)  # validated with the rest of the section
        section = {k: v for k, v in self.cfg.algorithm.items() if k != "team"}
        section.setdefault("pop_size", self.cfg.team_trials_per_generation)
        if section["pop_size"] != self.cfg.team_trials_per_generation:
            raise InputError("neat.pop_size must equal run.team_trials_per_generation "
                             "(one team trial per genome, decisions A10)")
        if "slope" in section:
            raise InputError("neat.slope is not an experiment option: task.sigmoid_slope "
                             "sets the slope of both methods' networks")
        base = NEATConfig.paper(num_inputs=self.cfg.task.n_inputs, num_outputs=3)
        if self.cfg.task.sigmoid_slope is not None:
            section["slope"] = self.cfg.task.sigmoid_slope
        return dataclasses.replace(base, **section)

    def make_strategy(self, seed: int | np.random.Generator) -> Strategy:
        from conevo.algorithms.neat import NEAT

        return NEAT(self.config(), seed=seed)

    def restore(self, state: dict[str, Any]) -> Strategy:
        from conevo.algorithms.neat import NEAT

        return NEAT.from_state_dict(state)

    def teams(self, strategy: Strategy, cands: Candidates) -> tuple[GraphNets, np.ndarray]:
        """Clones of each genome; or each genome as robot 0 beside copies of the champion,
        the best genome so far (before any fitness is known, the generation's first genome),
        appended to the batch as its last network."""
        own = np.asarray(cands.rows[:, :1], np.int64)
        if self.team == "clones":
            return cands.nets, np.repeat(own, self.cfg.max_robots, axis=1)
        champion = strategy.best().nets if strategy.generation else cands.nets.take([0])
        nets = GraphNets.concat([cands.nets, champion])
        rows = np.full((len(cands), self.cfg.max_robots), cands.nets.size, np.int64)
        rows[:, :1] = own
        return nets, rows

    def credit(self, outcome: Outcome, cands: Candidates) -> np.ndarray:
        if self.team == "champion":
            return outcome.selection_fitness()[:, 0]
        return outcome.selection_fitness().sum(axis=1)

    def team_of(self, best: Candidate) -> tuple[DenseNets | GraphNets, np.ndarray]:
        return best.nets, np.repeat(np.asarray(best.rows[:1], np.int64), self.cfg.max_robots)

    def team_size(self, strategy: Strategy) -> int:
        return self.cfg.max_robots

    def memory(self, algorithm: Any) -> tuple[int, int, tuple[str, int]]:
        trials = self.cfg.team_trials_per_generation
        links = (algorithm.num_inputs + 1) * algorithm.num_outputs
        # the packed graphs of the generation; the genomes
        return self.cfg.max_robots, NUMBER * trials * 2 * links, (
            "NEAT's genomes: team_trials_per_generation",
            trials * (NUMBER * 5 * links + GENOME_OVERHEAD))


def make_method(cfg) -> Method:
    """The join for ``cfg.method``, as :mod:`conevo.registry` names it."""
    return method_spec(cfg.method).method_class()(cfg)
