"""Where a run was computed: the source commit and the software stack and CPU under it.

The same seed gives the same run, bit for bit, serially, in parallel or on Ray. The engine
needs only IEEE-754 basic operations (its exponential is its own,
:mod:`conevo.networks.activation`), and the mutation noise takes the C library's scalar
``tan``, not NumPy's, whose SIMD kernels change with the CPU. What is left to the stack is the
C library and the releases of NumPy (its random distributions) and Numba, so ``config.json``
records them with the CPU, and a resume on another stack says so (docs/experiments.md, Same
seed, another machine).
"""

from __future__ import annotations

import platform
from importlib import metadata
from pathlib import Path

from conevo.source import git_commit

__all__ = ["STACK_PACKAGES", "cpu_model", "git_commit", "software_stack", "stack_changes"]

#: The packages whose release can change a run's arithmetic.
STACK_PACKAGES = ("numpy", "numba", "llvmlite")


def cpu_model() -> str:
    """The CPU's model name (Linux's ``/proc/cpuinfo``), else what ``platform`` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def software_stack() -> dict[str, str]:
    """Python, the CPU, the C library and the packages of :data:`STACK_PACKAGES`, as strings."""
    stack = {"python": platform.python_version(), "machine": platform.machine(),
             "cpu": cpu_model(), "libc": " ".join(platform.libc_ver()).strip() or "unknown"}
    for name in STACK_PACKAGES:
        try:
            stack[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            stack[name] = "absent"
    return stack


def stack_changes(stored: dict[str, str] | None, current: dict[str, str]) -> list[str]:
    """``key stored -> current`` for each entry that differs; empty when ``stored`` is None
    (a folder written before stacks were recorded) or the two agree."""
    if not stored:
        return []
    return [f"{key} {stored.get(key, '?')} -> {value}" for key, value in current.items()
            if stored.get(key) != value]
