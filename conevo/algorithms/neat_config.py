"""NEAT's configuration: every option of :class:`~conevo.algorithms.neat.NEAT`, validated, and
the presets of the publications it reproduces (Stanley & Miikkulainen 2002, NEAT C++'s
parameter files, the seed paper's Table III).

NEAT is split as neat-python is: this configuration, the genome and its operators
(:mod:`~conevo.algorithms.neat_genome`), species (:mod:`~conevo.algorithms.neat_species`),
reproduction (:mod:`~conevo.algorithms.neat_reproduction`), phenotypes
(:mod:`~conevo.algorithms.neat_phenotype`), and the strategy that joins them
(:mod:`~conevo.algorithms.neat`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from conevo.algorithms.neat_genome import WEIGHT_SCHEMES
from conevo.validation import (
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
