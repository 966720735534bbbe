"""The behavioural specialisation metric S of the paper (§IV-D, eq. 3) and its labels.

Decisions J1-J3. Within one lifetime a robot's *grip sequence* g_1..g_m lists the block type of
each successful grip (moves, releases and failed grips are not actions of the metric). Then

    A = #{i : g_i != g_{i+1}}   (switches between gripping different types)
    N = m - 1                   (possible switches)
    S = A / N

with two edge cases: m = 0 leaves S undefined (the robot is *inactive* in that lifetime) and
m = 1 gives S = 0 (one grip is a perfect specialist). A robot's S is the mean over the
lifetimes in which it gripped (J2); a robot that never gripped is an inactive non-specialist.
Two other readings of S are options (:data:`S_READINGS`, decisions P8): ``pooled`` sums
over the lifetimes, S = ΣA / Σ(m - 1), so that a lifetime of one grip is no evidence of
specialisation (undefined when no lifetime has two grips: a non-specialist, for lack of
evidence); ``iterations`` reads the paper's example "A = 3, N = 6 ... every second iteration"
literally, N = the iterations of the lifetime less one.
S < 0.5 (Table III's threshold) labels the robot a specialist of the type it gripped most often
(ties: the type it held longest; then the first of A, B, C); otherwise it is a non-specialist.
A team is behaviourally heterogeneous when it holds at least two different specialisations (J3).

The functions take the logs a run writes (``grips``, ``switches``, ``hold_steps`` of
``final.json``); nothing here touches the simulator.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from conevo.validation import InputError

TYPES = ("A", "B", "C")
#: The label of a robot that is not a specialist (inactive robots included).
NON_SPECIALIST = "none"
#: Table III: "behavioral specialization threshold 0.5" (S below it = specialised).
THRESHOLD = 0.5
#: How a robot's S is read from its lifetimes: the per-lifetime mean of decisions J1-J2, the
#: pooled ratio, or the iterations as N (decisions P8; the module docstring).
S_READINGS = ("lifetime", "pooled", "iterations")


def degree(switches: int, grips: int) -> float:
    """S = A / (m - 1) of one lifetime; NaN when the robot never gripped (m = 0)."""
    if grips < 0 or switches < 0:
        raise InputError(f"grip and switch counts must be >= 0, got m={grips}, A={switches}")
    if switches > max(grips - 1, 0):
        raise InputError(f"{switches} switches are impossible with {grips} grips")
    if grips == 0:
        return float("nan")
    if grips == 1:
        return 0.0
    return switches / (grips - 1)


@dataclass(frozen=True)
class Behaviour:
    """One robot's specialisation over the evaluation lifetimes."""

    s: float                 # S under the reading (NaN where undefined: no grips, or too few)
    label: str               # "A", "B", "C" or NON_SPECIALIST
    grips: tuple[int, int, int]       # total grips of A, B, C blocks
    hold_steps: tuple[int, int, int]  # total iterations holding A, B, C blocks
    active_lifetimes: int    # lifetimes with at least one grip

    @property
    def inactive(self) -> bool:
        return self.active_lifetimes == 0


def check_s_reading(reading: str) -> str:
    """``reading`` if it is one of :data:`S_READINGS`, else a ``ValueError`` naming them."""
    if reading not in S_READINGS:
        raise InputError(f"unknown S reading {reading!r}: choose one of "
                         f"{', '.join(S_READINGS)}")
    return reading


def robot_degree(grips: np.ndarray, switches: np.ndarray, reading: str = "lifetime",
                 steps: np.ndarray | None = None) -> float:
    """A robot's S over its lifetimes (``grips [L]`` grips per lifetime, ``switches [L]``)
    under ``reading``; NaN where it is undefined. ``steps [L]``, the iterations each
    lifetime ran, is needed by the ``iterations`` reading."""
    check_s_reading(reading)
    # every reading checks the counts of each lifetime (degree names impossible ones)
    per_life = np.array([degree(int(x), int(m)) for x, m in zip(switches, grips)])
    if reading == "pooled":
        possible = int(np.maximum(grips - 1, 0).sum())
        return float(switches.sum()) / possible if possible else float("nan")
    if reading == "iterations":
        if steps is None or len(steps) != len(grips):
            raise InputError("the iterations reading of S needs the steps of every lifetime")
        per_life = np.where(grips > 0, switches / np.maximum(np.asarray(steps) - 1, 1), np.nan)
    return float(np.nanmean(per_life)) if np.isfinite(per_life).any() else float("nan")


