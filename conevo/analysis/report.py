"""The reproduction report: which of the paper's claims a study reproduces, and why.

:func:`write_report` reads a study folder (:mod:`conevo.analysis.loading`), computes the
statistics, Table IV and the figures, judges the claims C1-C5, and only then writes
``report.md``, ``figure4.png``, ``table4.csv``, ``table4.md``, ``stats.csv``, ``curves.png`` and
``team_size.png`` (each atomically), so a damaged input leaves an earlier report untouched.

How a claim is judged. Each claim is split into *parts*, each a statement about a set of
environments. Every environment of a part is a *check* with one outcome: ``supports``,
``contradicts`` or ``undecided`` (not run, too few runs for a test, both teams at the random
floor, no grips to label). A part with E environments needs k = ceil(0.75 E) supporting
checks (7 of 9 for environments 2-10, 8 of 10, 1 of 1): it holds with at least k supports,
fails when more than E - k checks contradict (k supports are then out of reach), and is open
otherwise. A claim is *reproduced* when all its parts hold, *not reproduced* when any part
fails, and *inconclusive* otherwise.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import statistics as pystats
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from conevo import __version__
from conevo.analysis.cooperation import (
    COOPERATED,
    NEITHER,
    UNDECIDED_WHY,
    CooperationCell,
    cooperation_cells,
    cooperation_status,
    fmt_share,
)
from conevo.analysis.figures import (
    curves_png,
    figure4_png,
    reference_labels,
    run_values,
    scripted_below_solo,
    team_size_png,
)
from conevo.analysis.heterogeneity import ALPHA as TEST_ALPHA
from conevo.analysis.loading import StudyResults, load_study
from conevo.analysis.statistics import ALPHA, Comparison, mean_sd, p_greater, welch
from conevo.analysis.tables import (
    DEFAULT_LABELLING,
    Labelling,
    TeamComposition,
    fmt,
    markdown_table,
    table4,
    table4_csv,
    table4_markdown,
)
from conevo.registry import method_names, method_spec
from conevo.source import git_commit
from conevo.storage import atomic_write, output_path
from conevo.validation import InputError

REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE = "reproduced", "not reproduced", "inconclusive"
SUPPORTS, CONTRADICTS, UNDECIDED = "supports", "contradicts", "undecided"
#: How the report words a part's verdict (the three verdict words are kept for claims).
PART_WORDS = {REPRODUCED: "holds", NOT_REPRODUCED: "fails", INCONCLUSIVE: "open"}
#: Share of a part's environments that must support it.
MAJORITY = 0.75
#: Two teams whose mean fitness is within this of the random floor have not learnt the task:
#: comparing them says nothing about the methods (normalised fitness, 2 % of the maximum).
FLOOR_MARGIN = 0.02
ENVS = tuple(range(1, 11))
COOPERATIVE_ENVS = tuple(range(2, 11))

#: stats.csv comparisons: name -> (sample a, sample b); the interval is that of a - b.
COMPARISONS = {"cone2_vs_neat": ("cone2", "neat"),
               "control_vs_cone2": ("control", "cone2"),
               "control_vs_neat": ("control", "neat")}


def series_name(series: str) -> str:
    """What the report calls a series of :data:`COMPARISONS`: a method's label, or
    ``control``."""
    return series if series == "control" else method_spec(series).label


STATS_COLUMNS = ("env", "comparison", "mean_a", "mean_b", "n_a", "n_b", "t", "p_value",
                 "cohens_d", "ci_low", "ci_high")

#: The paper's protocol (Table III, §IV; decisions A9-A11, I1-I2) and where a study's value
#: is found: (label, paper value, section, key).
PAPER_PROTOCOL = (
    ("generations", 500, "run", "generations"),
    ("team trials per generation", 600, "run", "team_trials_per_generation"),
    ("lifetimes per team trial", 3, "run", "lifetimes"),
    ("iterations per lifetime", 3000, "task", "iterations"),
    ("evaluation lifetimes of the fittest team", 20, "run", "eval_lifetimes"),
    ("runs per environment and method", 20, "study", "runs"),
    ("robots (NEAT; most for CONE-2)", 10, "run", "max_robots"),
    ("CONE-2 neurons per sub-population", 20, "cone2", "subpop_size"),
    ("CONE-2 stagnation generations Z", 5, "cone2", "stagnation_generations"),
    ("CONE-2 populations at most", 10, "cone2", "max_populations"),
)

PAPER = {key: value for _, value, _, key in PAPER_PROTOCOL}

OUTPUTS = ("report.md", "figure4.png", "table4.csv", "table4.md", "stats.csv", "curves.png",
           "team_size.png")


# --------------------------------------------------------------------------- statistics

def comparisons(study: StudyResults) -> dict[tuple[int, str], Comparison]:
    """Every comparison of :data:`COMPARISONS` in every environment of the study."""
    out = {}
    for env in study.envs:
        values = run_values(study, env)
        for name, (a, b) in COMPARISONS.items():
            out[(env, name)] = welch(values[a], values[b])
    return out


def stats_csv(comps: dict[tuple[int, str], Comparison]) -> str:
    """``stats.csv``: one row per environment and comparison (NaN where undefined)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(STATS_COLUMNS)
    for (env, name), c in comps.items():
        writer.writerow([env, name, c.mean_a, c.mean_b, c.n_a, c.n_b, c.t, c.p_value,
                         c.cohens_d, c.ci_low, c.ci_high])
    return buf.getvalue()


