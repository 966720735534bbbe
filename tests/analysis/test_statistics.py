"""Welch's t, Cohen's d and the 95 % interval against hand-computed values; degenerate input."""

import math

import pytest
from scipy import stats

from conevo.analysis.statistics import mean_sd, welch


def test_welch_t_d_and_interval_match_the_hand_computation():
    # a: mean 2.5, var 5/3; b: mean 5, var 20/3; n = 4 each
    # se^2 = 5/12 + 20/12 = 25/12, t = -2.5 / sqrt(25/12) = -sqrt(3)
    # df = (25/12)^2 / (((5/12)^2 + (20/12)^2) / 3) = 75/17
    # pooled sd = sqrt((5 + 20) / 6), d = -2.5 / sqrt(25/6) = -sqrt(1.5)
    c = welch([1, 2, 3, 4], [2, 4, 6, 8])
    df = 75 / 17
    half = stats.t.ppf(0.975, df) * math.sqrt(25 / 12)
    assert (c.mean_a, c.mean_b, c.n_a, c.n_b) == (2.5, 5.0, 4, 4)
    assert c.t == pytest.approx(-math.sqrt(3))
    assert c.cohens_d == pytest.approx(-math.sqrt(1.5))
    assert c.p_value == pytest.approx(2 * stats.t.sf(math.sqrt(3), df))
    assert (c.ci_low, c.ci_high) == pytest.approx((-2.5 - half, -2.5 + half))
    assert not c.significant and c.note == ""


def test_a_clear_difference_is_significant_and_its_interval_excludes_zero():
    c = welch([0.80, 0.82, 0.79, 0.81, 0.83], [0.20, 0.22, 0.19, 0.21, 0.18])
    assert c.significant and c.t > 0 and c.ci_low > 0 and c.cohens_d > 10


def test_one_constant_sample_is_still_testable():
    c = welch([0.0, 0.0, 0.0], [0.1, 0.2, 0.3])
    # df = n_b - 1 = 2 when only b varies
    assert c.t == pytest.approx(-0.2 / math.sqrt(0.01 / 3))
    assert c.p_value == pytest.approx(2 * stats.t.sf(abs(c.t), 2))


@pytest.mark.parametrize("a, b, note", [
    ([0.5], [0.1, 0.2], "fewer than 2"),
    ([], [0.1, 0.2], "fewer than 2"),
    ([0.0, 0.0], [0.0, 0.0, 0.0], "no variance and equal means"),
    ([0.3, 0.3], [0.1, 0.1], "no variance in either"),
])
def test_undefined_tests_are_nan_with_a_reason(a, b, note):
    c = welch(a, b)
    assert all(math.isnan(v) for v in (c.t, c.p_value, c.cohens_d, c.ci_low, c.ci_high))
    assert note in c.note and not c.significant


def test_mean_sd_and_non_finite_values():
    assert mean_sd([1, 2, 3]) == (2.0, 1.0, 3)
    mean, sd, n = mean_sd([4.0])
    assert mean == 4.0 and math.isnan(sd) and n == 1
    with pytest.raises(ValueError, match="finite"):
        welch([1.0, float("nan")], [1.0, 2.0])


def test_nearly_equal_runs_are_tested_without_a_warning():
    import warnings

    from conevo.analysis.statistics import p_greater, welch

    close = [0.18181818181818182, 0.18181818181818185, 0.18181818181818182, 0.1818181818181818]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        comp = welch(close, [0.1, 0.2, 0.15])
        p = p_greater(close, [0.0, 0.01, 0.0])
    assert 0 < comp.p_value < 1 and 0 <= p < 0.05
