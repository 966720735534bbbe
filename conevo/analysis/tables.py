"""Table IV: the behavioural composition of the fittest team per environment and method.

The fittest team of a cell is the one of the run with the highest final team fitness (its
best-ever team re-evaluated on fresh lifetimes, decisions Z3); ties go to the lowest run index.
Its robots are labelled with :mod:`conevo.analysis.specialization` from the grips of that
evaluation (decisions J4: NEAT teams are analysed the same way as CONE-2 teams), and the team
is called heterogeneous by :mod:`conevo.analysis.heterogeneity` (its labels and, under the
``test`` rule, a permutation test that clones pass, decisions P8).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from conevo.analysis.heterogeneity import check_rule, homogeneity_test, is_heterogeneous_team
from conevo.analysis.loading import RunResult, StudyResults
from conevo.analysis.specialization import (
    NON_SPECIALIST,
    TYPES,
    check_s_reading,
    composition,
    is_heterogeneous,
    team_behaviour,
)
from conevo.registry import method_spec
from conevo.validation import InputError

#: The paper's Table IV (CONE-2 only): A, B, C specialists and non-specialists per env.
PAPER_TABLE4 = {1: (0, 0, 0, 3), 2: (4, 4, 2, 0), 3: (4, 4, 2, 0), 4: (3, 4, 3, 0),
                5: (1, 4, 5, 0), 6: (0, 5, 5, 0), 7: (0, 5, 5, 0), 8: (0, 6, 4, 0),
                9: (0, 6, 4, 0), 10: (0, 8, 2, 0)}

TABLE4_COLUMNS = ("env", "method", "run", "team_fitness", "team_size", "a_specialists",
                  "b_specialists", "c_specialists", "non_specialists", "inactive",
                  "labels_heterogeneous", "p_exchangeable", "heterogeneous")


@dataclass(frozen=True)
class Labelling:
    """How Table IV reads behaviour: the S reading and the heterogeneity rule (P8)."""

    s_reading: str = "lifetime"
    rule: str = "test"

    def __post_init__(self) -> None:
        check_s_reading(self.s_reading)
        check_rule(self.rule)


#: The labelling of Table IV unless a report asks for another: J2's S and the test rule.
DEFAULT_LABELLING = Labelling()


@dataclass(frozen=True)
class TeamComposition:
    """The labels of one fittest team, counted."""

    env: int
    method: str
    run: int
    team_fitness: float
    team_size: int
    counts: dict[str, int]    # robots per label: A, B, C, none (inactive included in none)
    inactive: int             # robots that never gripped in the evaluation
    labels_heterogeneous: bool  # two or more specialisations among the labels (J3)
    p_exchangeable: float     # the permutation test's p-value (robots grip alike)
    heterogeneous: bool       # the verdict under the labelling's rule

    @property
    def gripped(self) -> bool:
        """Whether any robot gripped at all (else there is no behaviour to label)."""
        return self.inactive < self.team_size

    def row(self) -> dict[str, Any]:
        c = self.counts
        return {"env": self.env, "method": self.method, "run": self.run,
                "team_fitness": self.team_fitness, "team_size": self.team_size,
                "a_specialists": c["A"], "b_specialists": c["B"], "c_specialists": c["C"],
                "non_specialists": c[NON_SPECIALIST], "inactive": self.inactive,
                "labels_heterogeneous": self.labels_heterogeneous,
                "p_exchangeable": self.p_exchangeable, "heterogeneous": self.heterogeneous}


def fittest_run(runs: Sequence[RunResult]) -> RunResult | None:
    """The run with the highest final team fitness (lowest run index on ties)."""
    if not runs:
        return None
    return min(runs, key=lambda r: (-r.team_fitness, r.run))


def team_composition(run: RunResult, labelling: Labelling = DEFAULT_LABELLING) -> TeamComposition:
    """The behavioural composition of a run's fittest team, from its ``final.json``."""
    try:
        robots = team_behaviour(run.final, labelling.s_reading)
        test = homogeneity_test(run.final["grips"])
    except ValueError as exc:
        raise InputError(f"damaged file {run.folder / 'final.json'}: {exc}") from None
    labels = [b.label for b in robots]
    by_labels = is_heterogeneous(labels)
    return TeamComposition(env=run.env, method=run.method, run=run.run,
                           team_fitness=run.team_fitness, team_size=len(robots),
                           counts=composition(labels),
                           inactive=sum(1 for b in robots if b.inactive),
                           labels_heterogeneous=by_labels, p_exchangeable=test.p_value,
                           heterogeneous=is_heterogeneous_team(by_labels, test, labelling.rule))


def table4(study: StudyResults, labelling: Labelling = DEFAULT_LABELLING) -> list[TeamComposition]:
    """The fittest team of every (environment, method) cell with a finished run."""
    rows = []
    for env in study.envs:
        for method in study.methods:
            best = fittest_run(study.select(env, method))
            if best is not None:
                rows.append(team_composition(best, labelling))
    return rows


def table4_csv(rows: Sequence[TeamComposition]) -> str:
    """Table IV as CSV text (columns :data:`TABLE4_COLUMNS`)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=TABLE4_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(r.row() for r in rows)
    return buf.getvalue()


def table4_markdown(rows: Sequence[TeamComposition]) -> str:
    """Table IV as a Markdown table, with the paper's CONE-2 counts beside ours."""
    body = []
    for r in rows:
        paper = PAPER_TABLE4.get(r.env) if r.method == "cone2" else None
        body.append([r.env, method_spec(r.method).label, r.run, fmt(r.team_fitness), r.team_size,
                     *(r.counts[t] for t in TYPES), r.counts[NON_SPECIALIST], r.inactive,
                     "yes" if r.labels_heterogeneous else "no", fmt(r.p_exchangeable),
                     "yes" if r.heterogeneous else "no",
                     "/".join(map(str, paper)) if paper else "-"])
    return markdown_table(["env", "method", "run", "team fitness", "robots", "A", "B", "C",
                           "non-specialist", "of which inactive", "labels: two kinds",
                           "p (robots alike)", "heterogeneous", "paper A/B/C/non"], body)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub Markdown table; cells are written with ``str``."""
    def line(cells: Sequence[Any]) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    return "\n".join([line(headers), line(["---"] * len(headers)), *map(line, rows)]) + "\n"


def fmt(value: float | None, digits: int = 3) -> str:
    """A number for a table: fixed digits, ``-`` for a missing or undefined one."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}"