# --------------------------------------------------------------------------- the floor

@dataclass(frozen=True)
class FloorTest:
    """Whether one method's runs in one environment beat the random teams: the first thing a
    report says, since a method at the floor has learnt nothing to compare."""

    env: int
    method: str
    runs: int
    mean: float
    sd: float
    floor: float    # the random teams' mean (NaN where the control is missing)
    p_value: float  # one-sided Welch t-test of the runs against the random teams

    @property
    def above(self) -> bool:
        return bool(self.p_value < ALPHA)


def floor_tests(study: StudyResults) -> list[FloorTest]:
    """A :class:`FloorTest` per environment and method with finished runs."""
    tests = []
    for env in study.envs:
        floor = study.floors.get(env, {}).get("team_fitness_per_team")
        for method in study.methods:
            values = run_values(study, env)[method]
            if not values:
                continue
            mean, sd, n = mean_sd(values)
            tests.append(FloorTest(env, method, n, mean, sd,
                                   math.nan if floor is None else mean_sd(floor)[0],
                                   math.nan if floor is None else p_greater(values, floor)))
    return tests


def floor_summary(tests: Sequence[FloorTest]) -> str:
    """Where each method beat the floor: ``"CONE-2 in 1 of 2 environments (6); NEAT in 2 of
    2 environments (1, 6)"``."""
    parts = []
    for method in method_names():
        mine = [t for t in tests if t.method == method]
        if mine:
            above = [t.env for t in mine if t.above]
            parts.append(f"{method_spec(method).label} in {len(above)} of {len(mine)} "
                         f"environments{f' ({env_list(above)})' if above else ''}")
    return "; ".join(parts) or "no finished run"


def floor_section(tests: Sequence[FloorTest]) -> list[str]:
    """The table of every method's fitness against the random floor."""
    rows = [[t.env, method_spec(t.method).label, t.runs, f"{fmt(t.mean)} ({fmt(t.sd)})",
             fmt(t.floor), fmt_p(t.p_value), "yes" if t.above else "no"] for t in tests]
    return ["## Above the random floor", "",
            "Did evolution learn anything? Each method's runs (team fitness of each run's "
            "fittest team) against the teams of random controllers: one-sided Welch t-test, "
            f"above the floor when p < {ALPHA}. Above the floor: {floor_summary(tests)}.", "",
            markdown_table(["env", "method", "runs", "team fitness (sd)", "random floor",
                            "p", "above the floor"], rows)]


# --------------------------------------------------------------------------- claims

@dataclass(frozen=True)
class Check:
    """One environment's evidence for a part of a claim."""

    env: int
    outcome: str          # SUPPORTS, CONTRADICTS or UNDECIDED
    why: str              # the reason for UNDECIDED, or a short reading of the numbers
    cells: tuple[str, ...]  # the numbers, for the evidence table


@dataclass(frozen=True)
class Part:
    """A statement about a set of environments, with a check per environment."""

    statement: str
    envs: tuple[int, ...]
    headers: tuple[str, ...]
    checks: tuple[Check, ...]

    @property
    def needed(self) -> int:
        return math.ceil(MAJORITY * len(self.envs))

    def count(self, outcome: str) -> int:
        return sum(1 for c in self.checks if c.outcome == outcome)

    @property
    def verdict(self) -> str:
        if self.count(SUPPORTS) >= self.needed:
            return REPRODUCED
        if self.count(CONTRADICTS) > len(self.envs) - self.needed:
            return NOT_REPRODUCED
        return INCONCLUSIVE

    def summary(self) -> str:
        """Counts of the outcomes and the reasons for the undecided environments."""
        text = (f"{self.count(SUPPORTS)} of {len(self.envs)} environments support "
                f"(needed {self.needed}), {self.count(CONTRADICTS)} contradict")
        undecided: dict[str, list[int]] = {}
        for c in self.checks:
            if c.outcome == UNDECIDED:
                undecided.setdefault(c.why, []).append(c.env)
        reasons = "; ".join(f"{env_list(envs)}: {why}" for why, envs in undecided.items())
        return f"{text}; undecided: {reasons}" if reasons else text


@dataclass(frozen=True)
class Claim:
    """A claim of the paper, its parts, and the verdict they give."""

    key: str
    statement: str
    parts: tuple[Part, ...]

    @property
    def verdict(self) -> str:
        verdicts = [p.verdict for p in self.parts]
        if NOT_REPRODUCED in verdicts:
            return NOT_REPRODUCED
        if all(v == REPRODUCED for v in verdicts):
            return REPRODUCED
        return INCONCLUSIVE


#: Why a check that compares with the random floor is undecided when the floor is missing.
NO_FLOOR = "no random floor (its controls/ file is missing)"


