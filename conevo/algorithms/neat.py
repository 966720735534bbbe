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
from dataclasses import asdict, fields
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
from conevo.algorithms.neat_config import NEATConfig
from conevo.algorithms.neat_genome import (
    Genome,
    Innovations,
    UniformBuffer,
    add_link,
    add_node,
    add_sensor,
    breed,
    compatibility,
    initial_genome,
    pack,
    reenable,
    toggle_enable,
    unpack,
)
from conevo.algorithms.neat_phenotype import PhenotypeCache
from conevo.algorithms.neat_reproduction import Draw, Plan, offspring_counts, survivors
from conevo.algorithms.neat_species import Species, eligible_species, speciate, steer_threshold
from conevo.networks import GraphNets
from conevo.validation import (
    InputError,
)


class NEAT(Strategy):
    """NEAT over :class:`GraphNets` (see the module docstring for one generation)."""

    name = "neat"

    def __init__(self, config: NEATConfig, seed: int | np.random.Generator = 0) -> None:
        self.config = config
        self._rng = make_rng(seed)
        self._innovations = Innovations(config.num_inputs, config.num_outputs)
        self._generation = 0
        self._threshold = float(config.compatibility_threshold)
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
        self._phenotypes = PhenotypeCache(config.num_inputs, config.num_outputs, config.slope)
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
        config = self.config
        if config.target_species is not None:
            self._threshold = steer_threshold(self._threshold, len(self._species),
                                              config.target_species, config.threshold_step,
                                              config.threshold_min)
        self._candidates = None

    def best(self) -> Candidate:
        if self._best is None:
            raise InputError("best() needs at least one tell()")
        return Candidate(GraphNets.from_specs([self._best.spec()], slope=self.config.slope),
                         np.zeros(1, np.int64))

    @property
    def generation(self) -> int:
        return self._generation

    @property
    def population(self) -> tuple[Genome, ...]:
        """The genomes of the current generation, in candidate order."""
        return tuple(self._population)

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
        cfg, rng = self.config, self._rng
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
        cfg = self.config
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
        cfg, pop = self.config, self._population
        rng = UniformBuffer(self._rng)
        width = len(Draw) if cfg.toggle_enable_prob or cfg.reenable_prob else Draw.TOGGLE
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
            perturb = (rows[:, Draw.WEIGHTS] < 0.8) | (cfg.add_link_prob == 0.0)
            plan = Plan(champions[species], np.full(slots.shape[0], -1, np.int64),
                        np.zeros(slots.shape[0], np.int64), np.zeros(slots.shape[0], np.bool_),
                        perturb, [() if p else ("link",) for p in perturb.tolist()])
        else:
            plan = self._plan(f, members, sizes, champions, species, rows)
        bred_genomes = self._breed(plan.mom, plan.dad, plan.better, plan.average, plan.perturb,
                                   rng)
        for slot, ops, g in zip(slots.tolist(), plan.ops, bred_genomes, strict=True):
            children[slot] = self._grow(g, ops, rng) if ops else g
        return children

    def _plan(self, f: np.ndarray, members: list[np.ndarray], sizes: np.ndarray,
              champions: np.ndarray, species: np.ndarray, u: np.ndarray) -> Plan:
        """The :class:`Plan` of the children of species ``species [n]``, decided by their rows
        of uniforms ``u [n, 10]`` (12 with the enable mutations), one column per
        :class:`Draw`."""
        cfg, pop = self.config, self._population
        n_pool = survivors(sizes, cfg.survival_threshold)
        pools = np.concatenate([m[:k] for m, k in zip(members, n_pool.tolist(), strict=True)])
        pool_start = np.cumsum(n_pool) - n_pool
        pool, start = n_pool[species], pool_start[species]
        mom = pools[start + (u[:, Draw.MOM] * pool).astype(np.int64)]
        cross = ~((u[:, Draw.MUTATE_ONLY] < cfg.mutate_only_prob) | (pool == 1))
        other = (u[:, Draw.MATE] * (len(members) - 1)).astype(np.int64)
        outside = champions[other + (other >= species)] if len(members) > 1 else mom
        inside = pools[start + (u[:, Draw.MATE] * pool).astype(np.int64)]
        away = (u[:, Draw.INTERSPECIES] < cfg.interspecies_prob) & (len(members) > 1)
        dad = np.where(cross, np.where(away, outside, inside), -1)
        mate = np.where(cross, dad, mom)
        better = np.where(cross, np.sign(f[mom] - f[mate]).astype(np.int64), 0)
        average = cross & (u[:, Draw.AVERAGE] >= cfg.mate_multipoint_prob)
        mutate = ~cross | (u[:, Draw.UNMUTATED] >= cfg.mate_only_prob) | (mom == dad)
        for k in np.flatnonzero(~mutate).tolist():   # identical parents always mutate (C++)
            mutate[k] = compatibility(pop[mom[k]], pop[dad[k]], cfg.excess_coeff,
                                      cfg.disjoint_coeff, cfg.weight_coeff) == 0.0
        names = ["node", "sensor", "link", "toggle", "reenable"]
        probs = [cfg.add_node_prob, cfg.add_sensor_prob, cfg.add_link_prob,
                 cfg.toggle_enable_prob, cfg.reenable_prob]
        columns = (Draw.ADD_NODE, Draw.ADD_SENSOR, Draw.ADD_LINK, Draw.TOGGLE, Draw.REENABLE)
        hit = {op: mutate & (u[:, col] < p) for op, col, p in zip(
            names, columns, probs, strict=True) if col < u.shape[1]}
        weights = mutate & (u[:, Draw.WEIGHTS] < cfg.weight_mutate_prob)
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
        return Plan(mom, dad, better, average, weights, ops)

    def _breed(self, mom: np.ndarray, dad: np.ndarray, better: np.ndarray, average: np.ndarray,
               perturb: np.ndarray, rng: UniformBuffer) -> list[Genome]:
        """Crossover (``dad >= 0``) and weight mutation (``perturb``) of every planned child,
        in one :func:`breed` call."""
        cfg = self.config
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
        cfg, inn = self.config, self._innovations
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
        cfg = self.config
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
            "config": asdict(self.config),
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
        self.config = cfg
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
