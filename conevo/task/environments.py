"""The ten environments of Table I and the joining rule of Table II.

Table I's schemas for environments 6-10 are printed with Cyrillic letters (decisions A1) and
environment 9's schema has nine characters for ten blocks (A2); both are read as below, and a
test checks that every schema's letter counts equal the block counts of its row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from conevo.validation import InputError

BLOCK_TYPES = "ABC"
#: Reward of a connected block of type A, B, C (Table III).
REWARDS = (2.0, 5.0, 10.0)


def robots_required(a: str, b: str) -> int:
    """Robots that must hold a block of type ``a`` to join it to a neighbour of type ``b``.

    Table II: A-B joins need 1 robot, B-C 2, B-B 3 (symmetric). Other pairs never occur in the
    schemas and are illegal.
    """
    pair = frozenset((a, b))
    table = {frozenset("AB"): 1, frozenset("BC"): 2, frozenset("B"): 3}
    if pair not in table:
        raise InputError(f"blocks of types {a} and {b} cannot be joined (Table II)")
    return table[pair]


@dataclass(frozen=True)
class Environment:
    """A block distribution and the construction schema the blocks must follow."""

    id: int
    schema: str
    blocks: tuple[int, int, int]  # counts of A, B, C blocks in the arena

    def __post_init__(self) -> None:
        if not self.schema or set(self.schema) - set(BLOCK_TYPES):
            raise InputError(f"schema must be a non-empty string over A, B, C: {self.schema!r}")
        for a, b in zip(self.schema, self.schema[1:]):
            robots_required(a, b)
        if any(self.schema.count(t) > n for t, n in zip(BLOCK_TYPES, self.blocks)):
            raise InputError(f"schema {self.schema} needs more blocks than {self.blocks}")

    @property
    def n_blocks(self) -> int:
        return sum(self.blocks)

    @property
    def r_max(self) -> float:
        """The largest team fitness: the rewards of every block of the schema (decisions F1)."""
        return float(sum(REWARDS[BLOCK_TYPES.index(t)] for t in self.schema))

    def block_types(self) -> np.ndarray:
        """Type index (0 = A, 1 = B, 2 = C) of each block: all A's, then B's, then C's."""
        return np.repeat(np.arange(3), self.blocks).astype(np.int64)

    def schema_types(self) -> np.ndarray:
        """The schema as type indices."""
        return np.array([BLOCK_TYPES.index(t) for t in self.schema], dtype=np.int64)

    def join_robots(self) -> np.ndarray:
        """``[3, 3]`` table of robots required to join type i to type j (0 where illegal)."""
        table = np.zeros((3, 3), dtype=np.int64)
        for i, a in enumerate(BLOCK_TYPES):
            for j, b in enumerate(BLOCK_TYPES):
                try:
                    table[i, j] = robots_required(a, b)
                except ValueError:
                    table[i, j] = 0
        return table

    def to_json(self) -> dict:
        return {
            "id": self.id,
            "schema": self.schema,
            "blocks": dict(zip(BLOCK_TYPES, self.blocks)),
            "r_max": self.r_max,
        }


ENVIRONMENTS: dict[int, Environment] = {
    e.id: e
    for e in (
        Environment(1, "ABABABABAB", (5, 5, 0)),
        Environment(2, "ABABABABCB", (4, 5, 1)),
        Environment(3, "ABABABCBCB", (3, 5, 2)),
        Environment(4, "ABABCBCBCB", (2, 5, 3)),
        Environment(5, "ABCBCBCBCB", (1, 5, 4)),
        Environment(6, "CBCBCBCBCB", (0, 5, 5)),
        Environment(7, "CBCBCBCBBB", (0, 6, 4)),
        Environment(8, "CBCBCBBBBB", (0, 7, 3)),
        Environment(9, "CBCBBBBBBB", (0, 8, 2)),  # printed "CBCBBBBBB" (decisions A2)
        Environment(10, "CBBBBBBBBB", (0, 9, 1)),
    )
}


def get_environment(env_id: int) -> Environment:
    """Environment ``env_id`` of Table I (1-10)."""
    if isinstance(env_id, bool) or not isinstance(env_id, (int, np.integer)) \
            or env_id not in ENVIRONMENTS:
        raise InputError(f"unknown environment {env_id!r}: choose 1-10 (Table I)")
    return ENVIRONMENTS[int(env_id)]