def floor_of(study: StudyResults, env: int) -> float | None:
    """The random-team floor of an environment (None where the control is missing: a check
    that needs it is then undecided, never judged against a floor of 0)."""
    value = study.floors.get(env, {}).get("team_fitness")
    return None if value is None else float(value)


def missing_controls(study: StudyResults) -> list[str]:
    """What the report cannot judge or show because a control file is missing."""
    notes = []
    for kind, found, effect in (
            ("floor", study.floors, "the checks that compare with the random floor are "
             "undecided there"),
            ("ceiling", study.ceilings, "Figure 4 shows no scripted ceiling there")):
        lacking = [env for env in study.envs if env not in found]
        if lacking:
            notes.append(f"controls/{kind}_envNN.json is missing for environment"
                         f"{'s' if len(lacking) > 1 else ''} {env_list(lacking)}: {effect} "
                         "(conevo study --resume with the study's options evaluates the "
                         "controls)")
    return notes


def solo_ceiling_of(study: StudyResults, env: int) -> float | None:
    """The fitness of the schema's 1-robot part (None where the control does not say)."""
    value = study.ceilings.get(env, {}).get("solo_ceiling")
    return float(value) if value is not None else None


#: Per environment, whether either method cooperated there (``cooperation_status``); a part
#: about cooperation is judged only where one did.
Gate = dict[int, str]


def cooperation_gate(study: StudyResults, env: int, gate: Gate | None) -> str | None:
    """Why a cooperation part is undecided in ``env`` (None when it may be judged)."""
    if gate is None or env not in COOPERATIVE_ENVS or gate.get(env, COOPERATED) == COOPERATED:
        return None
    return UNDECIDED_WHY[gate[env]]


def compare_check(study: StudyResults, comps: dict[tuple[int, str], Comparison], env: int,
                  name: str, want: str, gate: Gate | None = None) -> Check:
    """Whether sample a of comparison ``name`` is ``greater``, ``less`` or ``similar`` to b."""
    a, b = (series_name(s) for s in COMPARISONS[name])
    comp = comps.get((env, name))
    if comp is None:
        return Check(env, UNDECIDED, "not run", ("-",) * 8)
    floor = floor_of(study, env)
    solo = solo_ceiling_of(study, env)
    cells = (fmt(comp.mean_a), fmt(comp.mean_b), f"{comp.n_a}/{comp.n_b}",
             f"{fmt(comp.difference)} [{fmt(comp.ci_low)}, {fmt(comp.ci_high)}]",
             fmt_p(comp.p_value), fmt(comp.cohens_d, 2), fmt(floor),
             "-" if solo is None else fmt(solo))
    if comp.n_a == 0 or comp.n_b == 0:
        missing = a if comp.n_a == 0 else b
        return Check(env, UNDECIDED, f"no {missing} values", cells)
    blocked = cooperation_gate(study, env, gate)
    if blocked:
        return Check(env, UNDECIDED, blocked, cells)
    if floor is None:
        return Check(env, UNDECIDED, NO_FLOOR, cells)
    if max(comp.mean_a, comp.mean_b) <= floor + FLOOR_MARGIN:
        return Check(env, UNDECIDED, "both at the random floor", cells)
    if math.isnan(comp.p_value):
        return Check(env, UNDECIDED, f"no test ({comp.note})", cells)
    higher = a if comp.difference > 0 else b
    if want == "similar":
        ok = not comp.significant
        why = "no significant difference" if ok else f"{higher} significantly higher"
    else:
        ok = comp.significant and (comp.difference > 0) == (want == "greater")
        why = (f"{higher} significantly higher" if comp.significant
               else "no significant difference")
    return Check(env, SUPPORTS if ok else CONTRADICTS, why, cells)


def compare_part(study: StudyResults, comps: dict[tuple[int, str], Comparison],
                 statement: str, envs: Sequence[int], name: str, want: str,
                 gate: Gate | None = None, robots: bool = False) -> Part:
    """A comparison per environment; with ``robots``, each row also says how many robots
    CONE-2 ended with, and whether that is short of the cap (a budget too small for CONE-2 to
    grow its team is a weaker test of a claim about teams of 10)."""
    a, b = (series_name(s) for s in COMPARISONS[name])
    headers = ("env", f"{a} mean", f"{b} mean", "n", f"{a} - {b} [95% CI]", "p",
               "Cohen's d", "floor", "solo ceiling")
    checks = tuple(compare_check(study, comps, env, name, want, gate) for env in envs)
    if robots:
        headers += ("CONE-2 robots at the end (median)",)
        checks = tuple(dataclasses.replace(c, cells=(*c.cells, robots_cell(study, c.env)))
                       for c in checks)
    return Part(statement, tuple(envs), headers, checks)


def robots_cell(study: StudyResults, env: int) -> str:
    """The median robots CONE-2's runs in ``env`` ended with, ``short of N`` where below the
    profile's cap."""
    pops = [int(r.final["populations"]) for r in study.select(env, "cone2")]
    if not pops:
        return "-"
    median, cap = pystats.median(pops), team_size_cap(study)
    return f"{median:g}" + (f" (short of {cap})" if median < cap else "")


