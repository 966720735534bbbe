"""NEAT: NeuroEvolution of Augmenting Topologies, as a task-free ask/tell strategy.

References:
    K. O. Stanley and R. Miikkulainen, "Evolving Neural Networks through Augmenting
    Topologies", Evolutionary Computation 10(2), 2002 (the XOR and pole-balancing settings of
    :meth:`NEATConfig.stanley2002`);
    K. O. Stanley and R. Miikkulainen, "Competitive Coevolution through Evolutionary
    Complexification", JAIR 21, 2004, Appendix A (threshold steering toward a species count);
    K. O. Stanley's NEAT C++ package (``Population::epoch``, ``Species::reproduce``), read for
    the details the papers leave open;
    the seed paper's Table III and ``shared/spec/decisions.md`` section H
    (:meth:`NEATConfig.paper`).

One generation (``tell``):

1. each species records its champion (the representative for the next speciation) and whether
   it improved; the best genome ever is kept for :meth:`NEAT.best`;
2. offspring are shared among species in proportion to their mean fitness (explicit fitness
   sharing: each member's fitness divided by the species size); a species that has not improved
   for ``dropoff_age`` generations gets none unless it holds the generation's champion;
3. each species keeps its top ``survival_threshold`` as parents, copies its champion unchanged
   when it has more than ``elitism_min_size`` members, and makes the rest of its offspring by
   mutation only (``mutate_only_prob``) or by crossover (a mate from another species with
   ``interspecies_prob``), mutated unless the mating is ``mate_only_prob``;
4. the offspring are speciated against the representatives (first species with δ < δt, else a
   new species), empty species vanish, and δt is steered toward ``target_species``.

With ``population_dropoff_age`` (NEAT C++'s delta coding), a population whose best fitness has
not risen for that many generations is rebuilt from mutated copies of its two best species'
champions. Genomes and their operators live in :mod:`conevo.algorithms.neat_genome`.

Speed: a generation's crossovers and weight mutations run in one compiled call
(:func:`~conevo.algorithms.neat_genome.breed`), its small random decisions come from one block
of uniforms (:class:`~conevo.algorithms.neat_genome.UniformBuffer`), and :class:`PhenotypeCache`
packs each network topology once, so that a generation costs little more than its evaluation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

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

_PROBABILITIES = (
    "survival_threshold", "mutate_only_prob", "mate_only_prob", "interspecies_prob",
    "mate_multipoint_prob", "keep_disabled_prob", "add_node_prob", "add_link_prob",
    "add_sensor_prob", "recurrent_link_prob", "weight_mutate_prob", "weight_gene_prob",
    "weight_replace_prob", "toggle_enable_prob", "reenable_prob",
)


@dataclass(frozen=True)
class NEATConfig:
    """NEAT's hyper-parameters; the defaults are the seed paper's (use :meth:`paper`).

    Sources of the defaults: T = the seed paper's Table III, H = decisions.md section H,
    J = JAIR 2004 / NEAT C++ defaults, A = an assumption recorded in decisions.md.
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
    elitism_by: str = "members"           # J: ... has more members ("offspring": C++)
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
    toggle_enable_prob: float = 0.0       # C++: a random gene's enabled flag flipped
    reenable_prob: float = 0.0            # C++: the oldest disabled gene enabled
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
        def check(ok: bool, name: str, what: str) -> None:
            if not ok:
                raise ValueError(f"NEATConfig.{name} {what}, got {getattr(self, name)!r}")

        for name in ("num_inputs", "num_outputs", "dropoff_age"):
            check(_is_int(getattr(self, name)) and getattr(self, name) >= 1, name,
                  "must be a positive integer")
        check(_is_int(self.pop_size) and self.pop_size >= 2, "pop_size",
              "must be an integer >= 2")
        check(_is_int(self.elitism_min_size) and self.elitism_min_size >= 0, "elitism_min_size",
              "must be a non-negative integer")
        for name in ("initial_sensors", "target_species", "population_dropoff_age"):
            value = getattr(self, name)
            check(value is None or (_is_int(value) and value >= 1), name,
                  "must be None or a positive integer")
        if self.initial_sensors is not None:
            check(self.initial_sensors <= self.num_inputs, "initial_sensors",
                  f"must be at most num_inputs ({self.num_inputs})")
        for name in _PROBABILITIES:
            value = getattr(self, name)
            check(_is_real(value) and 0.0 <= value <= 1.0, name, "must be a probability in [0, 1]")
        for name in ("initial_weight_range", "excess_coeff", "disjoint_coeff", "weight_coeff",
                     "threshold_step", "threshold_min", "weight_power", "slope"):
            value = getattr(self, name)
            check(_is_real(value) and value >= 0.0 and math.isfinite(value), name,
                  "must be a finite number >= 0")
        check(_is_real(self.compatibility_threshold) and self.compatibility_threshold > 0.0
              and math.isfinite(self.compatibility_threshold),
              "compatibility_threshold", "must be a finite number > 0")
        check(self.split_choice in ("uniform", "oldest"), "split_choice",
              "must be 'uniform' or 'oldest'")
        check(self.weight_noise in ("cauchy", "uniform"), "weight_noise",
              "must be 'cauchy' or 'uniform'")
        check(self.weight_scheme in WEIGHT_SCHEMES, "weight_scheme",
              "must be " + " or ".join(repr(x) for x in WEIGHT_SCHEMES))
        check(self.elitism_by in ("members", "offspring"), "elitism_by",
              "must be 'members' or 'offspring'")
        check(self.weight_noise == "uniform" or (_is_real(self.weight_noise_cap)
                                                 and self.weight_noise_cap > 0.0),
              "weight_noise_cap", "must be a number > 0 for Cauchy noise")
        check(self.weight_noise == "uniform" or self.weight_power > 0.0, "weight_power",
              "must be > 0 for Cauchy noise")
        check(self.weight_clip is None or (_is_real(self.weight_clip) and self.weight_clip > 0),
              "weight_clip", "must be None or a number > 0")
        for name in ("structural_exclusive", "picked_enabled"):
            check(isinstance(getattr(self, name), bool), name, "must be a bool")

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
        """Double pole balancing with velocities: :meth:`stanley2002` with the weight-mutation
        probability 0.9 of NEAT C++'s Markovian pole-balancing parameters (the paper's text
        says 80 %; goNEAT's copy ``pole2_markov.neat``: ``mutate_link_weights_prob 0.9``)."""
        return replace(cls.stanley2002(num_inputs, num_outputs), weight_mutate_prob=0.9)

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


