"""Do a team's robots behave differently? A permutation test that identical robots pass.

The labels of decisions J3 call a team heterogeneous as soon as two robots are labelled
specialists of different types. Ten clones of one network that grip a few B and C blocks per
lifetime get such labels by chance (a robot with one grip in a lifetime has S = 0 there), so
the labels alone cannot tell a team of specialists from a team of clones. This test asks the
question the labels mean to answer: do the robots grip different block types?

Statistic: the chi-square statistic of the robots x block types table of grips pooled over
the evaluation lifetimes (robots that never gripped and types nobody gripped left out).
Null hypothesis: the robots are exchangeable, as clones are (their start places are drawn
alike and no rule of the task depends on a robot's index). Under it, permuting which robot
did what *within each lifetime* leaves the joint distribution of the logs unchanged, so the
p-value of the observed statistic among :data:`PERMUTATIONS` such permutations is exact at
any sample size, however the grips of one lifetime depend on each other (a robot re-gripping
the block it just let go, two robots on one block). Lifetimes are never mixed.

A team is *heterogeneous* under the ``test`` rule (decisions P8, the default of Table IV and
C4) when its labels hold at least two specialisations **and** the test rejects exchangeable
robots at :data:`ALPHA`; the ``labels`` rule is J3 alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from conevo.validation import InputError

#: Permutations per test: the p-value's resolution is 1 / (PERMUTATIONS + 1).
PERMUTATIONS = 1999
#: Level at which the test rejects exchangeable robots.
ALPHA = 0.05
#: How a team is called heterogeneous: J3's labels alone, or labels and the test (P8).
RULES = ("test", "labels")


def check_rule(rule: str) -> str:
    """``rule`` if it is one of :data:`RULES`, else a ``ValueError`` naming them."""
    if rule not in RULES:
        raise InputError(f"unknown heterogeneity rule {rule!r}: choose one of "
                         f"{', '.join(RULES)}")
    return rule


def chi_square(tables: np.ndarray) -> np.ndarray:
    """The chi-square statistic of each robots x types table of ``tables [..., R, 3]``,
    over the robots and types with any grips (0 when fewer than two of either)."""
    t = np.asarray(tables, dtype=float)
    rows = t.sum(axis=-1, keepdims=True)
    cols = t.sum(axis=-2, keepdims=True)
    total = rows.sum(axis=-2, keepdims=True)
    expected = rows * cols / np.where(total > 0, total, 1.0)
    used = expected > 0
    cells = np.where(used, (t - expected) ** 2 / np.where(used, expected, 1.0), 0.0)
    return cells.sum(axis=(-1, -2))


@dataclass(frozen=True)
class HomogeneityTest:
    """The permutation test of one team's grips."""

    statistic: float   # chi-square of the pooled robots x types table
    p_value: float     # share of permutations at least as extreme (the observed one counted)
    permutations: int  # 0 when there was nothing to test (then p = 1)


def homogeneity_test(grips, permutations: int = PERMUTATIONS,
                     rng: np.random.Generator | None = None) -> HomogeneityTest:
    """Test whether the robots of a team grip the block types alike.

    ``grips [L, R, 3]``: grips of A, B, C per lifetime and robot (``final.json``'s
    ``grips``). ``rng`` draws the permutations (default: seed 0, so that a report is the same
    every time it is written). With fewer than two robots or two block types gripped there is
    nothing to tell apart: p = 1.
    """
    g = np.asarray(grips, dtype=np.int64)
    if g.ndim != 3 or g.shape[2] != 3 or g.size == 0 or (g < 0).any():
        raise InputError(f"grips must be [lifetimes, robots, 3] counts, got shape {g.shape}")
    if not isinstance(permutations, int) or permutations < 1:
        raise InputError(f"permutations must be a positive integer, got {permutations!r}")
    observed = float(chi_square(g.sum(axis=0)))
    pooled = g.sum(axis=0)
    if (pooled.sum(axis=1) > 0).sum() < 2 or (pooled.sum(axis=0) > 0).sum() < 2:
        return HomogeneityTest(observed, 1.0, 0)
    rng = np.random.default_rng(0) if rng is None else rng
    lifetimes, robots, _ = g.shape
    order = np.argsort(rng.random((permutations, lifetimes, robots)), axis=2)
    shuffled = g[np.arange(lifetimes)[None, :, None], order]  # [P, L, R, 3]
    null = chi_square(shuffled.sum(axis=1))
    # ties within rounding count as "at least as extreme"
    extreme = int((null >= observed * (1 - 1e-9)).sum())
    return HomogeneityTest(observed, (1 + extreme) / (1 + permutations), permutations)


def is_heterogeneous_team(labels_heterogeneous: bool, test: HomogeneityTest,
                          rule: str = "test") -> bool:
    """The team's verdict under ``rule`` from its labels' verdict (J3) and its test."""
    check_rule(rule)
    if rule == "labels":
        return labels_heterogeneous
    return labels_heterogeneous and test.p_value < ALPHA