def team_size_cap(study: StudyResults) -> int:
    """The most robots a CONE-2 team of this study can reach."""
    cap = study.profile.get("run", {}).get("max_robots", 10)
    return int(min(cap, study.profile.get("cone2", {}).get("max_populations", cap)))


def size_part(study: StudyResults, statement: str, envs: Sequence[int],
              accept: Callable[[float], bool], target: str, testable: bool) -> Part:
    """Whether the median populations (robots) CONE-2 ends its runs with meet ``accept``."""
    checks = []
    for env in envs:
        runs = study.select(env, "cone2")
        if not runs:
            why = "not run" if env not in study.envs else "no finished CONE-2 run"
            checks.append(Check(env, UNDECIDED, why, ("0", "-", "-", "-", "-", target)))
            continue
        pops = [int(r.final["populations"]) for r in runs]
        fittest = [int(r.final["team_size"]) for r in runs]
        fitness = pystats.fmean(r.team_fitness for r in runs)
        median = pystats.median(pops)
        cells = (str(len(runs)), f"{median:g}", f"{min(pops)}-{max(pops)}",
                 f"{pystats.median(fittest):g}", fmt(fitness), target)
        floor = floor_of(study, env)
        if not testable:
            checks.append(Check(env, UNDECIDED,
                                f"the profile caps teams at {team_size_cap(study)} robots",
                                cells))
        elif floor is None:
            checks.append(Check(env, UNDECIDED, NO_FLOOR, cells))
        elif fitness <= floor + FLOOR_MARGIN:
            checks.append(Check(env, UNDECIDED, "CONE-2 at the random floor (a team that "
                                "never improves grows at every stagnation)", cells))
        else:
            ok = accept(median)
            checks.append(Check(env, SUPPORTS if ok else CONTRADICTS,
                                f"median {median:g} robots", cells))
    headers = ("env", "CONE-2 runs", "median robots at the end", "range",
               "median robots of the fittest team", "CONE-2 mean fitness", "paper")
    return Part(statement, tuple(envs), headers, tuple(checks))


def composition_part(study: StudyResults, teams: Sequence[TeamComposition], method: str,
                     statement: str, envs: Sequence[int], want_heterogeneous: bool,
                     gate: Gate | None = None) -> Part:
    """Whether the fittest team of ``method`` is (or is not) behaviourally heterogeneous."""
    found = {t.env: t for t in teams if t.method == method}
    checks = []
    for env in envs:
        team = found.get(env)
        if team is None:
            why = ("not run" if env not in study.envs
                   else f"no finished {method_spec(method).label} run")
            checks.append(Check(env, UNDECIDED, why, ("-",) * 6))
            continue
        c = team.counts
        cells = (str(team.run), fmt(team.team_fitness), str(team.team_size),
                 f"{c['A']}/{c['B']}/{c['C']}/{c['none']} ({team.inactive})",
                 fmt_p(team.p_exchangeable), "yes" if team.heterogeneous else "no")
        floor = floor_of(study, env)
        blocked = cooperation_gate(study, env, gate)
        if blocked:
            checks.append(Check(env, UNDECIDED, blocked, cells))
        elif not team.gripped:
            checks.append(Check(env, UNDECIDED, "no robot gripped a block", cells))
        elif floor is None:
            checks.append(Check(env, UNDECIDED, NO_FLOOR, cells))
        elif team.team_fitness <= floor + FLOOR_MARGIN:
            checks.append(Check(env, UNDECIDED, "the team is at the random floor (its grips "
                                "are not a learnt behaviour)", cells))
        else:
            ok = team.heterogeneous == want_heterogeneous
            checks.append(Check(env, SUPPORTS if ok else CONTRADICTS,
                                "heterogeneous" if team.heterogeneous else "homogeneous",
                                cells))
    headers = ("env", "fittest run", "team fitness", "robots",
               "A/B/C/non-specialists (inactive)", "p (robots alike)", "heterogeneous")
    return Part(statement, tuple(envs), headers, tuple(checks))


