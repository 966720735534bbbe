"""Checks every configuration uses on its fields, so that a bad value reads the same everywhere.

A configuration (``TaskParams``, ``CONE2Config``, ``ESPConfig``, ``Breeding``, ``NEATConfig``,
a profile's ``run`` section) validates itself on construction and raises one ``ValueError``
naming the field: ``OWNER.NAME must be NEED, got VALUE`` (``owner`` is the configuration,
``task`` or ``run`` for the sections of a profile, so that the message names the key a user
sets with ``--set``). Booleans are never numbers here, although Python counts them as ints.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Collection, Iterable
from typing import Any, NoReturn

import numpy as np


def fail_field(owner: str, name: str, value: Any, need: str) -> NoReturn:
    """Raise the ``ValueError`` of a field that is not what it must be."""
    raise ValueError(f"{owner}.{name} must be {need}, got {value!r}")


def require(ok: bool, owner: str, name: str, value: Any, need: str) -> None:
    """:func:`fail_field` unless ``ok``: for the checks the typed helpers below do not cover."""
    if not ok:
        fail_field(owner, name, value, need)


def is_int(value: Any) -> bool:
    """An integer (Python's or NumPy's), not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def is_real(value: Any) -> bool:
    """A real number (Python's or NumPy's, integers included), not a bool."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def is_finite(value: Any) -> bool:
    """A real number that is neither NaN nor infinite."""
    return is_real(value) and math.isfinite(value)


def check_int(owner: str, name: str, value: Any, minimum: int = 1,
              maximum: int | None = None) -> None:
    """An integer in ``minimum..maximum`` (no upper bound when ``maximum`` is None)."""
    if maximum is None:
        require(is_int(value) and value >= minimum, owner, name, value,
                f"an integer >= {minimum}")
    else:
        require(is_int(value) and minimum <= value <= maximum, owner, name, value,
                f"an integer in {minimum}..{maximum:,}")


def check_positive(owner: str, name: str, value: Any) -> None:
    """A finite number > 0."""
    require(is_finite(value) and value > 0, owner, name, value, "a positive finite number")


def check_probability(owner: str, name: str, value: Any) -> None:
    """A number in [0, 1]."""
    require(is_real(value) and 0.0 <= value <= 1.0, owner, name, value,
            "a probability in [0, 1]")


def check_bool(owner: str, name: str, value: Any) -> None:
    """``True`` or ``False`` (not 0 or 1)."""
    require(isinstance(value, bool), owner, name, value, "a bool")


def check_choice(owner: str, name: str, value: Any, options: Collection[str]) -> None:
    """One of ``options``."""
    require(value in options, owner, name, value,
            "one of " + ", ".join(repr(o) for o in options))


def check_int_option(name: str, value: Any, minimum: int = 1) -> None:
    """An integer option of a command (``robots`` for ``--robots``) of at least ``minimum``,
    named as the command line spells it."""
    if not is_int(value) or value < minimum:
        raise ValueError(f"--{name} must be an integer >= {minimum}, got {value!r}")


def closest(word: str, choices: Iterable[str]) -> list[str]:
    """The choices closest to a misspelt ``word`` (at most three, best first): what a "did
    you mean" names."""
    return difflib.get_close_matches(word, list(choices), n=3, cutoff=0.6)


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``" (did you mean X?)"`` for the choice closest to ``word``, or ``""`` when none is
    close: the end of an error message about a misspelt name."""
    found = closest(word, choices)
    return f" (did you mean {' or '.join(found[:2])}?)" if found else ""
