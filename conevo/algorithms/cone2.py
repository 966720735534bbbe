"""CONE-2: Collective Neuro-Evolution 2, one ESP population per robot and a growing team.

References:
- G. Nitschke et al., "Behavioral Heterogeneity, Cooperation, and Collective Construction"
  (section II, Table III) and ``docs/decisions.md`` section G, which settles every
  point the paper leaves open (G1-G9, cited below);
- team assembly as in Multi-Agent ESP: C. Yong and R. Miikkulainen, "Coevolution of role-based
  cooperation in multi-agent systems", IEEE TAMD 1 (2010), and edmore/cooperative-coevolution
  (``multi-agent-esp-serial``);
- the sub-population operators are those of :mod:`conevo.algorithms.esp` (``Breeding.paper``).

Population p evolves the controller of robot p: ``n_hidden`` sub-populations of
``subpop_size`` neuron genotypes (10 x 20 of 25 genes for the paper's 22-10-3 network without
biases; the gene count follows the :class:`~conevo.networks.DenseLayout`). A generation (G9):

1. *evaluate*: ``team_trials_per_generation`` teams, each robot's controller built from one
   neuron drawn uniformly from every sub-population of its population (G2);
2. *average*: each neuron's fitness is the mean of the fitness credited to it (G3): its own
   robot's fitness (``credit="individual"``, F5) or the team's (``credit="team"``);
3. *stagnation*: the team fitness of a trial is the sum over its robots; if the generation's
   best team is not better than the best so far (by more than 1e-9) for
   ``stagnation_generations`` generations, a randomly chosen population is copied and every
   gene of the copy mutated with probability ``growth_mutation_rate`` (G5); the new robot joins
   from the next generation, up to ``max_populations``;
4. *recombine* and *mutate* every sub-population of every existing population (G6, G7).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from conevo.algorithms.base import (
    Candidate,
    Candidates,
)
from conevo.algorithms.esp import (
    Breeding,
    SubPopulationConfig,
    SubPopulations,
    breed,
    burst,
    init_neurons,
    mutate_genes,
    neuron_fitness,
    optional_array,
    rank,
    split_overrides,
)
from conevo.networks import DenseLayout
from conevo.validation import (
    InputError,
    check_bool,
    check_choice,
    check_int,
    check_positive,
    check_probability,
    fail_field,
)

#: A generation's best team improves on the best so far only by more than this (G4).
IMPROVEMENT = 1e-9


@dataclass(frozen=True)
class CONE2Config(SubPopulationConfig):
    """Hyper-parameters of :class:`CONE2`; :meth:`paper` gives Table III with decisions G."""

    layout: DenseLayout = DenseLayout(22, 10, 3)
    #: Neuron genotypes per sub-population (Table III: 20).
    subpop_size: int = 20
    #: Teams assembled and evaluated per generation (decisions A10: 600).
    team_trials_per_generation: int = 600
    #: ``individual``: a neuron is credited with its robot's fitness; ``team``: with the team's.
    credit: str = "individual"
    #: Z: generations without improvement of the best team before a population is added.
    stagnation_generations: int = 5
    max_populations: int = 10
    initial_populations: int = 1
    #: Initial genes ~ U(-init_range, init_range) (G1).
    init_range: float = 1.0
    #: Per-gene mutation probability of a new population's copied genotypes (G5).
    growth_mutation_rate: float = 0.05
    #: When stagnating at ``max_populations``: burst every sub-population around the best
    #: team's neurons (ESP delta coding, G8) instead of doing nothing.
    delta_on_stagnation_at_max: bool = False
    breeding: Breeding = Breeding.paper()

    def __post_init__(self) -> None:
        owner = "CONE2Config"
        self.check_shared(owner)
        check_int(owner, "team_trials_per_generation", self.team_trials_per_generation)
        check_choice(owner, "credit", self.credit, ("individual", "team"))
        check_int(owner, "stagnation_generations", self.stagnation_generations)
        check_int(owner, "max_populations", self.max_populations)
        check_int(owner, "initial_populations", self.initial_populations)
        if self.initial_populations > self.max_populations:
            fail_field(owner, "initial_populations", self.initial_populations,
                  f"at most max_populations={self.max_populations}")
        check_positive(owner, "init_range", self.init_range)
        check_probability(owner, "growth_mutation_rate", self.growth_mutation_rate)
        check_bool(owner, "delta_on_stagnation_at_max", self.delta_on_stagnation_at_max)

    @classmethod
    def paper(cls, layout: DenseLayout | None = None, **overrides: Any) -> CONE2Config:
        """Table III and decisions G: 10 x 20 neurons per robot, Z = 5, 1 to 10 robots, 600
        team trials per generation, individual credit. Overrides may name :class:`Breeding`
        fields too (``keep_elites=True``)."""
        own, breeding = split_overrides(overrides)
        return cls(layout=layout or DenseLayout(22, 10, 3), breeding=Breeding.paper(**breeding),
                   **own)


class CONE2(SubPopulations):
    """CONE-2 as an ask/tell strategy: candidates are teams, one controller per population.

    ``ask()`` returns ``Candidates`` with ``nets`` holding ``trials x team_size`` controllers
    (row ``t * team_size + p`` is robot p of team t) and ``rows [trials, team_size]``;
    ``tell(fitness)`` takes ``fitness [trials, team_size]``, one value per robot of each team.
    """

    name = "cone2"
    config_class = CONE2Config

    def __init__(self, config: CONE2Config, seed: int | np.random.Generator = 0) -> None:
        super().__init__(config, seed)
        lay = config.layout
        self._pops = init_neurons(
            self._rng, (config.initial_populations, lay.n_hidden, config.subpop_size,
                        lay.neuron_genes), config.init_range)
        self._best_fitness: float | None = None
        self._best_team: np.ndarray | None = None  # [robots, n_hidden, genes]
        self._stagnation = 0

    @property
    def team_size(self) -> int:
        """Current number of populations (robots)."""
        return int(self._pops.shape[0])

    @property
    def stagnation(self) -> int:
        """Generations since the best team last improved (reset when a population is added)."""
        return self._stagnation

    @property
    def best_fitness(self) -> float | None:
        """Team fitness (sum over robots) of the best-ever team."""
        return self._best_fitness

    @property
    def populations(self) -> np.ndarray:
        """A copy of the genotypes, ``[team_size, n_hidden, subpop_size, genes]``."""
        return self._pops.copy()

    def ask(self) -> Candidates:
        if self._candidates is None:
            if self._picks is None:
                self._picks = self._rng.integers(
                    0, self.config.subpop_size,
                    size=(self.config.team_trials_per_generation, self.team_size,
                          self.config.layout.n_hidden))
            teams = self._teams()
            t, p = teams.shape[:2]
            self._candidates = Candidates(self.config.layout.assemble(teams),
                                          np.arange(t * p).reshape(t, p))
        return self._candidates

    def _teams(self) -> np.ndarray:
        """The controllers of every trial, ``[trials, team_size, n_hidden, genes]``."""
        p, h = self._pops.shape[:2]
        return self._pops[np.arange(p)[:, None], np.arange(h)[None, :], self._picks]

    def tell(self, fitness: np.ndarray) -> None:
        cand = self.ask()
        cfg = self.config
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != cand.rows.shape or not np.isfinite(f).all():
            raise InputError(f"tell expects finite fitness shaped {cand.rows.shape} "
                             f"(trials, robots), got {np.shape(fitness)}")
        p, h, n = self.team_size, cfg.layout.n_hidden, cfg.subpop_size
        team = f.sum(axis=1)
        fit = credit_neurons(self._picks, f, cfg.credit, n).reshape(p * h, n)

        best = int(np.argmax(team))
        if self._best_fitness is None or team[best] > self._best_fitness + IMPROVEMENT:
            self._best_fitness = float(team[best])
            self._best_team = self._teams()[best].copy()
            self._stagnation = 0
        else:
            self._stagnation += 1

        flat = self._pops.reshape(p * h, n, -1)
        new_pop, bursting = None, False
        if self._stagnation >= cfg.stagnation_generations:
            if p < cfg.max_populations:
                new_pop = grow(self._rng, self._pops, cfg)
                self._stagnation = 0
            elif cfg.delta_on_stagnation_at_max:
                bursting, self._stagnation = True, 0
        if bursting:  # ESP's delta phase replaces breeding for this generation (G8 option)
            b = cfg.breeding
            flat = burst(self._rng, self._burst_centres(flat, fit), n, b.mutation_scale,
                         b.mutation_cap, b.weight_clip)
        else:
            flat = breed(self._rng, flat, fit, cfg.breeding)
        pops = flat.reshape(self._pops.shape)
        self._pops = pops if new_pop is None else np.concatenate([pops, new_pop[None]])
        self._generation += 1
        self._candidates = None
        self._picks = None

    def _burst_centres(self, flat: np.ndarray, fit: np.ndarray) -> np.ndarray:
        """Burst centre of every sub-population: the best team's neuron, or for a population
        younger than that team its sub-population's best-ranked neuron."""
        centres = rank(flat, fit)[:, 0].copy()
        known = self._best_team.reshape(-1, flat.shape[2])
        centres[: len(known)] = known
        return centres

    def best(self) -> Candidate:
        """The best-ever team, one row per robot."""
        if self._best_team is None:
            raise InputError("best() needs at least one tell()")
        team = self._best_team
        return Candidate(self.config.layout.assemble(team), np.arange(team.shape[0]))

    def state_dict(self) -> dict[str, Any]:
        return {
            **self._state_head(), "populations": self._pops.copy(),
            "best_fitness": self._best_fitness,
            "best_team": optional_array(self._best_team, np.float64),
            "stagnation": self._stagnation,
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> CONE2:
        self = cls._from_state_head(state)
        self._pops = np.array(state["populations"], dtype=np.float64)
        best = state["best_fitness"]
        self._best_fitness = None if best is None else float(best)
        self._best_team = optional_array(state["best_team"], np.float64)
        self._stagnation = int(state["stagnation"])
        return self


def credit_neurons(picks: np.ndarray, fitness: np.ndarray, credit: str,
                   subpop_size: int) -> np.ndarray:
    """Neuron fitness ``[P, H, N]`` from the picks ``[T, P, H]`` of a generation and the robots'
    fitness ``[T, P]`` (G3): the mean over the trials a neuron joined of its robot's fitness
    (``individual``) or of the team's sum (``team``), 0 if it joined none."""
    t, p, h = picks.shape
    f = fitness if credit == "individual" else np.broadcast_to(
        fitness.sum(axis=1, keepdims=True), fitness.shape)
    return neuron_fitness(picks.reshape(t, p * h), np.repeat(f, h, axis=1),
                          subpop_size).reshape(p, h, subpop_size)


def grow(rng: np.random.Generator, pops: np.ndarray, config: CONE2Config) -> np.ndarray:
    """A new population (G5): a copy of a uniformly chosen one of ``pops [P, H, N, G]`` with
    every gene mutated with probability ``growth_mutation_rate`` by the G7 noise rule."""
    b = config.breeding
    source = pops[rng.integers(0, pops.shape[0])]
    return mutate_genes(rng, source, config.growth_mutation_rate, b.mutation_scale,
                        b.mutation_cap, b.weight_clip)
