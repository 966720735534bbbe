"""The methods conevo compares: one :class:`MethodSpec` each, registered here by name.

A method is how it meets the task (a subclass of :class:`conevo.experiments.methods.Method`:
its profile section's keys, its configuration class, how it builds and restores its strategy,
its teams, its credit and its memory cost) and what every layer reads of it without importing
that class: the name that ``--method``, profile sections and file keys use, a seed id, and how
the analysis draws it. The class is named by its import path and imported when a run needs
it, so that the analysis, which reads files only, can list the methods without importing the
task or the algorithms.

A new method is one file (its ``Method`` subclass) and one :func:`register` call. Its
``seed_id`` is the method's word in the entropy of its runs' seeds
(:func:`conevo.experiments.study.run_seed`): fixed once, it never depends on the order methods
are registered or listed in, and it must differ from every other method's (CONE-2's is 0 and
NEAT's 1, the seeds of every study).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from conevo.validation import InputError, did_you_mean


@dataclass(frozen=True)
class MethodSpec:
    """One method, as every layer names and draws it."""

    #: What ``--method``, a profile's section and the files (``results.csv``) call it.
    name: str
    #: Its word in its runs' seeds: never reused, never changed once a study used it.
    seed_id: int
    #: How reports and figures name it (``CONE-2``).
    label: str
    #: Its colour in the figures.
    color: str
    #: ``"module:Class"`` of its :class:`conevo.experiments.methods.Method`.
    method: str
    #: Whether its fittest teams are heterogeneous and get the homogeneous control (the same
    #: team with every robot given one controller, decisions I1).
    homogeneous_control: bool = False

    def method_class(self) -> Any:
        """Its :class:`~conevo.experiments.methods.Method` subclass, imported now."""
        module, _, name = self.method.partition(":")
        return getattr(importlib.import_module(module), name)


_METHODS: dict[str, MethodSpec] = {}


def register(spec: MethodSpec) -> MethodSpec:
    """Add a method; its name and seed id must be new (a reused seed id would give two
    methods the same runs' seeds)."""
    if not spec.name.isidentifier():
        raise InputError(f"method name {spec.name!r}: use letters, digits and _ only")
    for other in _METHODS.values():
        if spec.name == other.name or spec.seed_id == other.seed_id:
            raise InputError(f"method {spec.name!r} (seed id {spec.seed_id}) clashes with "
                             f"{other.name!r} (seed id {other.seed_id})")
    _METHODS[spec.name] = spec
    return spec


def method_names() -> tuple[str, ...]:
    """The registered methods' names, by seed id: the order of tables, rows and figures."""
    return tuple(s.name for s in sorted(_METHODS.values(), key=lambda s: s.seed_id))


def method_spec(name: str) -> MethodSpec:
    """The method called ``name``; an :class:`InputError` naming the choices otherwise."""
    try:
        return _METHODS[name]
    except (KeyError, TypeError):
        names = method_names()
        raise InputError(f"unknown method {name!r}{did_you_mean(str(name), names)}: choose "
                         f"from {', '.join(names)}") from None


register(MethodSpec("cone2", 0, "CONE-2", "#1f77b4", "conevo.experiments.methods:Cone2Method",
                    homogeneous_control=True))
register(MethodSpec("neat", 1, "NEAT", "#ff7f0e", "conevo.experiments.methods:NeatMethod"))
