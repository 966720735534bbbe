"""Enforced Sub-Populations (ESP): hidden neurons evolved in one sub-population each.

References:
- F. Gomez and R. Miikkulainen, "Incremental evolution of complex general behavior",
  Adaptive Behavior 5 (1997) 317-342; "Solving non-Markovian control tasks with
  neuroevolution", IJCAI 1999, 1356-1361.
- Public ports of Gomez's ESP code: HelgeS/javaesp (``Esp.java``, ``SubPopulation.java``,
  ``Neuron.java``, ``Network.java``; "a direct port of Faustino Gomez's ESP code") and
  edmore/cooperative-coevolution (Go, ``esp-serial``).
- The ``paper`` preset: the sub-population operators of CONE-2 (Nitschke et al., "Behavioral
  Heterogeneity, Cooperation, and Collective Construction", Table III; decisions G1, G6, G7).

A network of the :class:`~conevo.networks.DenseLayout` has one sub-population of neuron
genotypes per hidden unit. A generation:

1. *evaluate*: assemble ``trials_per_generation`` networks, each from one neuron drawn uniformly
   (with replacement) from every sub-population, and let the caller evaluate them;
2. *average*: a neuron's fitness is the mean fitness of the networks it joined (0 if none);
3. *stagnation*: when the best network has not improved for ``burst_after`` generations, burst
   mutation (delta coding) re-seeds every sub-population around the neurons of the best network
   and skips breeding for that generation; if two bursts in a row brought nothing and
   ``adapt_size`` is on, the best network is lesioned (one extra ask/tell round) to remove a
   neuron that does not help, or else a sub-population is added;
4. *breed* each sub-population: rank, recombine, mutate (:class:`Breeding`).

The operators are pure module-level functions over arrays shaped ``[S, N, G]`` (S
sub-populations of N neurons with G genes); CONE-2 reuses them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from conevo.algorithms.base import (
    Candidate,
    Candidates,
    Strategy,
    cauchy,
    make_rng,
    rng_from_state,
    rng_state,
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
    is_int,
    is_real,
    require,
)

#: Weight given to the context link from a newly added hidden unit (Gomez's ``addConnection``).
NEW_CONTEXT_WEIGHT = 1.0
#: The largest ``mutation_scale / mutation_cap``: a capped Cauchy draw then needs about 1000
#: tries on average (kept with probability (2/pi) atan(1/636) = 0.001).
MAX_SCALE_PER_CAP = 636


@dataclass(frozen=True)
class Breeding:
    """How one sub-population breeds after its neurons are ranked by fitness.

    ``gomez()`` (Gomez's code): the top quarter breeds, each breeder with a higher-ranked one
    (the best with a random breeder), two children per pair written over the bottom half; each
    neuron of the bottom half gets, with probability 0.4, Cauchy(0.3) noise on one random gene.
    ``paper()`` (CONE-2, decisions G6/G7): the elite 20 % breeds, each elite in turn with a random
    other elite, children replace the whole sub-population (unless ``keep_elites``); every gene of
    every child gets, with probability 0.05, Cauchy(0.3) noise capped at 1, then the weight is
    clipped to [-1, 1].
    """

    #: Fraction of the ranked sub-population that breeds (``int(N * fraction)`` neurons).
    elite_fraction: float = 0.25
    #: ``higher_ranked``: breeder i mates a random breeder ranked above it (i = 0: any breeder);
    #: ``random_elite``: elite ``k mod E`` mates a random other elite.
    mating: str = "higher_ranked"
    #: ``bottom``: two children per breeder over ranks N-1-2i, N-2-2i, the bottom half mutated;
    #: ``all``: children replace the whole sub-population and every child is mutated.
    replacement: str = "bottom"
    #: With ``replacement="all"``: copy the elites unchanged and fill the rest with children.
    keep_elites: bool = False
    #: One-point crossover cut drawn uniformly from ``min_cut .. G-1`` (genes before it swap).
    min_cut: int = 0
    #: ``neuron``: each mutated neuron, with probability ``mutation_rate``, gets noise on one
    #: random gene; ``gene``: each gene, with probability ``mutation_rate``, gets noise.
    mutation: str = "neuron"
    mutation_rate: float = 0.4
    #: Cauchy(0, scale) noise, each draw resampled while larger than ``mutation_cap``.
    mutation_scale: float = 0.3
    mutation_cap: float = 10.0
    #: Weights are clipped to [-clip, clip] after mutation; ``None``: no clipping.
    weight_clip: float | None = None

    def __post_init__(self) -> None:
        owner = "Breeding"
        if not is_real(self.elite_fraction) or not 0.0 < self.elite_fraction < 1.0:
            fail_field(owner, "elite_fraction", self.elite_fraction, "a number in (0, 1)")
        check_choice(owner, "mating", self.mating, ("higher_ranked", "random_elite"))
        check_choice(owner, "replacement", self.replacement, ("bottom", "all"))
        check_bool(owner, "keep_elites", self.keep_elites)
        if self.keep_elites and self.replacement != "all":
            fail_field(owner, "keep_elites", self.keep_elites, "False unless replacement='all'")
        if not is_int(self.min_cut) or self.min_cut not in (0, 1):
            fail_field(owner, "min_cut", self.min_cut, "0 or 1")
        check_choice(owner, "mutation", self.mutation, ("neuron", "gene"))
        check_probability(owner, "mutation_rate", self.mutation_rate)
        check_positive(owner, "mutation_scale", self.mutation_scale)
        check_positive(owner, "mutation_cap", self.mutation_cap)
        # A Cauchy draw is kept with probability (2/pi) atan(cap/scale): at most about 1000
        # draws per kept one, where a larger ratio would resample for ever in effect.
        require(self.mutation_scale <= MAX_SCALE_PER_CAP * self.mutation_cap, owner,
                "mutation_scale", self.mutation_scale,
                f"at most {MAX_SCALE_PER_CAP} times mutation_cap ({self.mutation_cap})")
        if self.weight_clip is not None:
            check_positive(owner, "weight_clip", self.weight_clip)

    @classmethod
    def gomez(cls, **overrides: Any) -> Breeding:
        """Gomez's ESP code (``SubPopulation::recombine``, ``mutate(0.4)``, ``rndCauchy(0.3)``)."""
        return cls(**overrides)

    @classmethod
    def paper(cls, **overrides: Any) -> Breeding:
        """CONE-2's Table III operators as decisions G6/G7 settle them."""
        base = dict(elite_fraction=0.2, mating="random_elite", replacement="all",
                    keep_elites=False, min_cut=1, mutation="gene", mutation_rate=0.05,
                    mutation_scale=0.3, mutation_cap=1.0, weight_clip=1.0)
        return cls(**{**base, **overrides})

    def n_elite(self, subpop_size: int) -> int:
        """Neurons that breed in a sub-population of ``subpop_size``."""
        return int(subpop_size * self.elite_fraction + 1e-9)

    def check(self, owner: str, subpop_size: int, n_genes: int) -> None:
        """Raise ValueError if these operators cannot breed ``subpop_size`` neurons of
        ``n_genes`` genes (``owner`` names the configuration in the message)."""
        e = self.n_elite(subpop_size)
        if self.mating == "random_elite" and e < 2:
            fail_field(owner, "subpop_size", subpop_size,
                  f"large enough for 2 elites at elite_fraction={self.elite_fraction}")
        if e < 1 or (self.replacement == "bottom" and 3 * e > subpop_size):
            fail_field(owner, "subpop_size", subpop_size,
                  f"large enough for 1..N/3 breeders at elite_fraction={self.elite_fraction}")
        if self.keep_elites and e >= subpop_size:
            fail_field(owner, "subpop_size", subpop_size, "larger than the number of elites")
        if n_genes <= self.min_cut:
            fail_field(owner, "layout", n_genes, f"a neuron of more than {self.min_cut} genes")


def split_overrides(overrides: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Separate :class:`Breeding` fields from the others (presets accept both, flat)."""
    names = {f.name for f in fields(Breeding)}
    breeding = {k: v for k, v in overrides.items() if k in names}
    return {k: v for k, v in overrides.items() if k not in names}, breeding


class SubPopulationConfig:
    """What ESP's and CONE-2's configurations share: a ``layout`` (:class:`DenseLayout`), a
    ``breeding`` (:class:`Breeding`) and a ``subpop_size`` beside plain values, their checks
    and the JSON round trip."""

    def check_shared(self, owner: str) -> None:
        """``InputError`` naming ``owner`` unless the shared fields fit together."""
        if not isinstance(self.layout, DenseLayout):
            fail_field(owner, "layout", self.layout, "a DenseLayout")
        if not isinstance(self.breeding, Breeding):
            fail_field(owner, "breeding", self.breeding, "a Breeding")
        check_int(owner, "subpop_size", self.subpop_size, 2)
        self.breeding.check(owner, self.subpop_size, self.layout.neuron_genes)

    def to_dict(self) -> dict[str, Any]:
        """JSON values only."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Any:
        """Inverse of :meth:`to_dict`."""
        return cls(**{**d, "layout": DenseLayout(**d["layout"]),
                      "breeding": Breeding(**d["breeding"])})


@dataclass(frozen=True)
class ESPConfig(SubPopulationConfig):
    """Hyper-parameters of :class:`ESP`; build one with :meth:`gomez` or :meth:`paper`."""

    #: Network shape; ``n_hidden`` is the (initial) number of sub-populations.
    layout: DenseLayout
    #: Neurons per sub-population.
    subpop_size: int = 20
    #: Networks assembled and evaluated per generation (Gomez: 10 x ``subpop_size``).
    trials_per_generation: int = 200
    #: Initial genes ~ U(-init_range, init_range).
    init_range: float = 6.0
    breeding: Breeding = Breeding()
    #: Generations without improvement of the best network before a burst; ``None``: never.
    burst_after: int | None = 20
    #: After two fruitless bursts, lesion the best network to remove or add a hidden unit.
    adapt_size: bool = False
    #: A unit is removed when the network without it keeps this fraction of its fitness.
    lesion_threshold: float = 0.9

    def __post_init__(self) -> None:
        owner = "ESPConfig"
        self.check_shared(owner)
        check_int(owner, "trials_per_generation", self.trials_per_generation)
        check_positive(owner, "init_range", self.init_range)
        if self.burst_after is not None:
            check_int(owner, "burst_after", self.burst_after)
        check_bool(owner, "adapt_size", self.adapt_size)
        if self.adapt_size and self.burst_after is None:
            fail_field(owner, "adapt_size", self.adapt_size, "False when burst_after is None")
        if not is_real(self.lesion_threshold) or not 0.0 < self.lesion_threshold <= 1.0:
            fail_field(owner, "lesion_threshold", self.lesion_threshold, "a number in (0, 1]")

    @classmethod
    def gomez(cls, layout: DenseLayout, subpop_size: int = 20, **overrides: Any) -> ESPConfig:
        """Gomez's ESP code: 10 trials per neuron, U(-6, 6) genes, bursts after 20 stagnant
        generations; network-size adaptation by lesioning (threshold 0.9) on request
        (``adapt_size=True``; the Java port always adapts)."""
        own, breeding = split_overrides(overrides)
        base = dict(trials_per_generation=10 * subpop_size, init_range=6.0, burst_after=20,
                    adapt_size=False, lesion_threshold=0.9)
        return cls(layout=layout, subpop_size=subpop_size, breeding=Breeding.gomez(**breeding),
                   **{**base, **own})

    @classmethod
    def paper(cls, layout: DenseLayout | None = None, **overrides: Any) -> ESPConfig:
        """One CONE-2 population (Table III, decisions A8, A10, G1, G6-G8): a 22-10-3 network
        without biases, 20 neurons per sub-population, 600 trials per generation, U(-1, 1) genes,
        no bursts and no size adaptation."""
        own, breeding = split_overrides(overrides)
        base = dict(subpop_size=20, trials_per_generation=600, init_range=1.0, burst_after=None,
                    adapt_size=False)
        return cls(layout=layout or DenseLayout(22, 10, 3), breeding=Breeding.paper(**breeding),
                   **{**base, **own})


class SubPopulations(Strategy):
    """What ESP and CONE-2 share: a configuration, a seeded generator, the generation count,
    the neuron picks of the generation asked, and the head of their checkpoints."""

    config_class: type[SubPopulationConfig]

    def __init__(self, config: Any, seed: int | np.random.Generator = 0) -> None:
        self.config = config
        self._rng = make_rng(seed)
        self._generation = 0
        self._picks: np.ndarray | None = None
        self._candidates: Candidates | None = None

    @property
    def generation(self) -> int:
        return self._generation

    def _state_head(self) -> dict[str, Any]:
        """The checkpoint entries every sub-population strategy has."""
        return {"strategy": self.name, "config": self.config.to_dict(),
                "rng": rng_state(self._rng), "generation": self._generation,
                "picks": optional_array(self._picks, np.int64)}

    @classmethod
    def _from_state_head(cls, state: dict[str, Any]) -> Any:
        """A strategy with the checkpoint head of ``state`` restored (the caller restores the
        rest); ``InputError`` for another strategy's state."""
        if state.get("strategy") != cls.name:
            raise InputError(f"not a {cls.name} state: strategy={state.get('strategy')!r}")
        self = cls(cls.config_class.from_dict(state["config"]), seed=0)
        self._rng = rng_from_state(state["rng"])
        self._generation = int(state["generation"])
        self._picks = optional_array(state["picks"], np.int64)
        return self


def optional_array(value: Any, dtype: Any) -> np.ndarray | None:
    """A fresh array of ``value``, or None for None (the optional arrays of a checkpoint)."""
    return None if value is None else np.array(value, dtype=dtype)


class ESP(SubPopulations):
    """Enforced Sub-Populations as an ask/tell strategy (one network per candidate)."""

    name = "esp"
    config_class = ESPConfig

    def __init__(self, config: ESPConfig, seed: int | np.random.Generator = 0) -> None:
        super().__init__(config, seed)
        lay = config.layout
        self._neurons = init_neurons(
            self._rng, (lay.n_hidden, config.subpop_size, lay.neuron_genes), config.init_range)
        #: ``evolve`` or ``lesion`` (the next ask evaluates the lesioned best network).
        self._mode = "evolve"
        self._pending: np.ndarray | None = None  # neuron fitness awaiting the lesion verdict
        self._best: tuple[float, np.ndarray] | None = None  # best-ever network
        self._phase: tuple[float, np.ndarray] | None = None  # best since the last size change
        self._delta: tuple[float, np.ndarray] | None = None  # network of the last burst
        self._perf: list[float] = []  # phase-best fitness per generation since the last burst

    # -- the generation --------------------------------------------------------------------

    @property
    def n_hidden(self) -> int:
        """Current number of sub-populations (hidden units)."""
        return int(self._neurons.shape[0])

    @property
    def layout(self) -> DenseLayout:
        """The layout of the networks asked now (``n_hidden`` follows size adaptation)."""
        return replace(self.config.layout, n_hidden=self.n_hidden)

    @property
    def neurons(self) -> np.ndarray:
        """A copy of the sub-populations, ``[n_hidden, subpop_size, genes]``."""
        return self._neurons.copy()

    def ask(self) -> Candidates:
        if self._candidates is None:
            if self._mode == "lesion":
                nets = self._lesion_variants()
            else:
                if self._picks is None:
                    self._picks = self._rng.integers(
                        0, self.config.subpop_size,
                        size=(self.config.trials_per_generation, self.n_hidden))
                nets = select_neurons(self._neurons, self._picks)
            self._candidates = Candidates(self.layout.assemble(nets),
                                          np.arange(len(nets))[:, None])
        return self._candidates

    def tell(self, fitness: np.ndarray) -> None:
        cand = self.ask()
        f = np.asarray(fitness, dtype=np.float64).reshape(-1)
        if f.shape != (len(cand),) or not np.isfinite(f).all():
            raise InputError(f"tell expects {len(cand)} finite fitness values, "
                             f"got shape {np.shape(fitness)}")
        if self._mode == "lesion":
            self._tell_lesion(f)
        else:
            self._tell_evolve(f)
        self._generation += 1
        self._candidates = None
        self._picks = None

    def best(self) -> Candidate:
        if self._best is None:
            raise InputError("best() needs at least one tell()")
        neurons = self._best[1]
        layout = replace(self.config.layout, n_hidden=neurons.shape[0])
        return Candidate(layout.assemble(neurons[None]), np.array([0]))

    @property
    def best_fitness(self) -> float | None:
        return None if self._best is None else self._best[0]

    def _tell_evolve(self, f: np.ndarray) -> None:
        cfg = self.config
        nets = select_neurons(self._neurons, self._picks)
        fit = neuron_fitness(self._picks, np.broadcast_to(f[:, None], self._picks.shape),
                             cfg.subpop_size)
        i = int(np.argmax(f))
        self._record(f[i], nets[i])
        if self._phase is None or f[i] > self._phase[0]:
            self._phase = (float(f[i]), nets[i].copy())
        action = self._stagnation(float(f[i]))
        if action == "burst":
            self._burst()
        elif action == "lesion":
            self._mode, self._pending = "lesion", fit
        else:
            self._neurons = breed(self._rng, self._neurons, fit, cfg.breeding)

    def _stagnation(self, gen_best: float) -> str:
        """Gomez's ``handleStagnation``: what stagnation calls for this generation."""
        z = self.config.burst_after
        if z is None:
            return "none"
        self._perf.append(self._phase[0])
        if len(self._perf) < z or gen_best > self._perf[-z]:
            return "none"
        self._perf.clear()
        if self.config.adapt_size and self._delta is not None \
                and self._phase[0] == self._delta[0]:
            return "lesion"
        self._delta = (self._phase[0], self._phase[1].copy())
        return "burst"

    def _burst(self) -> None:
        b = self.config.breeding
        self._neurons = burst(self._rng, self._delta[1], self.config.subpop_size,
                              b.mutation_scale, b.mutation_cap, b.weight_clip)

    def _lesion_variants(self) -> np.ndarray:
        """The phase-best network, then that network with hidden unit k lesioned, k = 0.."""
        base = self._phase[1]
        return np.stack([base] + [lesion(self.layout, base, k) for k in range(self.n_hidden)])

    def _tell_lesion(self, f: np.ndarray) -> None:
        """Gomez's ``Network::lesion``: remove the unit whose loss hurts least, or add one."""
        variants = self._lesion_variants()
        i = int(np.argmax(f))
        self._record(f[i], variants[i])
        k = int(np.argmax(f[1:]))
        # As in Gomez's code: the best lesioned score must be positive and keep the threshold.
        remove = self.n_hidden > 1 and f[1 + k] > 0.0 \
            and f[1 + k] >= self.config.lesion_threshold * f[0]
        layout = self.layout
        if remove:
            self._neurons = remove_unit(layout, self._neurons, k)
            self._delta = (self._phase[0], remove_unit(layout, self._phase[1], k))
            self._burst()
        else:
            genes = replace(layout, n_hidden=layout.n_hidden + 1).neuron_genes
            self._neurons = breed(self._rng, self._neurons, self._pending, self.config.breeding)
            new = init_neurons(self._rng, (1, self.config.subpop_size, genes),
                               self.config.init_range)
            self._neurons = add_unit(layout, self._neurons, new)
            # Gomez's bestNetwork.addNeuron(): the new unit of the burst centre is all zeros.
            self._delta = (self._delta[0], add_unit(layout, self._delta[1], np.zeros((1, genes))))
        self._phase = None
        self._perf.clear()
        self._mode, self._pending = "evolve", None

    def _record(self, fitness: float, neurons: np.ndarray) -> None:
        if self._best is None or fitness > self._best[0]:
            self._best = (float(fitness), neurons.copy())

    # -- checkpoints -----------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        def rec(r: tuple[float, np.ndarray] | None, key: str) -> dict[str, Any]:
            return {f"{key}_fitness": None if r is None else r[0],
                    f"{key}_neurons": None if r is None else r[1].copy()}

        return {
            **self._state_head(), "neurons": self._neurons.copy(), "mode": self._mode,
            "pending": optional_array(self._pending, np.float64),
            **rec(self._best, "best"), **rec(self._phase, "phase"), **rec(self._delta, "delta"),
            "perf": [float(v) for v in self._perf],
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> ESP:
        self = cls._from_state_head(state)
        self._neurons = np.array(state["neurons"], dtype=np.float64)
        self._mode = str(state["mode"])
        self._pending = optional_array(state["pending"], np.float64)

        def rec(key: str) -> tuple[float, np.ndarray] | None:
            if state[f"{key}_fitness"] is None:
                return None
            return float(state[f"{key}_fitness"]), np.array(state[f"{key}_neurons"], float)

        self._best, self._phase, self._delta = rec("best"), rec("phase"), rec("delta")
        self._perf = [float(v) for v in state["perf"]]
        return self


# -- operators ------------------------------------------------------------------------------


def init_neurons(rng: np.random.Generator, shape: tuple[int, ...], init_range: float) -> np.ndarray:
    """Neuron genotypes with genes ~ U(-init_range, init_range)."""
    return rng.uniform(-init_range, init_range, shape)


def select_neurons(neurons: np.ndarray, picks: np.ndarray) -> np.ndarray:
    """Networks ``[T, S, G]`` from ``neurons [S, N, G]`` and one pick per sub-population
    ``picks [T, S]``."""
    return neurons[np.arange(neurons.shape[0]), picks]


def neuron_fitness(picks: np.ndarray, fitness: np.ndarray, subpop_size: int) -> np.ndarray:
    """Mean fitness of each neuron over the trials it joined, 0 if none (Gomez's ``average``).

    ``picks [T, S]`` is the neuron of sub-population s in trial t and ``fitness [T, S]`` the value
    credited to it; returns ``[S, subpop_size]``.
    """
    t, s = picks.shape
    index = (picks + subpop_size * np.arange(s)).ravel()
    sums = np.bincount(index, weights=np.asarray(fitness, float).ravel(), minlength=s * subpop_size)
    counts = np.bincount(index, minlength=s * subpop_size)
    mean = np.divide(sums, counts, out=np.zeros_like(sums), where=counts > 0)
    return mean.reshape(s, subpop_size)


def rank(neurons: np.ndarray, fitness: np.ndarray) -> np.ndarray:
    """Each sub-population of ``neurons [S, N, G]`` sorted by ``fitness [S, N]``, best first
    (stable: ties keep their order)."""
    order = np.argsort(-fitness, axis=1, kind="stable")
    return np.take_along_axis(neurons, order[:, :, None], axis=1)


def mates(rng: np.random.Generator, n_sub: int, n_elite: int, n_pairs: int,
          mating: str) -> tuple[np.ndarray, np.ndarray]:
    """Parent ranks ``[n_pairs]`` and their mates' ranks ``[n_sub, n_pairs]``.

    ``higher_ranked`` (Gomez's ``findMate``): breeder i mates a rank drawn from ``0 .. i-1``,
    breeder 0 one drawn from ``0 .. n_elite-1``. ``random_elite`` (decisions G6): pair k takes
    elite ``k mod n_elite`` and a uniformly drawn other elite.
    """
    parents = np.arange(n_pairs) % n_elite
    if mating == "higher_ranked":
        high = np.where(parents == 0, n_elite, parents)
        return parents, rng.integers(0, high, size=(n_sub, n_pairs))
    other = rng.integers(0, n_elite - 1, size=(n_sub, n_pairs))
    return parents, other + (other >= parents)


def one_point(rng: np.random.Generator, a: np.ndarray, b: np.ndarray,
              min_cut: int) -> tuple[np.ndarray, np.ndarray]:
    """One-point crossover of parent rows ``a``, ``b`` (``[..., G]``), cut ~ U{min_cut..G-1}.

    The first child is ``b`` with the genes before the cut taken from ``a``, the second the
    reverse (Gomez's ``crossover``).
    """
    g = a.shape[-1]
    cut = rng.integers(min_cut, g, size=a.shape[:-1])
    head = np.arange(g) < cut[..., None]
    return np.where(head, a, b), np.where(head, b, a)


def recombine(rng: np.random.Generator, ranked: np.ndarray,
              breeding: Breeding) -> tuple[np.ndarray, int]:
    """New sub-populations from ranked ones, and the first rank that mutation applies to."""
    s, n, _ = ranked.shape
    e = breeding.n_elite(n)
    if breeding.replacement == "bottom":
        parents, mate = mates(rng, s, e, e, breeding.mating)
        c1, c2 = one_point(rng, ranked[:, parents], _take(ranked, mate), breeding.min_cut)
        out = ranked.copy()
        i = np.arange(e)
        out[:, n - 1 - 2 * i], out[:, n - 2 - 2 * i] = c1, c2
        return out, 2 * e
    kept = e if breeding.keep_elites else 0
    n_children = n - kept
    parents, mate = mates(rng, s, e, (n_children + 1) // 2, breeding.mating)
    c1, c2 = one_point(rng, ranked[:, parents], _take(ranked, mate), breeding.min_cut)
    children = np.stack([c1, c2], axis=2).reshape(s, -1, ranked.shape[2])[:, :n_children]
    return np.concatenate([ranked[:, :kept], children], axis=1), kept


def _take(neurons: np.ndarray, ranks: np.ndarray) -> np.ndarray:
    return np.take_along_axis(neurons, ranks[:, :, None], axis=1)


def mutate_one_gene(rng: np.random.Generator, neurons: np.ndarray, rate: float, scale: float,
                    cap: float) -> np.ndarray:
    """Each neuron of ``[..., G]``, with probability ``rate``, gets Cauchy noise on one random
    gene (Gomez's ``SubPopulation::mutate``)."""
    out = neurons.copy()
    hit = np.nonzero(rng.random(out.shape[:-1]) < rate)
    gene = rng.integers(0, out.shape[-1], size=len(hit[0]))
    out[hit + (gene,)] += cauchy(rng, scale, cap, len(gene))
    return out


def mutate_genes(rng: np.random.Generator, neurons: np.ndarray, rate: float, scale: float,
                 cap: float, clip: float | None) -> np.ndarray:
    """Every gene, with probability ``rate``, gets Cauchy noise; then the optional clip
    (decisions G7)."""
    out = neurons.copy()
    hit = rng.random(out.shape) < rate
    out[hit] += cauchy(rng, scale, cap, int(hit.sum()))
    return out if clip is None else np.clip(out, -clip, clip)


def mutate(rng: np.random.Generator, neurons: np.ndarray, start: int,
           breeding: Breeding) -> np.ndarray:
    """Mutate ranks ``start ..`` of every sub-population of ``neurons [S, N, G]``."""
    out = neurons.copy()
    rows = out[:, start:]
    if breeding.mutation == "neuron":
        rows = mutate_one_gene(rng, rows, breeding.mutation_rate, breeding.mutation_scale,
                               breeding.mutation_cap)
        if breeding.weight_clip is not None:
            rows = np.clip(rows, -breeding.weight_clip, breeding.weight_clip)
    else:
        rows = mutate_genes(rng, rows, breeding.mutation_rate, breeding.mutation_scale,
                            breeding.mutation_cap, breeding.weight_clip)
    out[:, start:] = rows
    return out


def breed(rng: np.random.Generator, neurons: np.ndarray, fitness: np.ndarray,
          breeding: Breeding) -> np.ndarray:
    """One generation of breeding of ``neurons [S, N, G]`` with ``fitness [S, N]``: rank,
    recombine, mutate."""
    children, start = recombine(rng, rank(neurons, fitness), breeding)
    return mutate(rng, children, start, breeding)


def burst(rng: np.random.Generator, centres: np.ndarray, subpop_size: int, scale: float,
          cap: float, clip: float | None) -> np.ndarray:
    """Delta coding: sub-population s becomes ``subpop_size`` Cauchy perturbations of
    ``centres[s]`` (every gene), ``[S, subpop_size, G]`` (Gomez's ``deltify``)."""
    out = centres[:, None, :] + cauchy(rng, scale, cap, (centres.shape[0], subpop_size,
                                                         centres.shape[1]))
    return out if clip is None else np.clip(out, -clip, clip)


def _gene_starts(layout: DenseLayout) -> tuple[int, int]:
    """Index of the first context gene and of the first output gene of a neuron."""
    ctx = layout.n_inputs
    out = ctx + (layout.n_hidden if layout.context else 0) + (1 if layout.hidden_bias else 0)
    return ctx, out


def lesion(layout: DenseLayout, network: np.ndarray, unit: int) -> np.ndarray:
    """The network ``[H, G]`` with hidden ``unit`` silenced: its output genes (weights and
    output-bias share) and every context link from it set to 0."""
    ctx, out = _gene_starts(layout)
    net = network.copy()
    net[unit, out:] = 0.0
    if layout.context:
        net[:, ctx + unit] = 0.0
    return net


def remove_unit(layout: DenseLayout, neurons: np.ndarray, unit: int) -> np.ndarray:
    """``neurons [H, ..., G]`` without sub-population ``unit`` nor the context genes from it."""
    out = np.delete(neurons, unit, axis=0)
    if layout.context:
        out = np.delete(out, _gene_starts(layout)[0] + unit, axis=-1)
    return out


def add_unit(layout: DenseLayout, neurons: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``neurons [H, ..., G]`` with sub-population ``new [1, ..., G']`` appended; with a context
    every old neuron gets a link from the new unit (weight :data:`NEW_CONTEXT_WEIGHT`) and the
    new neurons get a random gene there already (``G' = G + 1``)."""
    if layout.context:
        pos = _gene_starts(layout)[0] + layout.n_hidden
        neurons = np.insert(neurons, pos, NEW_CONTEXT_WEIGHT, axis=-1)
    return np.concatenate([neurons, new], axis=0)
