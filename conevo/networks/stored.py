"""Checks of network arrays read from a file: a stored batch is used only when every array has
the shape, type and values its evaluator indexes and adds without checking."""

from __future__ import annotations

import numpy as np

from conevo.validation import InputError


def stored_array(d: dict[str, np.ndarray], name: str, ndim: int, kinds: str,
                 what: str) -> np.ndarray:
    """``d[name]`` if it has ``ndim`` dimensions and a dtype kind in ``kinds`` (``"iu"``
    integers, ``"iuf"`` numbers), else a ``ValueError`` naming it."""
    a = np.asarray(d[name])
    if a.ndim != ndim or a.dtype.kind not in kinds:
        kind = "integers" if kinds == "iu" else "numbers"
        raise InputError(f"{what} array {name} must hold {kind} in {ndim} dimensions, got "
                         f"{a.dtype} in {a.ndim}")
    return a


def stored_scalar(d: dict[str, np.ndarray], name: str, kinds: str, what: str) -> float:
    """``d[name]`` as one number of a dtype kind in ``kinds``, else a ``ValueError``."""
    return stored_array(d, name, 0, kinds, what).item()


def check_finite(arrays: dict[str, np.ndarray], what: str) -> None:
    """Raise ``ValueError`` when a weight is NaN or infinite (a unit would output NaN, and
    the task's argmax would quietly pick an arbitrary action)."""
    for name, a in arrays.items():
        if not np.isfinite(a).all():
            raise InputError(f"{what} array {name} holds NaN or infinite weights")
