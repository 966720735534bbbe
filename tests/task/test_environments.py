"""Table I and Table II, and the construction rule tables."""

import numpy as np
import pytest

from conevo.task.environments import ENVIRONMENTS, Environment, get_environment, robots_required
from conevo.task.rules import demand_inputs, rule_tables, solo_ceiling

TABLE_I = {1: (5, 5, 0), 2: (4, 5, 1), 3: (3, 5, 2), 4: (2, 5, 3), 5: (1, 5, 4),
           6: (0, 5, 5), 7: (0, 6, 4), 8: (0, 7, 3), 9: (0, 8, 2), 10: (0, 9, 1)}


def test_every_schema_counts_equal_table_one():
    assert sorted(ENVIRONMENTS) == list(range(1, 11))
    for env_id, counts in TABLE_I.items():
        env = get_environment(env_id)
        assert len(env.schema) == 10
        assert tuple(env.schema.count(t) for t in "ABC") == counts == env.blocks


def test_r_max_matches_decisions_f1():
    expected = [35, 43, 51, 59, 67, 75, 70, 65, 60, 55]
    assert [get_environment(i).r_max for i in range(1, 11)] == expected


def test_table_two_joins():
    assert robots_required("A", "B") == robots_required("B", "A") == 1
    assert robots_required("B", "C") == robots_required("C", "B") == 2
    assert robots_required("B", "B") == 3
    for a, b in ("AA", "AC", "CC"):
        with pytest.raises(ValueError, match="cannot be joined"):
            robots_required(a, b)


def test_bad_environments_are_rejected():
    with pytest.raises(ValueError, match="unknown environment"):
        get_environment(11)
    with pytest.raises(ValueError, match="cannot be joined"):
        Environment(99, "AC", (1, 0, 1))
    with pytest.raises(ValueError, match="more blocks"):
        Environment(99, "ABAB", (1, 2, 0))


def test_sequential_demand():
    t = rule_tables(get_environment(1), "sequential")
    assert t.demand[0, 0].tolist() == [1.0, 0.5, 0.0]  # A next, then B
    assert t.demand[0, 1].tolist() == [0.5, 1.0, 0.0]
    t = rule_tables(get_environment(10), "sequential")
    assert t.demand[0, 0].tolist() == [0.0, 0.5, 1.0]  # C seed, then B
    assert t.demand[0, 1].tolist() == [0.0, 1.0, 0.0]  # only B's remain
    assert t.demand[0, 10].tolist() == [0.0, 0.0, 0.0]  # complete: no demand


def test_two_ended_demand_and_the_papers_both_half_example():
    # "If block types B and C are both required after type A ... S-13 and S-14 each 0.5":
    # structure B at position 2 of BABAC, an A is next at both ends, then B or C.
    assert demand_inputs([1, 0, 1, 0, 2], 2, 3, "two_ended").tolist() == [1.0, 0.5, 0.5]
    t = rule_tables(get_environment(6), "two_ended")  # CBCBCBCBCB
    assert t.demand[1, 2].tolist() == [0.0, 0.5, 1.0]  # B at 1: C at both ends, then B
    assert t.demand[0, 0].tolist() == [0.0, 1.0, 1.0]  # empty: any type of the schema


def test_join_tables_need_one_two_three_robots():
    t = rule_tables(get_environment(10), "sequential")  # CBBBBBBBBB
    assert t.join[0, 0, 2].tolist() == [0, 1, 1]  # the C seed: one holder
    assert t.join[0, 0, 1, 2] == 0  # a B cannot start the structure
    assert t.join[0, 1, 1].tolist() == [0, 2, 2]  # B onto C: two robots
    assert t.join[0, 2, 1].tolist() == [0, 3, 3]  # B onto B: three robots
    t = rule_tables(get_environment(1), "sequential")
    assert t.join[0, 1, 0, 2] == 0 and t.join[0, 1, 1, 2] == 1  # after A only B, 1 robot
    t = rule_tables(get_environment(6), "two_ended")
    assert t.join[0, 0, 1].tolist() == [1, 2, 1]  # a B seed takes position 1
    assert t.join[1, 2, 2].tolist() == [1, 3, 2]  # C joins at the right end first
    assert np.all(t.join[0, 10, :, 2] == 0)


def test_solo_ceilings_follow_from_the_rules():
    # the 1-robot prefix of each schema (the seed included): A-B joins in envs 1-5, the seed
    # C alone in envs 6-10 (B-C needs two robots)
    expected = {1: 35 / 35, 2: 28 / 43, 3: 21 / 51, 4: 14 / 59, 5: 7 / 67, 6: 10 / 75,
                7: 10 / 70, 8: 10 / 65, 9: 10 / 60, 10: 10 / 55}
    for env_id, value in expected.items():
        assert solo_ceiling(get_environment(env_id)) == pytest.approx(value)
    # with two open ends the seed may be of any type: in env 5 (ABCBCBCBCB) a seed C alone
    # (10) is worth more than the A-B prefix (7)
    assert solo_ceiling(get_environment(5), "two_ended") == pytest.approx(10 / 67)
