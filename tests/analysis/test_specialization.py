"""The metric S and the labels on hand-made grip sequences (paper §IV-D, decisions J1-J3)."""

import math

import pytest

from conevo.analysis.specialization import (
    NON_SPECIALIST,
    composition,
    degree,
    is_heterogeneous,
    robot_behaviour,
    team_behaviour,
)


def switch_count(sequence):
    """A: the neighbours in a grip sequence that differ (the engine counts them as it goes)."""
    return sum(1 for a, b in zip(sequence[:-1], sequence[1:]) if a != b)


def sequence_degree(sequence):
    """S of one lifetime given its grip sequence (NaN for an empty one)."""
    return degree(switch_count(sequence), len(sequence))


def test_the_papers_example_a3_n6_is_one_half():
    assert degree(3, 7) == 0.5                       # A = 3 switches, N = m - 1 = 6
    assert sequence_degree("AABBAABB"[:7]) == 0.5    # A A B B A A B: 3 switches in 6


def test_a_perfect_specialist_has_s_zero():
    assert switch_count("BBBBBB") == 0 and sequence_degree("BBBBBB") == 0.0


def test_switching_at_every_grip_gives_one():
    assert sequence_degree("ABCABC") == 1.0


def test_edge_cases_m0_inactive_and_m1_zero():
    assert math.isnan(sequence_degree(""))
    assert sequence_degree("C") == 0.0


def test_impossible_counts_are_named():
    with pytest.raises(ValueError, match="impossible"):
        degree(3, 3)
    with pytest.raises(ValueError, match=">= 0"):
        degree(-1, 4)


def life(a=0, b=0, c=0):
    return [a, b, c]


def test_s_is_averaged_over_the_lifetimes_with_grips():
    # lifetime 1: 3 A grips, 0 switches (S 0); lifetime 2: A B A B (S 1); lifetime 3: inactive
    r = robot_behaviour([life(a=3), life(a=2, b=2), life()], [0, 3, 0],
                        [life(a=30), life(a=5, b=5), life()])
    assert r.s == 0.5 and r.active_lifetimes == 2 and r.label == NON_SPECIALIST
    r = robot_behaviour([life(a=3), life(a=3, b=1), life()], [0, 1, 0],
                        [life(), life(), life()])
    assert r.s == pytest.approx((0 + 1 / 3) / 2) and r.label == "A"


def test_label_is_the_type_gripped_most_often():
    r = robot_behaviour([life(a=1, b=4)], [1], [life(a=90, b=10)])
    assert r.s == 0.25 and r.label == "B"


def test_label_ties_go_to_the_longest_holding_time():
    r = robot_behaviour([life(a=2, c=2)], [1], [life(a=10, c=40)])
    assert r.s == pytest.approx(1 / 3) and r.label == "C"
    r = robot_behaviour([life(a=2, c=2)], [1], [life(a=40, c=10)])
    assert r.label == "A"
    r = robot_behaviour([life(b=2, c=2)], [1], [life(b=5, c=5)])   # full tie: first of A, B, C
    assert r.label == "B"


def test_a_robot_that_never_grips_is_an_inactive_non_specialist():
    r = robot_behaviour([life(), life()], [0, 0], [life(), life()])
    assert r.inactive and math.isnan(r.s) and r.label == NON_SPECIALIST


def test_team_labels_composition_and_heterogeneity():
    logs = {"grips": [[life(a=3), life(b=2), life(a=1, b=1, c=1)]],   # [lifetime][robot][type]
            "switches": [[0, 0, 2]],
            "hold_steps": [[life(a=9), life(b=9), life(a=1, b=1, c=1)]]}
    labels = [b.label for b in team_behaviour(logs)]
    assert labels == ["A", "B", NON_SPECIALIST]
    assert composition(labels) == {"A": 1, "B": 1, "C": 0, "none": 1}
    assert is_heterogeneous(labels)
    assert not is_heterogeneous(["B", "B", NON_SPECIALIST])


def test_malformed_logs_are_named():
    with pytest.raises(ValueError, match="shape"):
        team_behaviour({"grips": [[life(a=1)]], "switches": [[0, 0]],
                        "hold_steps": [[life(a=1)]]})
    with pytest.raises(ValueError, match="switches"):
        team_behaviour({"grips": [[life(a=1)]], "hold_steps": [[life()]]})
    with pytest.raises(ValueError, match="non-negative integer"):
        robot_behaviour([life(a=1.5)], [0], [life()])
    with pytest.raises(ValueError, match="unknown label"):
        composition(["A", "D"])
