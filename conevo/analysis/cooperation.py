"""Cooperation in a study: did the fittest teams make cooperative joins, and how many?

A *cooperative join* is one that required 2 or 3 robots holding the block (Table II: B-C and
B-B joins); the seed and A-B joins need one robot, so a team can earn up to the environment's
*solo ceiling* without ever cooperating. Each run records, for its fittest team re-evaluated
on fresh lifetimes, the cooperative joins per lifetime, the block-steps during which a block
was held by two or more robots, and the team fitness those joins earned (``final.json``).

A method *cooperated* in an environment when the per-run cooperative joins per lifetime lie
above those of the random-controller teams of the floor: one-sided Welch t-test, p < 0.05
(:func:`conevo.analysis.statistics.p_greater`). The claims about cooperation are only judged
where at least one method cooperated (docs/analysis.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from conevo.analysis.loading import StudyResults
from conevo.analysis.statistics import ALPHA, NAN, mean_sd, p_greater

#: What :func:`cooperation_status` says of an environment.
COOPERATED = "cooperated"
NEITHER = "neither method cooperated"
NOT_RECORDED = "cooperation not recorded"
NOT_RUN = "not run"
#: Why a cooperation claim is undecided in an environment, by status.
UNDECIDED_WHY = {
    NEITHER: "neither method cooperated (no cooperative joins above the random floor)",
    NOT_RECORDED: "cooperation not recorded (the study was written by a conevo that did not "
                  "record it)",
    NOT_RUN: "not run",
}


@dataclass(frozen=True)
class CooperationCell:
    """The cooperation of one method's fittest teams in one environment (means over runs)."""

    env: int
    method: str
    runs: int
    joins: float                # cooperative joins per lifetime
    joins_sd: float
    co_hold_steps: float        # block-steps with >= 2 holders per lifetime
    cooperative_fitness: float  # team fitness earned by cooperative joins
    team_fitness: float
    floor_joins: float          # the random teams' cooperative joins per lifetime
    p_value: float              # one-sided Welch, joins > the random teams'

    @property
    def share(self) -> float:
        """The part of the team fitness that came from cooperative joins (NaN at 0)."""
        return self.cooperative_fitness / self.team_fitness if self.team_fitness > 0 else NAN

    @property
    def cooperated(self) -> bool:
        return bool(self.p_value < ALPHA)


def cooperation_cells(study: StudyResults) -> dict[tuple[int, str], CooperationCell]:
    """A cell per environment and method with finished runs (none if not recorded)."""
    if not study.cooperation_recorded:
        return {}
    cells = {}
    for env in study.envs:
        floor = study.floors.get(env, {}).get("cooperative_joins_per_team")
        for method in study.methods:
            runs = study.select(env, method)
            if not runs:
                continue
            joins = [r.cooperation("cooperative_joins") for r in runs]
            mean, sd, n = mean_sd(joins)
            cells[(env, method)] = CooperationCell(
                env, method, n, mean, sd,
                mean_sd([r.cooperation("co_hold_steps") for r in runs])[0],
                mean_sd([r.cooperation("cooperative_fitness") for r in runs])[0],
                mean_sd([r.team_fitness for r in runs])[0],
                NAN if floor is None else mean_sd(floor)[0],
                NAN if floor is None else p_greater(joins, floor))
    return cells


def cooperation_status(study: StudyResults, env: int,
                       cells: dict[tuple[int, str], CooperationCell]) -> str:
    """Whether either method cooperated in ``env`` (one of the statuses above)."""
    if env not in study.envs or not any(study.select(env, m) for m in study.methods):
        return NOT_RUN
    if not study.cooperation_recorded:
        return NOT_RECORDED
    found = [c for (e, _), c in cells.items() if e == env]
    return COOPERATED if any(c.cooperated for c in found) else NEITHER


def fmt_share(value: float) -> str:
    """A share as a percentage for a table."""
    return "-" if math.isnan(value) else f"{100 * value:.0f} %"