def judge_claims(study: StudyResults, comps: dict[tuple[int, str], Comparison],
                 teams: Sequence[TeamComposition],
                 cells: dict[tuple[int, str], CooperationCell]) -> list[Claim]:
    """The verdicts on C1-C5; those about cooperation (C1, C4, C5) are judged in
    environments 2-10 only where a method cooperated."""
    cap = team_size_cap(study)
    gate = {env: cooperation_status(study, env, cells) for env in COOPERATIVE_ENVS}
    return [
        Claim("C1", "CONE-2 teams are fitter than NEAT teams in environments 2-10 (p < 0.05)",
              (compare_part(study, comps, "CONE-2 fitter than NEAT (p < 0.05)",
                            COOPERATIVE_ENVS, "cone2_vs_neat", "greater", gate,
                            robots=True),)),
        Claim("C2", "NEAT teams are fitter than CONE-2 teams in environment 1",
              (compare_part(study, comps, "NEAT fitter than CONE-2 (p < 0.05)", (1,),
                            "cone2_vs_neat", "less"),)),
        Claim("C3", "CONE-2 grows teams to 10 robots in environments 2-10 and to about 3 in "
              "environment 1",
              (size_part(study, "CONE-2 ends with 10 robots (median over runs)",
                         COOPERATIVE_ENVS, lambda m: m >= 10, "10", cap >= 10),
               size_part(study, "CONE-2 ends with 2-4 robots in env 1 (median over runs)",
                         (1,), lambda m: 2 <= m <= 4, "3", cap > 4))),
        Claim("C4", "the fittest CONE-2 teams are behaviourally heterogeneous in environments "
              "2-10 and the NEAT teams are not",
              (composition_part(study, teams, "cone2", "fittest CONE-2 team heterogeneous",
                                COOPERATIVE_ENVS, True, gate),
               composition_part(study, teams, "neat", "fittest NEAT team not heterogeneous",
                                ENVS, False, gate))),
        Claim("C5", "the homogeneous control is about as fit as NEAT and less fit than CONE-2 "
              "(except environment 1, where it is about as fit as CONE-2)",
              (compare_part(study, comps, "control about as fit as NEAT (p >= 0.05)", ENVS,
                            "control_vs_neat", "similar", gate),
               compare_part(study, comps, "control less fit than CONE-2 (p < 0.05)",
                            COOPERATIVE_ENVS, "control_vs_cone2", "less", gate),
               compare_part(study, comps, "control about as fit as CONE-2 in env 1 "
                            "(p >= 0.05)", (1,), "control_vs_cone2", "similar"))),
    ]


# --------------------------------------------------------------------------- the report

@dataclass(frozen=True)
class Report:
    """What :func:`write_report` wrote, and the verdicts it reached."""

    files: list[Path]
    claims: list[Claim]
    notes: list[str]  # what could not be judged or shown (missing controls)
    floors: list[FloorTest]


def write_report(study_dir: str | Path, out_dir: str | Path,
                 labelling: Labelling = DEFAULT_LABELLING) -> Report:
    """Analyse a study folder and write the report files (:data:`OUTPUTS`) into ``out_dir``;
    ``labelling`` says how Table IV and C4 read behaviour (decisions P8)."""
    out = output_path(out_dir)
    study = load_study(study_dir)
    if not study.runs:
        raise InputError(f"{study_dir} holds no finished run yet")
    comps = comparisons(study)
    teams = table4(study, labelling)
    cells = cooperation_cells(study)
    claims = judge_claims(study, comps, teams, cells)
    floors = floor_tests(study)
    files = {
        "report.md": report_markdown(study, comps, teams, claims, cells, floors,
                                     labelling).encode(),
        "figure4.png": figure4_png(study),
        "table4.csv": table4_csv(teams).encode(),
        "table4.md": table4_markdown(teams).encode(),
        "stats.csv": stats_csv(comps).encode(),
        "curves.png": curves_png(study),
        "team_size.png": team_size_png(study),
    }
    return Report([atomic_write(out / name, files[name]) for name in OUTPUTS], claims,
                  missing_controls(study), floors)


def report_markdown(study: StudyResults, comps: dict[tuple[int, str], Comparison],
                    teams: Sequence[TeamComposition], claims: Sequence[Claim],
                    cells: dict[tuple[int, str], CooperationCell],
                    floors: Sequence[FloorTest],
                    labelling: Labelling = DEFAULT_LABELLING) -> str:
    """The text of ``report.md``."""
    lines = [f"# Reproduction report: {study.folder.name}", "", provenance(study), "",
             "## Verdicts", ""]
    lines.append(markdown_table(
        ["claim", "the paper says", "verdict", "why"],
        [[c.key, c.statement, f"**{c.verdict}**",
          " / ".join(f"{p.statement}: {PART_WORDS[p.verdict]} ({p.summary()})"
                     for p in c.parts)]
         for c in claims]))
    for note in missing_controls(study):
        lines += [f"**Missing controls.** {note}.", ""]
    lines += floor_section(floors)
    lines += what_was_run(study)
    lines += cooperation_section(study, cells)
    lines += decision_rules(labelling)
    lines += ["## Evidence", ""]
    for c in claims:
        lines += [f"### {c.key}: {c.statement}", "", f"Verdict: **{c.verdict}**.", ""]
        for p in c.parts:
            lines += [f"*{p.statement}*: {PART_WORDS[p.verdict]} - {p.summary()}.", ""]
            lines.append(markdown_table(
                [*p.headers, "outcome"],
                [[ch.env, *ch.cells, ch.outcome if ch.outcome != UNDECIDED
                  else f"undecided: {ch.why}"] for ch in p.checks]))
    lines += [
        "## Figure 4", "",
        "![Figure 4](figure4.png)", "",
        figure4_caption(study), "",
        "## Table IV: behavioural composition of the fittest teams", "",
        "The fittest team of a cell is that of the run with the highest final team fitness. "
        "Robots are labelled from the grips of its evaluation lifetimes (S < 0.5: specialist "
        f"of the type gripped most often; S read as `{labelling.s_reading}`, see "
        "docs/analysis.md). *labels: two kinds*: the labels hold two specialisations (the "
        "paper's criterion); *p (robots alike)*: the permutation test of the robots' grips "
        "(low: the robots grip different types); *heterogeneous*: the verdict under the "
        f"`{labelling.rule}` rule. The paper lists CONE-2 only; it calls every fittest NEAT "
        "team homogeneous and non-specialised.", "",
        table4_markdown(teams),
        "## Statistics", "",
        f"Two-sided Welch t-tests at alpha = {ALPHA} on the per-run values; Cohen's d with the "
        "pooled sd; 95 % interval of the difference (Welch-Satterthwaite degrees of freedom). "
        "The same numbers are in stats.csv.", ""]
    lines.append(markdown_table(
        ["env", "comparison", "mean a", "mean b", "n a/b", "t", "p", "d", "a - b [95% CI]",
         "note"],
        [[env, name, fmt(c.mean_a), fmt(c.mean_b), f"{c.n_a}/{c.n_b}", fmt(c.t, 2),
          fmt_p(c.p_value), fmt(c.cohens_d, 2), f"[{fmt(c.ci_low)}, {fmt(c.ci_high)}]",
          c.note or ""] for (env, name), c in comps.items()]))
    lines += ["## Over generations", "", "![best team fitness](curves.png)", "",
              "Team fitness (normalised, lambda = 0) of the team each generation selected as "
              "best, mean +-1 sd over runs.", "", "![CONE-2 team size](team_size.png)", "",
              "Robots of the CONE-2 team over generations (populations), mean +-1 sd over "
              "runs; dotted: the size the paper reports.", "",
              "## Files", "",
              "`report.md` (this page), `figure4.png`, `table4.csv` and `table4.md`, "
              "`stats.csv` (columns " + ", ".join(STATS_COLUMNS) + "), `curves.png`, "
              "`team_size.png`.", ""]
    return "\n".join(lines)