def robot_behaviour(grips: Any, switches: Any, hold_steps: Any, reading: str = "lifetime",
                    steps: Any = None) -> Behaviour:
    """The behaviour of one robot from its per-lifetime logs.

    ``grips [L, 3]`` and ``hold_steps [L, 3]`` count per block type, ``switches [L]``;
    ``reading`` and ``steps [L]`` as :func:`robot_degree` takes them.
    """
    g = _counts(grips, "grips", 2)
    a = _counts(switches, "switches", 1)
    h = _counts(hold_steps, "hold_steps", 2)
    if g.shape[1] != 3 or h.shape != g.shape or a.shape != g.shape[:1]:
        raise InputError(f"per-lifetime logs disagree in shape: grips {g.shape}, switches "
                         f"{a.shape}, hold_steps {h.shape}")
    s = robot_degree(g.sum(axis=1), a, reading, None if steps is None
                     else _counts(steps, "steps", 1))
    active = int((g.sum(axis=1) > 0).sum())
    total, held = g.sum(axis=0), h.sum(axis=0)
    label = NON_SPECIALIST
    if active and s < THRESHOLD:  # NaN (undefined) compares False: a non-specialist
        # lexsort's last key is the primary one; negate to rank most grips, then longest hold
        label = TYPES[int(np.lexsort((np.arange(3), -held, -total))[0])]
    return Behaviour(s, label, tuple(int(x) for x in total), tuple(int(x) for x in held),
                     active)


def team_behaviour(logs: Mapping[str, Any], reading: str = "lifetime") -> list[Behaviour]:
    """Every robot's behaviour from a ``final.json``-like mapping, S read by ``reading``.

    ``logs["grips"] [L][R][3]``, ``logs["switches"] [L][R]``, ``logs["hold_steps"] [L][R][3]``
    and, for the ``iterations`` reading, ``logs["steps"] [L]``.
    """
    check_s_reading(reading)
    try:
        g = _counts(logs["grips"], "grips", 3)
        a = _counts(logs["switches"], "switches", 2)
        h = _counts(logs["hold_steps"], "hold_steps", 3)
    except KeyError as exc:
        raise InputError(f"the logs lack {exc}") from None
    if a.shape != g.shape[:2] or h.shape != g.shape:
        raise InputError(f"per-lifetime logs disagree in shape: grips {g.shape}, switches "
                         f"{a.shape}, hold_steps {h.shape}")
    steps = None
    if reading == "iterations":
        if "steps" not in logs:
            raise InputError("the logs lack 'steps' (the iterations reading of S needs them)")
        steps = _counts(logs["steps"], "steps", 1)
    return [robot_behaviour(g[:, r], a[:, r], h[:, r], reading, steps)
            for r in range(g.shape[1])]


def composition(labels: Sequence[str]) -> dict[str, int]:
    """Robots per label: ``{"A": n, "B": n, "C": n, "none": n}`` (a Table IV row)."""
    unknown = set(labels) - set(TYPES) - {NON_SPECIALIST}
    if unknown:
        raise InputError(f"unknown label {sorted(unknown)[0]!r}")
    return {t: sum(1 for x in labels if x == t) for t in (*TYPES, NON_SPECIALIST)}


def is_heterogeneous(labels: Sequence[str]) -> bool:
    """True when the labels hold at least two different specialisations (J3)."""
    return len(set(labels) & set(TYPES)) >= 2


def _counts(value: Any, name: str, ndim: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of counts") from None
    if arr.ndim != ndim or arr.size == 0:
        raise InputError(f"{name} must be a non-empty {ndim}-d array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr != np.round(arr)):
        raise InputError(f"{name} must hold non-negative integer counts")
    return arr.astype(np.int64)
