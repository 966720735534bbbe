"""NEAT: NeuroEvolution of Augmenting Topologies, as a task-free ask/tell strategy.

References:
    K. O. Stanley and R. Miikkulainen, "Evolving Neural Networks through Augmenting
    Topologies", Evolutionary Computation 10(2), 2002 (the XOR and pole-balancing settings of
    :meth:`NEATConfig.stanley2002`);
    K. O. Stanley and R. Miikkulainen, "Competitive Coevolution through Evolutionary
    Complexification", JAIR 21, 2004, Appendix A (threshold steering toward a species count);
    K. O. Stanley's NEAT C++ package (``Population::epoch``, ``Species::reproduce``,
    ``Genome::mutate_*``) and its parameter files (``p2nv.ne`` for
    :meth:`NEATConfig.stanley2002_dpnv`), read for the details the papers leave open; where the
    C++ code differs from the papers' text its behaviour is an option (``weight_scheme``,
    ``elitism_by``, the enable mutations);
    the seed paper's Table III and ``docs/decisions.md`` section H
    (:meth:`NEATConfig.paper`).

One generation (``tell``):

1. each species records its champion (the representative for the next speciation) and whether
   it improved; the best genome ever is kept for :meth:`NEAT.best`;
2. offspring are shared among species in proportion to their mean fitness (explicit fitness
   sharing: each member's fitness divided by the species size); a species that has not improved
   for ``dropoff_age`` generations gets none unless it holds the generation's champion;
3. each species keeps its top ``survival_threshold`` as parents, copies its champion unchanged
   when it has more than ``elitism_min_size`` members (or, ``elitism_by="offspring"``, is
   given more than that many offspring), and makes the rest of its offspring by
   mutation only (``mutate_only_prob``) or by crossover (a mate from another species with
   ``interspecies_prob``), mutated unless the mating is ``mate_only_prob``;
4. the offspring are speciated against the representatives (first species with δ < δt, else a
   new species), empty species vanish, and δt is steered toward ``target_species``.

With ``population_dropoff_age`` (NEAT C++'s delta coding), a population whose best fitness has
not risen for that many generations is rebuilt from mutated copies of its two best species'
champions. Genomes and their operators live in :mod:`conevo.algorithms.neat_genome`.

Speed: a generation's crossovers and weight mutations run in one compiled call
(:func:`~conevo.algorithms.neat_genome.breed`), its small random decisions come from one block
of uniforms (:class:`~conevo.algorithms.neat_genome.UniformBuffer`) and are taken for all
children at once (:meth:`NEAT._plan`), and :class:`PhenotypeCache` lays out each network
topology once (compiled) and assembles the batch in one compiled call, so that a generation
costs little more than its evaluation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numba
import numpy as np

from conevo.algorithms.base import (
    Candidate,
    Candidates,
    Strategy,
    make_rng,
    rng_from_state,
    rng_state,
)
from conevo.algorithms.neat_genome import (
    WEIGHT_SCHEMES,
    Genome,
    Innovations,
    UniformBuffer,
    add_link,
    add_node,
    add_sensor,
    assign_species,
    breed,
    compatibility,
    initial_genome,
    pack,
    reenable,
    toggle_enable,
    unpack,
)
from conevo.networks import GraphNets
from conevo.validation import (
    InputError,
    check_bool,
    check_choice,
    check_int,
    check_positive,
    check_probability,
    is_finite,
    is_real,
    require,
)

_PROBABILITIES = (
    "survival_threshold", "mutate_only_prob", "mate_only_prob", "interspecies_prob",
    "mate_multipoint_prob", "keep_disabled_prob", "add_node_prob", "add_link_prob",
    "add_sensor_prob", "recurrent_link_prob", "weight_mutate_prob", "weight_gene_prob",
    "weight_replace_prob", "toggle_enable_prob", "reenable_prob",
)


@dataclass(frozen=True)
class NEATConfig:
    """NEAT's hyper-parameters; the defaults are the seed paper's (use :meth:`paper`).

    Sources of the defaults: T = the seed paper's Table III, H = docs/decisions.md section H,
    J = JAIR 2004 / NEAT C++ defaults, A = an assumption recorded in docs/decisions.md.
    """

    num_inputs: int = 22                  # T: sensor pool (maximum inputs)
    num_outputs: int = 3                  # T: motor outputs
    pop_size: int = 600                   # T
    initial_sensors: int | None = 3       # H2: sensors per initial genome (None: all of them)
    initial_weight_range: float = 1.0     # H2: initial and new-link weights U(-r, r)
    excess_coeff: float = 2.0             # T: c1
    disjoint_coeff: float = 2.0           # T: c2
    weight_coeff: float = 1.0             # T: c3
    compatibility_threshold: float = 6.0  # T: initial δt
    target_species: int | None = 10       # H4/A: δt steered toward this count (None: fixed δt)
    threshold_step: float = 0.3           # T: compatibility modifier
    threshold_min: float = 0.3            # J: floor of the steered δt
    survival_threshold: float = 0.2       # T: top fraction of a species that breeds
    dropoff_age: int = 15                 # T: generations without improvement before drop-off
    population_dropoff_age: int | None = None  # C++ delta coding (None: off; see stanley2002)
    elitism_min_size: int = 5             # J: champion copied when the species is larger
    elitism_by: str = "members"           # J: species size in members ("offspring": C++)
    mutate_only_prob: float = 0.25        # J/A: offspring by mutation without crossover
    mate_only_prob: float = 0.2           # J/A: crossover offspring left unmutated
    interspecies_prob: float = 0.05       # T: mate taken from another species
    mate_multipoint_prob: float = 0.2     # T: random-pick crossover (else weights averaged)
    keep_disabled_prob: float = 0.75      # J: gene disabled in a parent stays disabled
    picked_enabled: bool = False          # J: (C++: a random pick keeps the picked flag too)
    add_node_prob: float = 0.2            # T
    split_choice: str = "uniform"         # H3: link split by add-node ("oldest": NEAT C++)
    add_link_prob: float = 0.2            # A (H3)
    add_sensor_prob: float = 0.2          # T
    recurrent_link_prob: float = 0.05     # T: an add-link attempt looks for a recurrent link
    structural_exclusive: bool = False    # H3: mutations applied together (C++: one of them)
    toggle_enable_prob: float = 0.0       # J: a random gene's enabled flag flipped (off: T)
    reenable_prob: float = 0.0            # J: the oldest disabled gene enabled (off: T)
    weight_mutate_prob: float = 1.0       # H3: genomes whose weights are mutated
    weight_gene_prob: float = 0.05        # T: genes mutated in such a genome
    weight_replace_prob: float = 0.0      # H3: mutated genes replaced instead of perturbed
    weight_scheme: str = "gene"           # H3: every gene alike ("cpp": NEAT C++'s scheme)
    weight_noise: str = "cauchy"          # H3: "cauchy" or "uniform"
    weight_power: float = 0.3             # H3: Cauchy scale (uniform: half-width)
    weight_noise_cap: float | None = 1.0  # H3: Cauchy draws resampled beyond this
    weight_clip: float | None = 1.0       # T: weight range [-1, 1] (None: unbounded)
    slope: float = 4.9                    # H6/J: steepened sigmoid 1/(1+exp(-4.9x))

    def __post_init__(self) -> None:
        owner = "NEATConfig"
        for name in ("num_inputs", "num_outputs", "dropoff_age"):
            check_int(owner, name, getattr(self, name))
        check_int(owner, "pop_size", self.pop_size, 2)
        check_int(owner, "elitism_min_size", self.elitism_min_size, 0)
        for name in ("initial_sensors", "target_species", "population_dropoff_age"):
            if getattr(self, name) is not None:
                check_int(owner, name, getattr(self, name))
        if self.initial_sensors is not None:
            require(self.initial_sensors <= self.num_inputs, owner, "initial_sensors",
                    self.initial_sensors, f"at most num_inputs ({self.num_inputs})")
        for name in _PROBABILITIES:
            check_probability(owner, name, getattr(self, name))
        for name in ("initial_weight_range", "excess_coeff", "disjoint_coeff", "weight_coeff",
                     "threshold_step", "threshold_min", "weight_power", "slope"):
            value = getattr(self, name)
            require(is_finite(value) and value >= 0.0, owner, name, value, "a finite number >= 0")
        check_positive(owner, "compatibility_threshold", self.compatibility_threshold)
        check_choice(owner, "split_choice", self.split_choice, ("uniform", "oldest"))
        check_choice(owner, "weight_noise", self.weight_noise, ("cauchy", "uniform"))
        check_choice(owner, "weight_scheme", self.weight_scheme, WEIGHT_SCHEMES)
        check_choice(owner, "elitism_by", self.elitism_by, ("members", "offspring"))
        if self.weight_noise == "cauchy":
            require(is_real(self.weight_noise_cap) and self.weight_noise_cap > 0.0, owner,
                    "weight_noise_cap", self.weight_noise_cap, "a number > 0 for Cauchy noise")
            require(self.weight_power > 0.0, owner, "weight_power", self.weight_power,
                    "> 0 for Cauchy noise")
        require(self.weight_clip is None or (is_real(self.weight_clip) and self.weight_clip > 0),
                owner, "weight_clip", self.weight_clip, "None or a number > 0")
        for name in ("structural_exclusive", "picked_enabled"):
            check_bool(owner, name, getattr(self, name))

    @classmethod
    def paper(cls, num_inputs: int = 22, num_outputs: int = 3) -> NEATConfig:
        """The seed paper's NEAT (Table III and decisions H1-H7)."""
        return cls(num_inputs=num_inputs, num_outputs=num_outputs)

    @classmethod
    def stanley2002(cls, num_inputs: int, num_outputs: int) -> NEATConfig:
        """Stanley & Miikkulainen 2002 (XOR, pole balancing) and its NEAT C++ ``xor.ne``."""
        return cls(
            num_inputs=num_inputs, num_outputs=num_outputs, pop_size=150,
            initial_sensors=None,              # every input and the bias fully connected
            excess_coeff=1.0, disjoint_coeff=1.0, weight_coeff=0.4,
            compatibility_threshold=3.0, target_species=None,
            population_dropoff_age=20,         # C++: dropoff_age + 5, top two species breed
            interspecies_prob=0.001,
            mate_multipoint_prob=0.6,          # C++ xor.ne: multipoint 0.6, average 0.4
            picked_enabled=True,               # C++ mate_multipoint copies the picked gene
            add_node_prob=0.03, add_link_prob=0.05, add_sensor_prob=0.0,
            split_choice="oldest",             # C++ mutate_add_node
            recurrent_link_prob=0.0,           # C++ xor.ne: recur_only_prob 0
            structural_exclusive=True,         # C++: add node, else add link, else weights
            weight_mutate_prob=0.8, weight_gene_prob=1.0, weight_replace_prob=0.1,
            weight_noise="uniform", weight_power=2.5,  # C++ xor.ne: weight_mut_power 2.5
            weight_noise_cap=None, weight_clip=8.0,  # C++: weights capped at ±8
        )

    @classmethod
    def stanley2002_dpv(cls, num_inputs: int = 6, num_outputs: int = 1) -> NEATConfig:
        """Double pole balancing with velocities: :meth:`stanley2002` with the two values in
        which NEAT C++'s Markovian pole-balancing parameters differ from its XOR ones (as
        goNEAT's copy ``pole2_markov.neat`` lists them): weight-mutation probability 0.9 (the
        paper's text says 80 %) and recurrent links 0.2 of the add-link attempts."""
        return replace(cls.stanley2002(num_inputs, num_outputs), weight_mutate_prob=0.9,
                       recurrent_link_prob=0.2)

    @classmethod
    def stanley2002_dpnv(cls, num_inputs: int = 3, num_outputs: int = 1) -> NEATConfig:
        """Double pole balancing without velocities: the paper's population 1,000, c3 = 3.0,
        δt = 4.0 and add-link 0.3, the rest from NEAT C++'s ``p2nv.ne`` (as goNEAT's copy
        ``p2nv.neat`` lists it): weight power 1.8, survival 0.4, add-node 0.01, recurrent
        links 0.2 of the add-link attempts, toggle-enable 0.1, re-enable 0.05."""
        return replace(
            cls.stanley2002(num_inputs, num_outputs), pop_size=1000,
            weight_coeff=3.0, compatibility_threshold=4.0,   # 2002 text and p2nv.ne
            add_link_prob=0.3,                               # 2002 text and p2nv.ne
            weight_power=1.8,                                # weight_mut_power 1.8
            survival_threshold=0.4,                          # survival_thresh 0.4
            add_node_prob=0.01,                              # mutate_add_node_prob 0.01
            recurrent_link_prob=0.2,                         # recur_only_prob 0.2
            toggle_enable_prob=0.1,                          # mutate_toggle_enable_prob 0.1
            reenable_prob=0.05,                              # mutate_gene_reenable_prob 0.05
        )