def provenance(study: StudyResults) -> str:
    """Which code wrote this report, and which computed the runs (they differ when a report
    is written again later)."""
    here = git_commit()
    writer = f"conevo {__version__}" + (f" at commit {here[:10]}" if here else
                                        " (not run from a git checkout)")
    commits = ", ".join(f"{commit[:10] if commit else 'an unknown commit'} ({n} "
                        f"run{'' if n == 1 else 's'})" for commit, n in study.run_commits.items())
    return (f"This report was written by {writer} from the study folder `{study.folder.name}` "
            f"(study seed {study.seed}), whose runs were computed at {commits or 'no commit'}. "
            "Paper: G. Nitschke, \"Behavioral Heterogeneity, Cooperation, and Collective "
            "Construction\" (CONE-2 versus NEAT).")


def figure4_caption(study: StudyResults) -> str:
    """What Figure 4 shows, every reference line named and how it was obtained."""
    labels = reference_labels(study)
    below = scripted_below_solo(study)
    note = (f" Here the scripted ceiling lies below the solo ceiling in environment"
            f"{'s' if len(below) > 1 else ''} {env_list(below)}: the scripted team did not "
            "finish the schema within every one of its lifetimes, which the computed solo "
            "ceiling does not depend on." if below else "")
    return ("Mean normalised team fitness (lambda = 0) of each run's fittest team, re-evaluated "
            "on fresh lifetimes, over the runs of each environment; error bars are +-1 sample "
            "standard deviation (not a confidence interval). Grey: the homogeneous control (one "
            "controller of each CONE-2 run's fittest team, picked at random, cloned to that "
            f"team's size). Black line, the {labels['floor']} (the floor). Purple dotted line, "
            f"the {labels['solo']}: the fitness of the schema's 1-robot joins, seed included; "
            "above it a team has cooperated. Green dashed line, the "
            f"{labels['scripted']} (privileged sensing). The scripted ceiling is a measurement "
            "on lifetimes of finite length, the solo ceiling a computation, so the first can lie "
            f"below the second where the lifetime is too short for the script.{note}")