def _is_int(x: Any) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool)


def _is_real(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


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
        self._population = [self._initial_genome() for _ in range(cfg.pop_size)]
        self._speciate(self._population)
        self._phenotypes = PhenotypeCache(cfg.num_inputs, cfg.num_outputs, cfg.slope)
        self._candidates: Candidates | None = None

    # --- the ask/tell interface --------------------------------------------------------------

    def ask(self) -> Candidates:
        if self._candidates is None:
            nets = self._phenotypes.nets(self._population)
            self._candidates = Candidates(nets, np.arange(len(self._population))[:, None],
                                          self.species_of)
        return self._candidates

    def tell(self, fitness: np.ndarray) -> None:
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != (len(self._population),) or not np.isfinite(f).all():
            raise ValueError(f"fitness must be {len(self._population)} finite values, "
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
            raise ValueError("best() needs at least one tell()")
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

    def _initial_genome(self) -> Genome:
        cfg = self.cfg
        if cfg.initial_sensors is None:
            sensors = np.arange(cfg.num_inputs)
        else:
            sensors = self._rng.choice(cfg.num_inputs, cfg.initial_sensors, replace=False)
        return initial_genome(cfg.num_inputs, cfg.num_outputs, sensors,
                              cfg.initial_weight_range, self._rng)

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
        weights (80%, or always without add-link) or an added link (NEAT C++)."""
        cfg, pop = self.cfg, self._population
        rng = UniformBuffer(self._rng)
        width = 12 if cfg.toggle_enable_prob or cfg.reenable_prob else 10
        draws = rng.random(width * int(counts.sum())).reshape(-1, width).tolist()
        children: list[Genome] = []
        plans: list[tuple] = []
        slots: list[int] = []
        for s, count in enumerate(counts.tolist()):
            m = members[s]
            pool = m[:survivors(m.shape[0], cfg.survival_threshold)]
            size = count if cfg.elitism_by == "offspring" else m.shape[0]
            if count and (delta or size > cfg.elitism_min_size):
                children.append(pop[int(m[0])])
                count -= 1
            for _ in range(count):
                u = draws[len(children)]
                slots.append(len(children))
                if delta:
                    clone_weights = u[9] < 0.8 or cfg.add_link_prob == 0.0
                    plans.append((int(m[0]), -1, 0, False, clone_weights,
                                  () if clone_weights else ("link",)))
                else:
                    plans.append(self._plan(f, members, s, pool, u))
                children.append(pop[0])  # placeholder, bred below
        if plans:
            bred = self._breed(plans, rng)
            for slot, plan, g in zip(slots, plans, bred, strict=True):
                children[slot] = self._grow(g, plan[5], rng)
        return children

    def _plan(self, f: np.ndarray, members: list[np.ndarray], s: int, pool: np.ndarray,
              u: list[float]) -> tuple[int, int, int, bool, bool, tuple[str, ...]]:
        """``(mom, dad or -1, better, average, perturb weights, other mutations)`` of one
        child of species ``s``, decided by its draws ``u`` (ten, or twelve when the enable
        mutations are on)."""
        cfg, pop = self.cfg, self._population
        mom = int(pool[int(u[1] * pool.shape[0])])
        dad, better, average, mutate = -1, 0, False, True
        if not (u[0] < cfg.mutate_only_prob or pool.shape[0] == 1):
            if u[2] < cfg.interspecies_prob and len(members) > 1:
                other = int(u[3] * (len(members) - 1))
                dad = int(members[other + (other >= s)][0])
            else:
                dad = int(pool[int(u[3] * pool.shape[0])])
            better = 1 if f[mom] > f[dad] else (-1 if f[dad] > f[mom] else 0)
            average = u[4] >= cfg.mate_multipoint_prob
            mutate = (u[5] >= cfg.mate_only_prob or mom == dad
                      or compatibility(pop[mom], pop[dad], cfg.excess_coeff, cfg.disjoint_coeff,
                                       cfg.weight_coeff) == 0.0)
        if not mutate:
            return mom, dad, better, average, False, ()
        node, sensor, link, weights = (u[6] < cfg.add_node_prob, u[7] < cfg.add_sensor_prob,
                                       u[8] < cfg.add_link_prob, u[9] < cfg.weight_mutate_prob)
        enable = () if len(u) == 10 else tuple(
            op for op, on in (("toggle", u[10] < cfg.toggle_enable_prob),
                              ("reenable", u[11] < cfg.reenable_prob)) if on)
        if cfg.structural_exclusive:  # NEAT C++: add node, else add sensor, else add link,
            if node:                  # else weights, toggle and re-enable
                return mom, dad, better, average, False, ("node",)
            if sensor:
                return mom, dad, better, average, False, ("sensor",)
            if link:
                return mom, dad, better, average, False, ("link",)
            return mom, dad, better, average, weights, enable
        ops = tuple(op for op, on in (("sensor", sensor), ("node", node), ("link", link)) if on)
        return mom, dad, better, average, weights, ops + enable

    def _breed(self, plans: list[tuple], rng: UniformBuffer) -> list[Genome]:
        """Crossover and weight mutation of every planned child (one :func:`breed` call)."""
        cfg = self.cfg
        packed = self._packed if self._packed is not None else pack(self._population)
        mom, dad, better, average, perturb = (np.array(col) for col in list(zip(*plans))[:5])
        sizes = np.diff(packed["start"])
        n_u = 5 * int((sizes[mom] + np.where(dad >= 0, sizes[dad], 0)).sum())
        cpp = cfg.weight_scheme == "cpp"
        severe = rng.random(len(plans)) < 0.5 if cpp else np.zeros(len(plans), np.bool_)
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
            raise ValueError(f"not a NEAT state (name {state.get('name')!r})")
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
            raise ValueError("NEAT state: species_of does not match the population")
        self._candidates = None
        return self


class PhenotypeCache:
    """The networks of genomes as one :class:`GraphNets` batch, packed once per topology.

    A genome's packed network depends on its weights only through ``in_w``: the evaluation
    order and the link layout are those of its topology, the set of its enabled innovation
    numbers (each number always names the same link). A new topology is packed by
    :meth:`GraphNets.from_specs` with marker weights 1, 2, ..., whose places in ``in_w`` map
    the enabled genes to their link slots; every later genome of that topology only scatters
    its weights. Topologies absent from the last batch are forgotten.
    """

    def __init__(self, num_inputs: int, num_outputs: int, slope: float) -> None:
        self.num_inputs, self.num_outputs, self.slope = num_inputs, num_outputs, slope
        self._layouts: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    def _layouts_of(self, genomes: list[Genome]) -> list[tuple]:
        """``(order, in_start, in_src, slot of each enabled gene)`` of each genome's topology,
        packed in one :meth:`GraphNets.from_specs` call with marker weights."""
        specs = []
        for g in genomes:
            on = g.enabled
            markers = np.arange(1.0, on.sum() + 1.0)
            specs.append(Genome(g.num_inputs, g.num_outputs, g.innov[on], g.src[on], g.dst[on],
                                markers, np.ones(markers.shape[0], np.bool_)).spec())
        packed = GraphNets.from_specs(specs, slope=self.slope)
        layouts = []
        for k in range(len(genomes)):
            n_compute = int(packed.n_compute[k])
            n_links = int(packed.in_start[k, n_compute])
            slot = np.empty(n_links, np.int64)
            slot[packed.in_w[k, :n_links].astype(np.int64) - 1] = np.arange(n_links)
            layouts.append((packed.order[k, :n_compute].copy(),
                            packed.in_start[k, :n_compute + 1].copy(),
                            packed.in_src[k, :n_links].copy(), slot))
        return layouts

    def nets(self, genomes: list[Genome]) -> GraphNets:
        """The batch that ``GraphNets.from_specs([g.spec() for g in genomes])`` would give."""
        keys = [g.innov[g.enabled].tobytes() for g in genomes]
        used = {k: self._layouts[k] for k in keys if k in self._layouts}
        new = {k: g for k, g in zip(keys, genomes, strict=True) if k not in used}
        if new:
            used.update(zip(new, self._layouts_of(list(new.values())), strict=True))
        layouts = [used[k] for k in keys]
        weights = [g.weight[g.enabled] for g in genomes]
        self._layouts = used
        n = len(genomes)
        n_compute = np.array([lay[0].shape[0] for lay in layouts], np.int32)
        n_links = np.array([lay[2].shape[0] for lay in layouts], np.int64)
        c_max, l_max = int(n_compute.max()), max(1, int(n_links.max()))

        def scatter(shape, parts, lengths, cols=None):
            """Row k of the result starts with ``parts[k]`` (at columns ``cols[k]`` if given)."""
            out = np.zeros(shape, np.float64 if cols is not None else np.int32)
            rows = np.repeat(np.arange(n), lengths)
            if cols is None:
                starts = np.repeat(np.cumsum(lengths) - lengths, lengths)
                cols = np.arange(rows.shape[0]) - starts
            out[rows, cols] = np.concatenate(parts)
            return out

        order = scatter((n, c_max), [lay[0] for lay in layouts], n_compute)
        in_start = scatter((n, c_max + 1), [lay[1] for lay in layouts], n_compute + 1)
        pad = np.arange(c_max + 1)[None, :] > n_compute[:, None]
        in_start[pad] = np.broadcast_to(n_links[:, None], pad.shape)[pad]
        in_src = scatter((n, l_max), [lay[2] for lay in layouts], n_links)
        in_w = scatter((n, l_max), weights, n_links, np.concatenate([lay[3] for lay in layouts]))
        n_slots = self.num_inputs + 1 + int(n_compute.max())
        return GraphNets(self.num_inputs, self.num_outputs, order, n_compute, in_start, in_src,
                         in_w, n_slots, self.slope)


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


def survivors(size: int, threshold: float) -> int:
    """Parents kept in a species of ``size``: floor(threshold·size) + 1, as NEAT C++."""
    return min(size, int(math.floor(threshold * size)) + 1)
