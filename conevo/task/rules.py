"""The construction rules as lookup tables shared by both engines.

The structure is a window ``[lo, hi)`` of schema positions (``lo = hi = 0`` when empty). In
``sequential`` mode (decisions E1) it grows only at the right and ``lo`` stays 0; in
``two_ended`` mode the first block may take any schema position and the window grows at either
end. Both engines look the rules up in the same two tables, computed here once per
environment, so the rules live in one place:

* ``demand[lo, hi, type]``: the block-demand inputs (decisions C5);
* ``join[lo, hi, type] = (new_lo, new_hi, robots)``: where a block of ``type`` would join and
  how many holders that needs (Table II); ``robots = 0`` when it cannot join now.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from conevo.task.environments import REWARDS, Environment
from conevo.validation import InputError


@dataclass(frozen=True)
class RuleTables:
    demand: np.ndarray  # [n+1, n+1, 3] float64
    join: np.ndarray    # [n+1, n+1, 3, 3] int64: new_lo, new_hi, robots required
    length: int         # blocks in the schema


def _first_other(types: list[int], than: int) -> int:
    """The first type in ``types`` that differs from ``than`` (-1 if none)."""
    return next((t for t in types if t != than), -1)


def demand_inputs(schema: list[int], lo: int, hi: int, mode: str) -> np.ndarray:
    """Block-demand inputs (A, B, C) for a structure ``[lo, hi)`` of ``schema`` (type indices).

    1.0 for each type that can join next (at an open end), 0.5 for the first different type
    after it at that end, 0.0 otherwise; with two ends a type takes the larger value.
    """
    out = np.zeros(3)
    n = len(schema)
    if hi - lo == n:
        return out
    if mode == "sequential":
        ends = [(schema[hi], schema[hi + 1:])]
    elif hi == lo:  # two_ended, nothing built: any type of the schema may be the seed
        ends = [(t, []) for t in sorted(set(schema))]
    else:
        ends = []
        if lo > 0:
            ends.append((schema[lo - 1], schema[: lo - 1][::-1]))
        if hi < n:
            ends.append((schema[hi], schema[hi + 1:]))
    for nxt, beyond in ends:
        after = _first_other(beyond, nxt)
        if after >= 0:
            out[after] = max(out[after], 0.5)
    for nxt, _ in ends:
        out[nxt] = 1.0
    return out


def _join(schema: list[int], robots: np.ndarray, lo: int, hi: int, t: int, mode: str):
    n = len(schema)
    if hi - lo == n:
        return (lo, hi, 0)
    if hi == lo:
        if mode == "sequential":
            return (0, 1, 1) if schema[0] == t else (0, 0, 0)
        if t not in schema:
            return (0, 0, 0)
        p = schema.index(t)  # the seed takes the first position of its type
        return (p, p + 1, 1)
    options = []
    if hi < n and schema[hi] == t:
        options.append((robots[t, schema[hi - 1]], 0, (lo, hi + 1)))
    if mode == "two_ended" and lo > 0 and schema[lo - 1] == t:
        options.append((robots[t, schema[lo]], 1, (lo - 1, hi)))
    if not options:
        return (lo, hi, 0)
    need, _, (new_lo, new_hi) = min(options)  # fewest robots; ties: the right end
    return (new_lo, new_hi, int(need))


def rule_tables(env: Environment, build_mode: str) -> RuleTables:
    """The demand and join tables of ``env`` under ``build_mode``."""
    if build_mode not in ("sequential", "two_ended"):
        raise InputError(f"unknown build_mode {build_mode!r}")
    schema = env.schema_types().tolist()
    robots = env.join_robots()
    n = len(schema)
    demand = np.zeros((n + 1, n + 1, 3))
    join = np.zeros((n + 1, n + 1, 3, 3), dtype=np.int64)
    for lo in range(n + 1 if build_mode == "two_ended" else 1):
        for hi in range(lo, n + 1):
            demand[lo, hi] = demand_inputs(schema, lo, hi, build_mode)
            for t in range(3):
                join[lo, hi, t] = _join(schema, robots, lo, hi, t, build_mode)
    return RuleTables(demand, join, n)


def solo_ceiling(env: Environment, build_mode: str = "sequential",
                 rewards: tuple[float, float, float] | None = None) -> float:
    """The normalised team fitness a team reaches with 1-robot joins only (the seed included).

    The structures reachable from the empty one through joins that need a single holder are
    followed in the join table; the ceiling is the largest reward among them over R_max. A
    team above it has made at least one cooperative join.
    """
    tables = rule_tables(env, build_mode)
    schema = env.schema_types()
    value = np.asarray(rewards if rewards is not None else REWARDS)[schema]
    best = 0.0
    seen = {(0, 0)}
    todo = [(0, 0)]
    while todo:
        lo, hi = todo.pop()
        best = max(best, float(value[lo:hi].sum()))
        for t in range(3):
            new_lo, new_hi, robots = tables.join[lo, hi, t]
            if robots == 1 and (new_lo, new_hi) not in seen:
                seen.add((int(new_lo), int(new_hi)))
                todo.append((int(new_lo), int(new_hi)))
    return best / env.r_max
