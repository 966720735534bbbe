"""What a batch of team trials allocates, and whether this machine can hold it.

An engine call holds, for every team trial and lifetime, the starting scenes (robot and block
positions, a noise key; drawn once, then tiled over the trials) and the outcome arrays of
:mod:`conevo.task.outcome` (per robot: decayed and undecayed fitness, shaping, grips and hold
steps of three types, switches; per lifetime: team fitness, connections, steps, connection
times). :func:`batch_bytes` counts them at 8 bytes a number, :func:`dense_bytes` the controllers
and :func:`recording_bytes` an animation's record; :func:`check_fits` refuses, before anything
is allocated, what exceeds the memory of this machine (or of its control group).
"""

from __future__ import annotations

import os
from pathlib import Path

from conevo.networks import DenseLayout
from conevo.task.environments import Environment
from conevo.validation import InputError

#: Bytes of every number the engine stores (float64 and int64).
NUMBER = 8
#: Control-group files that cap a container's memory (v2, then v1).
_CGROUP_LIMITS = ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes")


def batch_bytes(env: Environment, trials: int, lifetimes: int, robots: int,
                team: int | None = None) -> int:
    """Bytes of the scenes, trials and outcome of one engine call: scenes of ``robots``
    robots, tiled over the trials, and teams of ``team`` robots (default ``robots``)."""
    team = robots if team is None else team
    scenes = 2 * robots + 2 * env.n_blocks + 1           # positions and the noise key
    outcome = team * (3 + 3 + 3 + 1 + 3) + 3 + len(env.schema)
    per_lifetime = scenes + 2 * team + outcome            # the trials' copy of the team's starts
    return NUMBER * (trials * lifetimes * per_lifetime + trials * team)


def dense_bytes(layout: DenseLayout, networks: int) -> int:
    """Bytes of ``networks`` sets of neuron genotypes and the dense networks built from them."""
    per_neuron = layout.neuron_genes + layout.n_inputs + layout.n_outputs + 2
    return NUMBER * networks * layout.n_hidden * per_neuron


def recording_bytes(env: Environment, iterations: int, robots: int) -> int:
    """Bytes of a lifetime recorded step by step for an animation."""
    return NUMBER * (iterations + 1) * (3 * robots + 3 * env.n_blocks + 1)


def memory_limit() -> int:
    """Bytes this process may use: the physical memory, or less where a control group caps
    it."""
    limit = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    for name in _CGROUP_LIMITS:
        try:
            text = Path(name).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            limit = min(limit, int(text))
    return limit


def gib(nbytes: float) -> str:
    """``nbytes`` in GiB, for messages."""
    return f"{nbytes / 2**30:,.1f} GiB"


def check_fits(nbytes: int, what: str, most: str | None = None) -> None:
    """Raise ``ValueError`` naming ``what`` (and ``most``, what takes most of it) when
    ``nbytes`` exceed :func:`memory_limit`."""
    limit = memory_limit()
    if nbytes > limit:
        raise InputError(f"{what} would need about {gib(nbytes)} of memory, more than the "
                         f"{gib(limit)} of this machine"
                         + (f"; most of it for {most}" if most else ""))
