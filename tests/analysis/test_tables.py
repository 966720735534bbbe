"""Table IV on small synthetic results with known answers."""

import csv
import io
from pathlib import Path

import numpy as np

from conevo.analysis.loading import RunResult, StudyResults
from conevo.analysis.tables import (
    TABLE4_COLUMNS,
    Labelling,
    fittest_run,
    table4,
    table4_csv,
    table4_markdown,
)

A, B, C = [1, 0, 0], [0, 1, 0], [0, 0, 1]
NONE = [0, 0, 0]


def run(env, method, index, fitness, robot_grips, switches, lifetimes=4):
    """A run whose fittest team was evaluated on ``lifetimes`` lifetimes, each with the given
    grips."""
    final = {"team_fitness": fitness, "grips": [robot_grips] * lifetimes,
             "switches": [switches] * lifetimes, "hold_steps": [robot_grips] * lifetimes}
    return RunResult(env=env, method=method, run=index, folder=Path("."), final=final,
                     metrics={"generation": np.arange(1.0, 3.0)})


def specialist(kind, grips=3):
    return [grips * x for x in kind]


def generalist():
    return [2, 2, 2]   # with 5 switches: S = 1


def synthetic():
    runs = [
        # env 2, CONE-2: run 1 is the fittest; 2 A, 1 B, 1 C specialists, 1 generalist
        run(2, "cone2", 0, 0.40, [specialist(A)] * 3, [0] * 3),
        run(2, "cone2", 1, 0.70, [specialist(A), specialist(A), specialist(B), specialist(C),
                                  generalist()], [0, 0, 0, 0, 5]),
        # env 2, NEAT: two runs tie at 0.30, the lower index wins; all generalists
        run(2, "neat", 0, 0.30, [generalist()] * 10, [5] * 10),
        run(2, "neat", 1, 0.30, [specialist(B)] * 10, [0] * 10),
        # env 5, CONE-2 only: one B specialist and one robot that never gripped
        run(5, "cone2", 0, 0.10, [specialist(B), NONE], [0, 0]),
    ]
    planned = [(r.env, r.method, r.run) for r in runs]
    return StudyResults(folder=Path("."), profile={}, seed=0, planned=planned, runs=runs)


def test_the_fittest_run_is_the_highest_final_fitness_lowest_index_on_ties():
    study = synthetic()
    assert fittest_run(study.select(2, "cone2")).run == 1
    assert fittest_run(study.select(2, "neat")).run == 0
    assert fittest_run([]) is None


def test_table4_counts_specialists_per_cell():
    rows = {(r.env, r.method): r for r in table4(synthetic())}
    assert set(rows) == {(2, "cone2"), (2, "neat"), (5, "cone2")}
    cone = rows[(2, "cone2")]
    assert cone.counts == {"A": 2, "B": 1, "C": 1, "none": 1} and cone.heterogeneous
    assert cone.team_size == 5 and cone.inactive == 0
    neat = rows[(2, "neat")]
    assert neat.counts == {"A": 0, "B": 0, "C": 0, "none": 10} and not neat.heterogeneous
    five = rows[(5, "cone2")]
    assert five.counts == {"A": 0, "B": 1, "C": 0, "none": 1} and five.inactive == 1
    assert not five.heterogeneous and five.gripped


def test_the_test_rule_needs_evidence_the_labels_rule_does_not():
    """With one evaluation lifetime no permutation can tell the robots apart: the labels say
    heterogeneous, the test (decisions P8) cannot, so the team is not called heterogeneous."""
    one = synthetic()
    one.runs[1] = run(2, "cone2", 1, 0.70, [specialist(A), specialist(B), specialist(C)],
                      [0, 0, 0], lifetimes=1)
    test_rule = {(r.env, r.method): r for r in table4(one)}[(2, "cone2")]
    labels_rule = {(r.env, r.method): r for r in table4(one, Labelling(rule="labels"))}[
        (2, "cone2")]
    assert test_rule.labels_heterogeneous and test_rule.p_exchangeable == 1.0
    assert not test_rule.heterogeneous and labels_rule.heterogeneous


def test_table4_csv_and_markdown():
    rows = table4(synthetic())
    parsed = list(csv.DictReader(io.StringIO(table4_csv(rows))))
    assert tuple(parsed[0]) == TABLE4_COLUMNS
    assert parsed[0] == {"env": "2", "method": "cone2", "run": "1", "team_fitness": "0.7",
                         "team_size": "5", "a_specialists": "2", "b_specialists": "1",
                         "c_specialists": "1", "non_specialists": "1", "inactive": "0",
                         "labels_heterogeneous": "True", "p_exchangeable": parsed[0][
                             "p_exchangeable"], "heterogeneous": "True"}
    assert float(parsed[0]["p_exchangeable"]) < 0.05
    md = table4_markdown(rows).splitlines()
    assert len(md) == 2 + len(rows)
    assert md[2].startswith("| 2 | CONE-2 | 1 | 0.700 | 5 | 2 | 1 | 1 | 1 | 0 | yes | ")
    assert md[2].endswith("| yes | 4/4/2/0 |")
    assert md[3].endswith("| no | 1.000 | no | - |")   # the paper lists no NEAT composition