def what_was_run(study: StudyResults) -> list[str]:
    """The section that says which protocol, reading and budget the numbers come from."""
    profile = study.profile
    task = dict(profile.get("task", {}))
    model = task.pop("model", "literal")
    options = ", ".join(f"{k} = {v}" for k, v in sorted(task.items())) or "none"
    runs_per_cell = max((study.planned_runs(e, m) for e in study.envs for m in study.methods),
                        default=0)
    resolved = study.run_record.get("config", {}).get("task", {})
    values = {"run": profile.get("run", {}), "cone2": profile.get("cone2", {}),
              "task": {**resolved, **task}, "study": {"runs": runs_per_cell}}
    rows = []
    for label, paper, section, key in PAPER_PROTOCOL:
        ours = values[section].get(key)
        factor = f"{paper / ours:.3g}x fewer" if isinstance(ours, (int, float)) and ours and \
            ours < paper else ("same" if ours == paper else "-")
        rows.append([label, paper, "package default" if ours is None else ours, factor])
    finished = len(study.runs)
    lines = ["## What was run", "",
             f"Profile `{profile.get('name', '?')}`; model reading `{model}` (task options "
             f"set by the profile: {options}). Environments {env_list(study.envs)}; methods "
             f"{', '.join(method_spec(m).label for m in study.methods)}; {finished} of "
             f"{len(study.planned)} planned runs finished.", "",
             markdown_table(["protocol", "paper", "this study", "reduction"], rows)]
    for method in method_names():
        section = profile.get(method, {})
        shown = {key for _, _, sec, key in PAPER_PROTOCOL if sec == method}
        rest = ", ".join(f"{k} = {v}" for k, v in sorted(section.items()) if k not in shown)
        lines += [f"{method_spec(method).label} options set by the profile beyond the table: "
                  f"{rest or 'none'} (the rest are the package defaults, Table III).", ""]
    lines += fairness_lines(study, {**resolved, **task})
    budget = []
    for method in study.methods:
        runs = [r for r in study.runs if r.method == method]
        if not runs:
            continue
        trials = sum(int(r.final["evaluations"]) for r in runs)
        steps = sum(int(r.final["robot_steps"]) for r in runs)
        wall = sum(float(r.final["wall_s"]) for r in runs)
        budget.append([method_spec(method).label, len(runs), f"{trials:,}",
                       f"{trials // len(runs):,}", f"{steps:.3g}", f"{steps / len(runs):.3g}",
                       f"{wall:,.1f}"])
    paper_trials = PAPER["generations"] * PAPER["team_trials_per_generation"]
    paper_steps = paper_trials * PAPER["lifetimes"] * PAPER["iterations"] * PAPER["max_robots"]
    lines += ["Budget (team trials = genotype evaluations of decisions A10; robot-steps = "
              "robots x iterations simulated during evolution; the paper's run: "
              f"{paper_trials:,} team trials and, for NEAT, {paper_steps:.3g} robot-steps):",
              "",
              markdown_table(["method", "runs", "team trials", "per run", "robot-steps",
                              "per run", "wall time (s)"], budget)]
    total = sum(float(r.final["wall_s"]) for r in study.runs)
    lines += [f"Total wall time of the runs: {total:,.1f} s ({total / 3600:.2f} h), summed "
              "over runs (the evolution loop only; the final evaluations and the controls are "
              "not included; with several workers the elapsed time is shorter).", ""]
    return lines


def cooperation_section(study: StudyResults,
                        cells: dict[tuple[int, str], CooperationCell]) -> list[str]:
    """The table of cooperation per environment and method, and where nobody cooperated."""
    lines = ["## Cooperation", ""]
    if not study.cooperation_recorded:
        return lines + ["This study was written by a conevo that did not record cooperation "
                        "(cooperative joins, co-held blocks): the claims about cooperation "
                        "(C1, C4, C5) are undecided in environments 2-10. Re-run the study "
                        "to measure it.", ""]
    lines += ["A *cooperative join* is one that required 2 or 3 robots holding the block "
              "(Table II: B-C and B-B joins); the seed and A-B joins need one robot, so a team "
              "can reach an environment's *solo ceiling* without cooperating. Values are means "
              "over runs of each run's fittest team on its evaluation lifetimes. *Cooperated*: "
              "the per-run cooperative joins per lifetime lie above those of the random-"
              "controller teams (one-sided Welch t-test, p < 0.05). Co-held block-steps: "
              "iterations a block spent held by two or more robots, summed over blocks.", ""]
    rows = []
    for (env, method), c in sorted(cells.items(), key=lambda kv: (kv[0][0],
                                                                   method_spec(kv[0][1]).seed_id)):
        solo = solo_ceiling_of(study, env)
        rows.append([env, method_spec(method).label, c.runs,
                     f"{fmt(c.joins, 2)} ({fmt(c.joins_sd, 2)})",
                     fmt(c.floor_joins, 2), fmt_p(c.p_value), "yes" if c.cooperated else "no",
                     fmt(c.co_hold_steps, 0), fmt(c.team_fitness),
                     fmt_share(c.share), "-" if solo is None else fmt(solo)])
    lines.append(markdown_table(
        ["env", "method", "runs", "cooperative joins per lifetime (sd)", "random teams", "p",
         "cooperated", "co-held block-steps per lifetime", "team fitness",
         "fitness from cooperative joins", "solo ceiling"], rows))
    neither = [env for env in COOPERATIVE_ENVS
               if cooperation_status(study, env, cells) == NEITHER]
    if neither:
        lines += [f"Neither method cooperated in environment(s) {env_list(neither)}: there the "
                  "claims about cooperation (C1, C4, C5) are undecided, whatever the fitness "
                  "difference, because that difference comes from the solo part of the task.",
                  ""]
    return lines


