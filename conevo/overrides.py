"""One grammar for the options a command or a profile changes: ``section.key`` or ``key``.

Every command with ``--set`` (and :func:`conevo.experiments.config.apply_overrides`) names
its sections and the keys each takes: ``run``, ``task``, ``cone2``, ``neat`` for the
experiments, ``task`` alone for the task commands, ``neat``, ``esp``, ``task`` for the
classic benchmarks. ``task.motor_noise`` names its section; a bare ``motor_noise`` is taken
for the one section that has such a key. A key no section has, or a bare key that several
have, is refused with a ``ValueError`` that says which keys were meant.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import Any

from conevo.validation import InputError, closest


def split_sections(overrides: Mapping[str, Any],
                   sections: Mapping[str, Collection[str]]) -> dict[str, dict[str, Any]]:
    """``{"motor_noise": 0.005, "cone2.credit": "team"}`` ->
    ``{"task": {"motor_noise": 0.005}, "cone2": {"credit": "team"}, ...}`` (every section,
    most of them empty)."""
    out: dict[str, dict[str, Any]] = {name: {} for name in sections}
    for key, value in overrides.items():
        section, name = locate(key, sections)
        out[section][name] = value
    return out


def locate(key: str, sections: Mapping[str, Collection[str]]) -> tuple[str, str]:
    """The (section, key) that ``key`` names; ``ValueError`` saying which keys were meant."""
    section, dot, name = key.rpartition(".")
    if dot:
        if section not in sections:
            raise InputError(f"unknown section {section!r} in {key!r} "
                             f"(sections: {', '.join(sections)})")
        if name not in sections[section]:
            raise InputError(f"unknown {section} option {name!r}{_meant(key, sections)}")
        return section, name
    owners = [s for s, keys in sections.items() if key in keys]
    if len(owners) > 1:
        raise InputError(f"{key!r} is ambiguous: give "
                         + " or ".join(f"{s}.{key}" for s in owners))
    if not owners:
        raise InputError(f"unknown option {key!r}{_meant(key, sections)}")
    return owners[0], key


def _meant(key: str, sections: Mapping[str, Collection[str]]) -> str:
    """The known keys closest to ``key`` (all of them when there are few), as the end of an
    error message."""
    qualified = [f"{s}.{k}" for s, keys in sections.items() for k in sorted(keys)]
    if len(qualified) <= 12:
        return f" (options: {', '.join(qualified)})" if qualified else " (no options)"
    names = {q: q.rpartition(".")[2] for q in qualified}
    close = closest(key.rpartition(".")[2], set(names.values()))
    meant = [q for q in qualified if names[q] in close]
    if meant:
        return f": did you mean {' or '.join(meant)}?"
    return f" (options are {', '.join(f'{s}.KEY' for s in sections)})"
