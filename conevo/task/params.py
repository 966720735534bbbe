"""Every parameter of the task model: Table III values and each decision the paper leaves open.

One frozen :class:`TaskParams` holds them all. The defaults are the paper's values and the
literal reading of ``docs/decisions.md``; every assumption is a named option, validated
on construction (an unknown option or an impossible value raises ``ValueError`` naming it).
``docs/model.md`` explains each option and the decision it follows.

Named *model readings* (``MODELS``) are sets of options: ``literal`` is the defaults,
``plausible`` and ``cooperative`` the supported departures of ``docs/model.md`` (Model
readings). ``preferred`` names the project's recommended one (``PREFERRED_MODEL``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from conevo.networks import DenseLayout
from conevo.validation import (
    BOUNDED,
    InputError,
    check_bool,
    did_you_mean,
    is_bounded,
    is_int,
    require,
)

CHOICES: dict[str, tuple[str, ...]] = {
    "build_mode": ("sequential", "two_ended"),
    "move_mode": ("formula", "unit_heading"),
    "walls": ("clamp", "torus"),
    "zone_sensor": ("none", "inverse_square", "binary"),
    "cooperator_credit": ("split", "full"),
    "group_motion": ("mean", "sum"),
}

#: Largest iterations per lifetime and hidden neurons per controller (333 and 100 times the
#: paper's 3000 and 10): beyond them a lifetime or a network is no longer a study of this task,
#: and the engine's counters and the populations' memory would not hold.
MAX_ITERATIONS = 1_000_000
MAX_HIDDEN_NEURONS = 1_000

#: Number options that may be left unset (``None``).
UNSET_NUMBERS = ("sigmoid_slope",)

#: Names of the 22 sensory inputs of decisions C1 (SI-0 .. SI-21), in input order.
BASE_INPUT_NAMES: tuple[str, ...] = (
    *(f"block_{t}_{q}" for t in "ABC" for q in "NSEW"),
    "demand_A", "demand_B", "demand_C",
    *(f"robot_{q}" for q in "NSEW"),
    "prev_move_x", "prev_move_y", "prev_grip",
)


@dataclass(frozen=True)
class TaskParams:
    """The collective construction task (lengths in arena units; the arena is 1 x 1)."""

    # Table III
    arena_size: float = 1.0
    robot_diameter: float = 0.02
    block_size: float = 0.01
    sensor_range: float = 0.04
    grip_range: float = 0.003
    d_max: float = 0.04
    zone_diameter: float = 0.08
    rewards: tuple[float, float, float] = (2.0, 5.0, 10.0)
    iterations: int = 3000
    hidden_neurons: int = 10
    # decisions B-F: readings of what the paper leaves open
    zone_center: tuple[float, float] = (0.5, 0.5)
    min_observation_distance: float = 0.01
    build_mode: str = "sequential"
    move_mode: str = "formula"
    robot_collisions: bool = True
    require_push: bool = False
    time_decay: float = 0.9
    cooperator_credit: str = "split"
    # model readings (decisions N): each off in the literal reading
    hidden_bias: bool = False
    output_bias: bool = False
    #: Slope of every hidden and output unit of both methods' controllers (the dense CONE-2
    #: networks and the NEAT graphs); ``None``: each method's own unit, CONE-2's plain
    #: logistic (1.0, decisions D1) and NEAT's steepened one (4.9, H6).
    sigmoid_slope: float | None = None
    motor_noise: float = 0.0
    walls: str = "clamp"
    wall_sensing: bool = False
    holding_input: bool = False
    zone_sensor: str = "none"
    delivery_credit: float = 0.0
    # cooperation readings (decisions P2, P3): each off in the literal reading
    structure_visible: bool = False
    group_motion: str = "mean"
    #: Model reading the options started from (informational; set by :meth:`from_model`).
    model: str = field(default="literal", compare=False)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in UNSET_NUMBERS:
                if value is not None:
                    _check_type(f.name, value, 1.0)
            else:
                _check_type(f.name, value, f.default)
        positive = ("arena_size", "robot_diameter", "block_size", "sensor_range", "d_max",
                    "zone_diameter", "min_observation_distance", "sigmoid_slope")
        for name in positive:
            if getattr(self, name) is not None and not getattr(self, name) > 0:
                raise InputError(f"task.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("grip_range", "motor_noise", "delivery_credit"):
            if getattr(self, name) < 0:
                raise InputError(f"task.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.arena_size != 1.0:
            raise InputError("task.arena_size: only the 1 x 1 arena is supported")
        if not 0 <= self.time_decay <= 1:
            raise InputError(f"task.time_decay must be in [0, 1], got {self.time_decay}")
        for name, high in (("iterations", MAX_ITERATIONS),
                           ("hidden_neurons", MAX_HIDDEN_NEURONS)):
            if not 1 <= getattr(self, name) <= high:
                raise InputError(f"task.{name} must be in 1..{high:,}, "
                                 f"got {getattr(self, name)!r}")
        if any(r <= 0 for r in self.rewards):
            raise InputError(f"task.rewards must be positive, got {self.rewards}")
        for name, allowed in CHOICES.items():
            if getattr(self, name) not in allowed:
                raise InputError(
                    f"task.{name} must be one of {', '.join(allowed)}, "
                    f"got {getattr(self, name)!r}"
                )
        x, y = self.zone_center
        r = self.zone_diameter / 2
        if not (r <= x <= 1 - r and r <= y <= 1 - r):
            raise InputError(f"task.zone_center {self.zone_center} puts the zone outside")
        if self.wall_sensing and self.walls == "torus":
            raise InputError("task.wall_sensing needs walls = clamp (a torus has none)")

    # ------------------------------------------------------------------ derived values
    @property
    def robot_radius(self) -> float:
        return self.robot_diameter / 2

    @property
    def block_radius(self) -> float:
        """Blocks are squares; every distance test treats them as discs (decisions B2)."""
        return self.block_size / 2

    @property
    def zone_radius(self) -> float:
        return self.zone_diameter / 2

    @property
    def grip_reach(self) -> float:
        """Largest centre distance at which a robot can grip a block (edge to edge, D4)."""
        return self.robot_radius + self.block_radius + self.grip_range

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the controller inputs, in order: the 22 of C1, then the reading's extras."""
        names = list(BASE_INPUT_NAMES)
        if self.holding_input:
            names.append("holding")
        if self.zone_sensor != "none":
            names += [f"zone_{q}" for q in "NSEW"]
        return tuple(names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    def network_layout(self) -> DenseLayout:
        """The CONE-2 controller of this model (decisions D1 plus the bias/slope readings):
        ``DenseLayout``'s plain logistic unless ``sigmoid_slope`` is set."""
        layout = DenseLayout(self.n_inputs, self.hidden_neurons, 3, self.hidden_bias,
                             self.output_bias)
        if self.sigmoid_slope is None:
            return layout
        return dataclasses.replace(layout, slope=self.sigmoid_slope)

    # ------------------------------------------------------------------ construction
    def replace(self, **options: Any) -> TaskParams:
        """A copy with ``options`` changed (each validated; a list, as TOML and JSON give
        them, is taken for a tuple)."""
        unknown = sorted(set(options) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise InputError(f"unknown task option {unknown[0]!r}")
        return dataclasses.replace(self, **{k: tuple(v) if isinstance(v, list) else v
                                            for k, v in options.items()})

    @classmethod
    def from_model(cls, model: str = "literal", **options: Any) -> TaskParams:
        """The options of a named model reading, then ``options`` on top."""
        model = model_name(model)
        return cls(model=model).replace(**{**MODELS[model], **options})

    def to_dict(self) -> dict[str, Any]:
        """Every option as JSON values."""
        return {k: list(v) if isinstance(v, tuple) else v
                for k, v in dataclasses.asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TaskParams:
        """Inverse of :meth:`to_dict`."""
        if not isinstance(d, dict):
            raise InputError(f"task options must be a mapping of names to values, got {d!r:.60}")
        return cls().replace(**d)


def _check_type(name: str, value: Any, default: Any) -> None:
    """``value`` is of the kind of the option's default (a bool, an integer, a bounded number
    (:func:`~conevo.validation.is_bounded`), a string, or as many bounded numbers as the
    default tuple)."""
    if isinstance(default, bool):
        check_bool("task", name, value)
    elif isinstance(default, int):
        require(is_int(value), "task", name, value, "an integer")
    elif isinstance(default, float):
        require(is_bounded(value), "task", name, value, BOUNDED)
    elif isinstance(default, str):
        require(isinstance(value, str), "task", name, value, "a string")
    else:  # tuples of numbers
        require(isinstance(value, tuple) and len(value) == len(default)
                and all(is_bounded(v) for v in value), "task", name, value,
                f"{len(default)} numbers, each {BOUNDED}")


#: Named model readings: option sets on top of the defaults; once shipped, a preset never
#: changes meaning. ``plausible`` is the smallest set of departures with which both methods
#: beat the random floor in environments 1 and 6 (``docs/results/readings/``): a wrapping
#: arena and Gaussian motor noise. ``cooperative`` adds one neuron model for both methods
#: (decisions P4) and the readings under which evolved teams come closest to joining blocks
#: together (``docs/results/cooperation/``): the structure as a landmark, pushes that add up,
#: a zone sensor and a holding input: a robot with 27 inputs, 5 more than Table III's 22.
#: ``paper_robot`` is ``cooperative`` on the paper's robot (decisions P12): Table III's 22
#: inputs and 3 outputs, the same neuron model, the structure as a landmark and pushes that
#: add up; of the 22-input readings swept at x5 it is the one under which both methods come
#: closest to cooperating (``docs/results/paper-robot/``). ``paper_minimal`` is
#: ``paper_robot`` with the pushes of several holders averaged (the default, P3): one reading
#: fewer, and the smallest set found under which both methods cooperate above the random
#: floor in environment 6 (at x25, ``docs/results/paper-robot/structure-x25/``, P12).
_PLAUSIBLE = {"walls": "torus", "motor_noise": 0.005}
_PAPER_MINIMAL = {**_PLAUSIBLE, "sigmoid_slope": 4.9, "hidden_bias": True, "output_bias": True,
                  "structure_visible": True}
_PAPER_ROBOT = {**_PAPER_MINIMAL, "group_motion": "sum"}
MODELS: dict[str, dict[str, Any]] = {
    "literal": {},
    "plausible": _PLAUSIBLE,
    "cooperative": {**_PAPER_ROBOT, "zone_sensor": "binary", "holding_input": True},
    "paper_robot": _PAPER_ROBOT,
    "paper_minimal": _PAPER_MINIMAL,
}

#: The reading the shipped ``first``, ``quick`` and ``paper`` profiles start from (their
#: ``model = "preferred"``): the project's recommended reading, named in this one place so that
#: a better preset replaces it with one edit. What is stored (``config.json``, ``study.json``)
#: records the reading's own name, never the alias, so a switch changes no stored result.
PREFERRED_MODEL = "paper_minimal"
#: The alias of :data:`PREFERRED_MODEL` in profiles, ``--set task.model=`` and ``--model``.
PREFERRED = "preferred"


def model_names() -> str:
    """The readings as a user may name them: ``"literal, plausible, cooperative,
    paper_robot, paper_minimal, preferred (= paper_minimal)"``."""
    return f"{', '.join(MODELS)}, {PREFERRED} (= {PREFERRED_MODEL})"


def model_name(name: Any) -> str:
    """The reading ``name`` asks for (``preferred`` resolved to :data:`PREFERRED_MODEL`);
    ``ValueError`` naming the readings, and the closest one, for any other name."""
    if name == PREFERRED:
        return PREFERRED_MODEL
    if not isinstance(name, str) or name not in MODELS:
        hint = did_you_mean(name, [*MODELS, PREFERRED]) if isinstance(name, str) else ""
        raise InputError(f"unknown model {name!r}{hint}: choose one of {model_names()}")
    return name