def fairness_lines(study: StudyResults, task: dict) -> list[str]:
    """The settings that decide whether the two methods meet on equal terms (decisions
    P4-P7): the neuron model of each, CONE-2's elitism and delta coding, the fittest-team
    rule."""
    slope = task.get("sigmoid_slope")
    biases = [name.replace("_", " ") + "es" for name in ("hidden_bias", "output_bias")
              if task.get(name)]
    bias_text = (f"CONE-2's networks have {' and '.join(biases)}" if biases
                 else "CONE-2's networks have no biases")
    neurons = (f"every unit of both methods has slope {slope}" if slope is not None else
               "each method keeps its own unit: slope 1.0 for CONE-2, 4.9 for NEAT")
    cone2 = study.profile.get("cone2", {})
    k = int(study.profile.get("run", {}).get("reeval_lifetimes", 0))
    fittest = (f"the best mean over {k} fresh lifetimes of each generation's best team" if k
               else "the best single team trial of the run")
    return [f"Fairness (decisions P4-P7): {neurons}; {bias_text}, NEAT's graphs their bias "
            f"input. CONE-2 elitism {'on' if cone2.get('keep_elites') else 'off'}, delta coding "
            f"at the full team {'on' if cone2.get('delta_on_stagnation_at_max') else 'off'}. "
            f"The fittest team of a run is {fittest}.", ""]


def decision_rules(labelling: Labelling = DEFAULT_LABELLING) -> list[str]:
    """The rules the verdicts follow, written out in the report."""
    if labelling.rule == "test":
        hetero = ("heterogeneous = at least two different specialisations among the labels "
                  "and the permutation test of the robots' grips rejecting robots that grip "
                  f"alike (p < {TEST_ALPHA}; a team of clones passes it at that rate)")
    else:
        hetero = "heterogeneous = at least two different specialisations among the labels"
    k9, k10 = math.ceil(MAJORITY * 9), math.ceil(MAJORITY * 10)
    return ["## Decision rules", "",
            "Each claim is split into parts; each part states something about a set of "
            "environments, and each environment gives one outcome: *supports*, *contradicts* "
            "or *undecided*. A part over E environments needs k = ceil(0.75 E) supports "
            f"({k9} of 9, {k10} of 10, 1 of 1): it *holds* with at least k supports, *fails* "
            "when more than E - k environments contradict (so k supports are out of reach "
            "whatever the undecided ones would show), and is *open* otherwise. A claim is "
            "**reproduced** when all its parts hold, **not reproduced** when any part fails, "
            "and **inconclusive** otherwise. The paper tested with 20 runs; fewer "
            "runs lower the power of every test, which is why a part asks for a clear "
            "majority rather than every environment.", "",
            "- Fitness comparisons (C1, C2, C5): two-sided Welch t-test on the per-run team "
            f"fitness at alpha = {ALPHA}. *Fitter* supports when the difference has the "
            "claimed sign and p < 0.05 and contradicts otherwise (no significant difference, "
            "or significant the other way); *about as fit* supports when p >= 0.05 (no "
            "detected difference, which is weaker than shown equivalence) and contradicts "
            "when p < 0.05. Undecided: the environment was not run, a sample is empty, no "
            "test was possible (fewer than 2 runs, no variance), or both means are within "
            f"{FLOOR_MARGIN} of the random-team floor (neither method learnt the task, so the "
            "comparison says nothing about the methods).",
            "- Cooperation (C1, C4 and C5 in environments 2-10): these claims are about "
            "teams that cooperate, so an environment counts only where at least one method "
            "cooperated, i.e. its fittest teams' cooperative joins per lifetime (joins that "
            "required 2 or 3 robots) lie above those of the random teams (one-sided Welch "
            "t-test, p < 0.05). Where neither method cooperated, the environment is undecided "
            "('neither method cooperated'), whatever the fitness difference: a team below the "
            "solo ceiling can differ from another only in the solo part of the task.",
            "- Team size (C3): the robots (populations) CONE-2 ends its runs with, median over "
            "runs, must be 10 in environments 2-10 and 2 to 4 ('about 3') in environment 1. "
            "Undecided when the profile caps the team below what the part needs (fewer than "
            "10 robots, or at most 4 for environment 1), no CONE-2 run finished, or CONE-2's "
            f"mean fitness is within {FLOOR_MARGIN} of the random floor (a team that never "
            "improves stagnates and grows to the cap whatever the task demands).",
            "- Heterogeneity (C4): the fittest team (highest final team fitness) of each "
            f"environment is labelled robot by robot (docs/analysis.md); {hetero}. "
            "CONE-2 teams must be heterogeneous in "
            "environments 2-10, NEAT teams must not be in environments 1-10. Undecided when "
            "no robot of the team gripped a block (there is no behaviour to label) or the "
            f"team's fitness is within {FLOOR_MARGIN} of the random floor (what it grips is "
            "not a learnt behaviour).",
            "- A claim whose environments were not run is inconclusive unless the environments "
            "that were run already decide it.", ""]


def env_list(envs: Sequence[int]) -> str:
    """``[1, 2, 3, 5]`` -> ``"1-3, 5"``."""
    out: list[str] = []
    for env in sorted(envs):
        if out and out[-1].split("-")[-1] == str(env - 1):
            out[-1] = f"{out[-1].split('-')[0]}-{env}"
        else:
            out.append(str(env))
    return ", ".join(out) if out else "none"


def fmt_p(p: float) -> str:
    """A p-value for a table."""
    if math.isnan(p):
        return "-"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"