@dataclass
class Species:
    """A species: its representative for speciation and its improvement record."""

    id: int
    representative: Genome
    best_fitness: float = -math.inf
    last_improved: int = 0  # generation of the last improvement (or of the founding)


class NEAT(Strategy):
    """NEAT over :class:`GraphNets` (see the module docstring for one generation)."""

    name = "neat"

    def __init__(self, cfg: NEATConfig, seed: int | np.random.Generator = 0) -> None:
        self.cfg = cfg
        self._rng = make_rng(seed)
        self._innovations = Innovations(cfg.num_inputs, cfg.num_outputs)
        self._generation = 0
        self._threshold = float(cfg.compatibility_threshold)
        self._next_species_id = 0
        self._best: Genome | None = None
        self._best_fitness = -math.inf
        self._highest = -math.inf   # population record, for population_dropoff_age
        self._stale = 0             # generations since the record last rose
        self._species: list[Species] = []
        self._species_of = np.zeros(0, np.int64)
        self._packed: dict[str, np.ndarray] | None = None  # pack(population), once made
        self._population = self._initial_population()
        self._speciate(self._population)
        self._phenotypes = PhenotypeCache(cfg.num_inputs, cfg.num_outputs, cfg.slope)
        self._candidates: Candidates | None = None

    # --- the ask/tell interface --------------------------------------------------------------

    def ask(self) -> Candidates:
        if self._candidates is None:
            nets = self._phenotypes.nets(self._population, self._packed)
            self._candidates = Candidates(nets, np.arange(len(self._population))[:, None],
                                          self.species_of)
        return self._candidates

    def tell(self, fitness: np.ndarray) -> None:
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != (len(self._population),) or not np.isfinite(f).all():
            raise InputError(f"fitness must be {len(self._population)} finite values, "
                             f"got shape {f.shape}")
        if f.max() > self._best_fitness:
            self._best_fitness = float(f.max())
            self._best = self._population[int(np.argmax(f))]
        members = self._rank_members(f)
        counts, delta = self._offspring_counts(f, members)
        self._innovations.new_generation()
        self._population = self._reproduce(f, members, counts, delta)
        self._generation += 1
        self._speciate(self._population)
        if self.cfg.target_species is not None:
            self._threshold = steer_threshold(self._threshold, len(self._species),
                                              self.cfg.target_species, self.cfg.threshold_step,
                                              self.cfg.threshold_min)
        self._candidates = None

    def best(self) -> Candidate:
        if self._best is None:
            raise InputError("best() needs at least one tell()")
        return Candidate(GraphNets.from_specs([self._best.spec()], slope=self.cfg.slope),
                         np.zeros(1, np.int64))

    @property
    def generation(self) -> int:
        return self._generation

    @property
    def population(self) -> tuple[Genome, ...]:
        """The genomes of the current generation, in candidate order."""
        return tuple(self._population)

    @property
    def best_genome(self) -> Genome | None:
        return self._best

    @property
    def species_count(self) -> int:
        return len(self._species)

    @property
    def species_of(self) -> np.ndarray:
        """Species id of every genome of the current generation."""
        ids = np.array([s.id for s in self._species], np.int64)
        return ids[self._species_of]

    @property
    def compatibility_threshold(self) -> float:
        return self._threshold

    # --- one generation ----------------------------------------------------------------------

    def _initial_population(self) -> list[Genome]:
        """``pop_size`` initial genomes, each drawing its sensors (if not all) and then its
        weights. With every sensor the genomes differ only in their weights, drawn as one
        block (the same stream) and laid over the first genome's genes."""
        cfg, rng = self.cfg, self._rng
        p, o, r = cfg.num_inputs, cfg.num_outputs, cfg.initial_weight_range
        if cfg.initial_sensors is not None:
            return [initial_genome(p, o, rng.choice(p, cfg.initial_sensors, replace=False), r,
                                   rng) for _ in range(cfg.pop_size)]
        first = initial_genome(p, o, np.arange(p), r, rng)
        weights = rng.uniform(-r, r, (cfg.pop_size - 1, first.size))
        return [first] + [Genome(p, o, first.innov, first.src, first.dst, w, first.enabled)
                          for w in weights]

    def _rank_members(self, f: np.ndarray) -> list[np.ndarray]:
        """Members of each species, fittest first; updates champions and improvement records."""
        order = np.lexsort((-f, self._species_of))
        bounds = np.searchsorted(self._species_of[order], np.arange(len(self._species) + 1))
        members = [order[bounds[s]:bounds[s + 1]] for s in range(len(self._species))]
        for sp, m in zip(self._species, members, strict=True):
            sp.representative = self._population[int(m[0])]
            if f[m[0]] > sp.best_fitness:
                sp.best_fitness = float(f[m[0]])
                sp.last_improved = self._generation
        return members

    def _offspring_counts(self, f: np.ndarray,
                          members: list[np.ndarray]) -> tuple[np.ndarray, bool]:
        """Offspring per species, and whether this generation is a delta-coding one."""
        cfg = self.cfg
        pop = cfg.pop_size
        champion = int(np.argmax(f))
        if f.max() > self._highest:
            self._highest, self._stale = float(f.max()), 0
        else:
            self._stale += 1
        if cfg.population_dropoff_age is not None and self._stale >= cfg.population_dropoff_age:
            # NEAT C++'s delta coding: the two best species get half the population each, as
            # mutated copies of their champions
            self._stale = 0
            top = np.argsort([-f[m[0]] for m in members], kind="stable")[:2]
            counts = np.zeros(len(members), np.int64)
            counts[top] = [pop - pop // 2, pop // 2] if top.size == 2 else [pop]
            for s in top:
                self._species[s].last_improved = self._generation
            return counts, True
        shifted = f - f.min() if f.min() < 0.0 else f
        mean = np.array([shifted[m].mean() for m in members])
        eligible = eligible_species(np.array([sp.last_improved for sp in self._species]),
                                    self._generation, cfg.dropoff_age,
                                    int(self._species_of[champion]))
        return offspring_counts(mean, eligible, pop), False

    def _reproduce(self, f: np.ndarray, members: list[np.ndarray], counts: np.ndarray,
                   delta: bool) -> list[Genome]:
        """The next generation: each species' elite, then its planned offspring, bred in one
        compiled call (crossover, weights) and then grown (structural mutations). In a
        delta-coding generation the offspring are the champion and copies of it with mutated
        weights (80%, or always without add-link) or an added link (NEAT C++).

        Child ``k`` of the generation (in species order, each species' elite first) is
        decided by row ``k`` of one block of uniforms (an elite's row goes unused)."""
        cfg, pop = self.cfg, self._population
        rng = UniformBuffer(self._rng)
        width = 12 if cfg.toggle_enable_prob or cfg.reenable_prob else 10
        total = int(counts.sum())
        u = rng.random(width * total).reshape(-1, width)
        sizes = np.array([m.shape[0] for m in members], np.int64)
        champions = np.array([int(m[0]) for m in members], np.int64)
        ranked = counts if cfg.elitism_by == "offspring" else sizes
        elite = (counts > 0) & (delta | (ranked > cfg.elitism_min_size))
        first = np.cumsum(counts) - counts            # each species' first child
        children: list[Genome] = [pop[0]] * total     # placeholders, filled below
        for s in np.flatnonzero(elite).tolist():
            children[int(first[s])] = pop[int(champions[s])]
        bred = counts - elite
        species = np.repeat(np.arange(len(members)), bred)
        slots = np.repeat(first + elite, bred) + (np.arange(species.shape[0])
                                                  - np.repeat(np.cumsum(bred) - bred, bred))
        if not slots.size:
            return children
        rows = u[slots]
        if delta:
            perturb = (rows[:, 9] < 0.8) | (cfg.add_link_prob == 0.0)
            plan = (champions[species], np.full(slots.shape[0], -1, np.int64),
                    np.zeros(slots.shape[0], np.int64), np.zeros(slots.shape[0], np.bool_),
                    perturb, [() if p else ("link",) for p in perturb.tolist()])
        else:
            plan = self._plan(f, members, sizes, champions, species, rows)
        for slot, ops, g in zip(slots.tolist(), plan[5], self._breed(*plan[:5], rng),
                                strict=True):
            children[slot] = self._grow(g, ops, rng) if ops else g
        return children

    def _plan(self, f: np.ndarray, members: list[np.ndarray], sizes: np.ndarray,
              champions: np.ndarray, species: np.ndarray, u: np.ndarray) -> tuple:
        """``(mom, dad or -1, better, average, perturb weights, other mutations)`` of the
        children of species ``species [n]``, decided by their rows of uniforms ``u [n, 10]``
        (12 with the enable mutations): mutation only (``u0``), else a mate from another
        species (``u2``, its champion) or the pool (``u3``); mom from the pool (``u1``); weights
        averaged (``u4``); left unmutated (``u5``); add node, sensor, link, weights (``u6`` ..
        ``u9``); toggle, re-enable (``u10``, ``u11``)."""
        cfg, pop = self.cfg, self._population
        n_pool = survivors(sizes, cfg.survival_threshold)
        pools = np.concatenate([m[:k] for m, k in zip(members, n_pool.tolist(), strict=True)])
        pool_start = np.cumsum(n_pool) - n_pool
        pool, start = n_pool[species], pool_start[species]
        mom = pools[start + (u[:, 1] * pool).astype(np.int64)]
        cross = ~((u[:, 0] < cfg.mutate_only_prob) | (pool == 1))
        other = (u[:, 3] * (len(members) - 1)).astype(np.int64)
        outside = champions[other + (other >= species)] if len(members) > 1 else mom
        inside = pools[start + (u[:, 3] * pool).astype(np.int64)]
        away = (u[:, 2] < cfg.interspecies_prob) & (len(members) > 1)
        dad = np.where(cross, np.where(away, outside, inside), -1)
        mate = np.where(cross, dad, mom)
        better = np.where(cross, np.sign(f[mom] - f[mate]).astype(np.int64), 0)
        average = cross & (u[:, 4] >= cfg.mate_multipoint_prob)
        mutate = ~cross | (u[:, 5] >= cfg.mate_only_prob) | (mom == dad)
        for k in np.flatnonzero(~mutate).tolist():   # identical parents always mutate (C++)
            mutate[k] = compatibility(pop[mom[k]], pop[dad[k]], cfg.excess_coeff,
                                      cfg.disjoint_coeff, cfg.weight_coeff) == 0.0
        names = ["node", "sensor", "link", "toggle", "reenable"]
        probs = [cfg.add_node_prob, cfg.add_sensor_prob, cfg.add_link_prob,
                 cfg.toggle_enable_prob, cfg.reenable_prob]
        hit = {op: mutate & (u[:, col] < p) for op, col, p in zip(
            names, (6, 7, 8, 10, 11), probs, strict=True) if col < u.shape[1]}
        weights = mutate & (u[:, 9] < cfg.weight_mutate_prob)
        if cfg.structural_exclusive:  # NEAT C++: add node, else add sensor, else add link,
            taken = np.zeros(mom.shape[0], np.bool_)   # else weights, toggle and re-enable
            for op in ("node", "sensor", "link"):
                hit[op] &= ~taken
                taken |= hit[op]
            weights &= ~taken
            for op in ("toggle", "reenable"):
                if op in hit:
                    hit[op] &= ~taken
        order = [op for op in ("sensor", "node", "link", "toggle", "reenable") if op in hit]
        ops: list[tuple[str, ...]] = [()] * mom.shape[0]
        for k in np.flatnonzero(np.any([hit[op] for op in order], axis=0)).tolist():
            ops[k] = tuple(op for op in order if hit[op][k])
        return mom, dad, better, average, weights, ops

    def _breed(self, mom: np.ndarray, dad: np.ndarray, better: np.ndarray, average: np.ndarray,
               perturb: np.ndarray, rng: UniformBuffer) -> list[Genome]:
        """Crossover (``dad >= 0``) and weight mutation (``perturb``) of every planned child,
        in one :func:`breed` call."""
        cfg = self.cfg
        packed = self._packed if self._packed is not None else pack(self._population)
        sizes = np.diff(packed["start"])
        n_u = 5 * int((sizes[mom] + np.where(dad >= 0, sizes[dad], 0)).sum())
        cpp = cfg.weight_scheme == "cpp"
        severe = rng.random(mom.shape[0]) < 0.5 if cpp else np.zeros(mom.shape[0], np.bool_)
        innov, src, dst, weight, enabled, start = breed(
            packed["innov"], packed["src"], packed["dst"], packed["weight"], packed["enabled"],
            packed["start"], mom.astype(np.int64), dad.astype(np.int64),
            better.astype(np.int64), average.astype(np.bool_), perturb.astype(np.bool_), severe,
            cfg.keep_disabled_prob, cfg.picked_enabled, cfg.weight_gene_prob,
            cfg.weight_replace_prob, cfg.weight_noise == "cauchy", cfg.weight_power,
            np.inf if cfg.weight_noise_cap is None else cfg.weight_noise_cap,
            np.inf if cfg.weight_clip is None else cfg.weight_clip, cpp, rng.random(n_u))
        p, o = cfg.num_inputs, cfg.num_outputs
        bounds = start.tolist()
        return [Genome(p, o, innov[a:b], src[a:b], dst[a:b], weight[a:b], enabled[a:b])
                for a, b in zip(bounds[:-1], bounds[1:], strict=True)]

    def _grow(self, g: Genome, ops: tuple[str, ...], rng: UniformBuffer) -> Genome:
        """Apply the structural and enable mutations ``ops`` in order."""
        cfg, inn = self.cfg, self._innovations
        r = cfg.initial_weight_range
        for op in ops:
            if op == "sensor":
                g = add_sensor(g, r, inn, rng)
            elif op == "node":
                g = add_node(g, cfg.split_choice, inn, rng)
            elif op == "link":
                g = add_link(g, cfg.recurrent_link_prob, r, inn, rng)
            elif op == "toggle":
                g = toggle_enable(g, rng)
            else:
                g = reenable(g)
        return g

    def _speciate(self, genomes: list[Genome]) -> None:
        """Assign ``genomes`` to species; empty species vanish, new ones get fresh ids."""
        cfg = self.cfg
        reps = [sp.representative for sp in self._species]
        self._packed = pack(genomes)
        index = speciate(genomes, reps, cfg.excess_coeff, cfg.disjoint_coeff, cfg.weight_coeff,
                         self._threshold, self._packed)
        used = np.unique(index)
        species = []
        for k in used.tolist():
            if k < len(reps):
                species.append(self._species[k])
            else:
                founder = genomes[int(np.argmax(index == k))]
                species.append(Species(self._next_species_id, founder,
                                       last_improved=self._generation))
                self._next_species_id += 1
        self._species = species
        self._species_of = np.searchsorted(used, index)

    # --- checkpoints -------------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """JSON values plus NumPy arrays (the genomes, under dotted keys)."""
        state: dict[str, Any] = {
            "name": self.name,
            "config": asdict(self.cfg),
            "rng": rng_state(self._rng),
            "generation": self._generation,
            "compatibility_threshold": self._threshold,
            "next_innovation": self._innovations.next_innov,
            "next_node": self._innovations.next_node,
            "next_species_id": self._next_species_id,
            "best_fitness": None if self._best is None else self._best_fitness,
            "population_record": None if self._highest == -math.inf else self._highest,
            "population_stale": self._stale,
            "species_of": self._species_of.copy(),
            "species.id": np.array([s.id for s in self._species], np.int64),
            "species.best_fitness": np.array([s.best_fitness for s in self._species]),
            "species.last_improved": np.array([s.last_improved for s in self._species], np.int64),
        }
        groups = {"population": self._population,
                  "species.representative": [s.representative for s in self._species],
                  "best": [] if self._best is None else [self._best]}
        for prefix, genomes in groups.items():
            state.update({f"{prefix}.{k}": v for k, v in pack(genomes).items()})
        return state

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> NEAT:
        if state.get("name") != cls.name:
            raise InputError(f"not a NEAT state (name {state.get('name')!r})")
        known = {f.name for f in fields(NEATConfig)}
        cfg = NEATConfig(**{k: v for k, v in state["config"].items() if k in known})
        self = cls.__new__(cls)
        self.cfg = cfg
        self._rng = rng_from_state(state["rng"])
        self._innovations = Innovations(cfg.num_inputs, cfg.num_outputs,
                                        int(state["next_innovation"]), int(state["next_node"]))
        self._generation = int(state["generation"])
        self._threshold = float(state["compatibility_threshold"])
        self._next_species_id = int(state["next_species_id"])

        def genomes(prefix: str) -> list[Genome]:
            arrays = {k[len(prefix) + 1:]: v for k, v in state.items()
                      if k.startswith(prefix + ".")}
            return unpack(arrays, cfg.num_inputs, cfg.num_outputs)

        best = genomes("best")
        self._best = best[0] if best else None
        self._best_fitness = -math.inf if self._best is None else float(state["best_fitness"])
        record = state["population_record"]
        self._highest = -math.inf if record is None else float(record)
        self._stale = int(state["population_stale"])
        self._population = genomes("population")
        self._species = [
            Species(int(i), rep, float(b), int(t)) for i, rep, b, t in zip(
                state["species.id"], genomes("species.representative"),
                state["species.best_fitness"], state["species.last_improved"], strict=True)]
        self._species_of = np.asarray(state["species_of"], np.int64).copy()
        self._phenotypes = PhenotypeCache(cfg.num_inputs, cfg.num_outputs, cfg.slope)
        self._packed = None
        if self._species_of.shape != (len(self._population),) or (
                self._species_of.size and self._species_of.max() >= len(self._species)):
            raise InputError("NEAT state: species_of does not match the population")
        self._candidates = None
        return self


class PhenotypeCache:
    """The networks of genomes as one :class:`GraphNets` batch, packed once per topology.

    A genome's packed network depends on its weights only through ``in_w``: the evaluation
    order and the link layout are those of its topology, the set of its enabled innovation
    numbers (each number always names the same link). A new topology is laid out once by
    :func:`topology_layout` (compiled, the layout of :meth:`GraphNets.from_specs`), which also
    maps its enabled genes to their link slots; every later genome of that topology only
    scatters its weights. Topologies absent from the last batch are forgotten.
    """

    def __init__(self, num_inputs: int, num_outputs: int, slope: float) -> None:
        self.num_inputs, self.num_outputs, self.slope = num_inputs, num_outputs, slope
        self._layouts: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    def nets(self, genomes: list[Genome],
             packed: dict[str, np.ndarray] | None = None) -> GraphNets:
        """The batch that ``GraphNets.from_specs([g.spec() for g in genomes])`` would give
        (``packed`` is ``pack(genomes)`` when the caller has it already)."""
        packed = pack(genomes) if packed is None else packed
        on = packed["enabled"]
        bounds = np.concatenate([[0], np.cumsum(on)])[packed["start"]]  # enabled genes
        innov_on = packed["innov"][on]
        keys = [innov_on[a:b].tobytes() for a, b in zip(bounds[:-1].tolist(), bounds[1:].tolist(),
                                                       strict=True)]
        used: dict[bytes, int] = {}
        layouts = []
        topo = np.empty(len(genomes), np.int64)
        for k, key in enumerate(keys):
            if key not in used:
                used[key] = len(layouts)
                layout = self._layouts.get(key)
                if layout is None:
                    g = genomes[k]
                    layout = topology_layout(g.src[g.enabled], g.dst[g.enabled],
                                             self.num_inputs, self.num_outputs)
                layouts.append(layout)
            topo[k] = used[key]
        self._layouts = {key: layouts[t] for key, t in used.items()}
        flat = [np.concatenate([lay[i] for lay in layouts]) for i in range(4)]
        starts = [np.concatenate([[0], np.cumsum([lay[i].shape[0] for lay in layouts])])
                  for i in (0, 2)]
        order, n_compute, in_start, in_src, in_w = assemble(
            topo, flat[0], starts[0], flat[1], flat[2], starts[1], flat[3], packed["weight"][on],
            bounds)
        n_slots = self.num_inputs + 1 + int(n_compute.max())
        return GraphNets(self.num_inputs, self.num_outputs, order, n_compute, in_start, in_src,
                         in_w, n_slots, self.slope)


@numba.njit(cache=True)
def assemble(topo, order, order_start, in_start, in_src, link_start, slot, weight, weight_start):
    """A batch's padded arrays ``(order, n_compute, in_start, in_src, in_w)`` from the
    layouts of its topologies, concatenated (topology t: ``order_start[t] ..`` of ``order``,
    ``order_start[t] + t ..`` of ``in_start``, ``link_start[t] ..`` of ``in_src`` and ``slot``),
    ``topo [n]`` the topology of each network and ``weight`` its enabled weights in gene order
    (network k: ``weight_start[k] .. weight_start[k + 1]``)."""
    n = topo.shape[0]
    c_max, l_max = 1, 1
    for k in range(n):
        t = topo[k]
        c_max = max(c_max, order_start[t + 1] - order_start[t])
        l_max = max(l_max, link_start[t + 1] - link_start[t])
    out_order = np.zeros((n, c_max), np.int32)
    n_compute = np.zeros(n, np.int32)
    out_start = np.zeros((n, c_max + 1), np.int32)
    out_src = np.zeros((n, l_max), np.int32)
    out_w = np.zeros((n, l_max))
    for k in range(n):
        t = topo[k]
        o0, c = order_start[t], order_start[t + 1] - order_start[t]
        l0, m = link_start[t], link_start[t + 1] - link_start[t]
        n_compute[k] = c
        out_order[k, :c] = order[o0:o0 + c]
        out_start[k, :c + 1] = in_start[o0 + t:o0 + t + c + 1]
        out_start[k, c + 1:] = m
        out_src[k, :m] = in_src[l0:l0 + m]
        w0 = weight_start[k]
        for e in range(m):
            out_w[k, slot[l0 + e]] = weight[w0 + e]
    return out_order, n_compute, out_start, out_src, out_w


@numba.njit(cache=True)
def topology_layout(src, dst, n_inputs, n_outputs):
    """The layout that :meth:`GraphNets.from_specs` gives the network of links ``src -> dst``
    (node ids): ``(order [C], in_start [C + 1], in_src [L], slot [L])``, slot ``e`` being the
    place of link ``e`` in ``in_src``.

    As there: hidden ids take the slots after the outputs in increasing order; each node's
    links are ordered by source slot; the evaluation order is Kahn's algorithm over the links
    between compute nodes (self-loops aside) taking the smallest ready slot first, and when a
    cycle leaves none ready, releasing the smallest slot not yet placed
    (:func:`conevo.networks.graph.evaluation_order`).
    """
    first = n_inputs + 1
    first_hidden = first + n_outputs
    n = src.shape[0]
    ends = np.concatenate((src, dst))
    hidden = np.unique(ends[ends >= first_hidden])
    n_compute = n_outputs + hidden.shape[0]
    s_slot = np.empty(n, np.int64)
    d_slot = np.empty(n, np.int64)
    for e in range(n):
        s_slot[e] = src[e] if src[e] < first_hidden else \
            first_hidden + np.searchsorted(hidden, src[e])
        d_slot[e] = dst[e] if dst[e] < first_hidden else \
            first_hidden + np.searchsorted(hidden, dst[e])
    indeg = np.zeros(n_compute, np.int64)
    for e in range(n):
        if s_slot[e] >= first and s_slot[e] != d_slot[e]:
            indeg[d_slot[e] - first] += 1
    done = np.zeros(n_compute, np.bool_)
    order = np.empty(n_compute, np.int32)
    for placed in range(n_compute):
        c = -1
        for k in range(n_compute):
            if not done[k] and indeg[k] == 0:
                c = k
                break
        if c < 0:  # a cycle: its smallest slot goes first, its back links read the past
            for k in range(n_compute):
                if not done[k]:
                    c = k
                    break
        done[c] = True
        order[placed] = first + c
        for e in range(n):
            d = d_slot[e] - first
            if s_slot[e] == first + c and d != c and not done[d]:
                indeg[d] -= 1
    key = s_slot * (first_hidden + hidden.shape[0]) + d_slot
    by_source = np.argsort(key, kind="mergesort")
    in_start = np.empty(n_compute + 1, np.int32)
    in_src = np.empty(n, np.int32)
    slot = np.empty(n, np.int64)
    pos = 0
    for placed in range(n_compute):
        in_start[placed] = pos
        for e in by_source:
            if d_slot[e] == order[placed]:
                in_src[pos] = s_slot[e]
                slot[e] = pos
                pos += 1
    in_start[n_compute] = pos
    return order, in_start, in_src, slot


# --- speciation and reproduction, pure ---------------------------------------------------------

def speciate(genomes: list[Genome], reps: list[Genome], c_excess: float, c_disjoint: float,
             c_weight: float, threshold: float,
             packed: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """Species index of each genome: the first representative with δ < threshold, in order;
    a genome that fits none founds species ``len(reps), len(reps)+1, ...`` and represents it.
    ``packed`` is ``pack(genomes)`` when the caller has it already.
    """
    g = pack(genomes, ("innov", "weight")) if packed is None else packed
    r = pack(reps, ("innov", "weight"))
    start = np.concatenate([r["start"], g["start"][1:] + r["start"][-1]])
    return assign_species(np.concatenate([r["innov"], g["innov"]]),
                          np.concatenate([r["weight"], g["weight"]]), start,
                          np.arange(len(reps), dtype=np.int64), c_excess, c_disjoint, c_weight,
                          threshold)


def steer_threshold(threshold: float, n_species: int, target: int, step: float,
                    floor: float) -> float:
    """JAIR's dynamic δt: raise it when there are too many species, lower it when too few."""
    if n_species > target:
        return threshold + step
    if n_species < target:
        return max(threshold - step, floor)
    return threshold


def eligible_species(last_improved: np.ndarray, generation: int, dropoff_age: int,
                     champion_species: int) -> np.ndarray:
    """Species allowed to breed: those that improved in the last ``dropoff_age`` generations,
    and the one holding the generation's champion (decisions H5)."""
    eligible = generation - np.asarray(last_improved) < dropoff_age
    eligible[champion_species] = True
    return eligible


def offspring_counts(mean_fitness: np.ndarray, eligible: np.ndarray, total: int) -> np.ndarray:
    """Offspring per species, proportional to the mean fitness of the eligible species.

    A species' summed shared fitness is its mean fitness (each member's fitness divided by the
    species size). Counts are rounded by largest remainder (ties to the earlier species) so
    they add up to ``total``; if no eligible species has fitness above zero, they share by count.
    """
    share = np.where(eligible, np.asarray(mean_fitness, np.float64), 0.0)
    if share.sum() <= 0.0:
        share = np.asarray(eligible, np.float64)
    if share.sum() <= 0.0:
        share = np.ones(share.shape[0])
    exact = share / share.sum() * total
    counts = np.floor(exact).astype(np.int64)
    rest = total - int(counts.sum())
    counts[np.argsort(-(exact - counts), kind="stable")[:rest]] += 1
    return counts


def survivors(sizes: np.ndarray, threshold: float) -> np.ndarray:
    """Parents kept in species of ``sizes`` members: floor(threshold·size) + 1, as NEAT C++."""
    sizes = np.asarray(sizes, np.int64)
    return np.minimum(sizes, np.floor(threshold * sizes).astype(np.int64) + 1)
