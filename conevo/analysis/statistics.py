"""Two-sample statistics of the report: Welch's t-test, Cohen's d, the 95 % interval.

The paper compares methods with "independent t-tests" (decisions I3). The report uses the
two-sided Welch test (no equal-variance assumption), Cohen's d with the pooled standard
deviation, and the 95 % confidence interval of mean(a) - mean(b) with the Welch-Satterthwaite
degrees of freedom. Where a quantity is undefined (fewer than two values in a sample, no
variance at all) it is NaN and :attr:`Comparison.note` says why; nothing raises on such data.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from scipy import stats

from conevo.validation import InputError

#: Significance level of every test of the report (decisions I3).
ALPHA = 0.05
NAN = float("nan")


@dataclass(frozen=True)
class Comparison:
    """Sample a against sample b; the interval is that of mean_a - mean_b."""

    mean_a: float
    mean_b: float
    n_a: int
    n_b: int
    t: float
    p_value: float
    cohens_d: float
    ci_low: float
    ci_high: float
    note: str = ""

    @property
    def difference(self) -> float:
        return self.mean_a - self.mean_b

    @property
    def significant(self) -> bool:
        """p < ALPHA (False when no test was possible)."""
        return bool(self.p_value < ALPHA)


def sample(values: Sequence[float], name: str = "sample") -> np.ndarray:
    """Values as a float array; non-finite values are a mistake of the caller."""
    arr = np.asarray(values, dtype=float).ravel()
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} holds a value that is not a finite number")
    return arr


def mean_sd(values: Sequence[float]) -> tuple[float, float, int]:
    """Mean, sample standard deviation (ddof 1; NaN below two values) and n."""
    mean, var, n = _moments(sample(values))
    return mean, math.sqrt(var) if n >= 2 else NAN, n


def welch(a: Sequence[float], b: Sequence[float]) -> Comparison:
    """Two-sided Welch t-test of a against b, Cohen's d and the 95 % interval."""
    x, y = sample(a, "sample a"), sample(b, "sample b")
    mean_a, var_a, n_a = _moments(x)
    mean_b, var_b, n_b = _moments(y)
    if n_a < 2 or n_b < 2:
        return Comparison(mean_a, mean_b, n_a, n_b, NAN, NAN, NAN, NAN, NAN,
                          "fewer than 2 values in a sample")
    pooled = math.sqrt(((n_a - 1) * var_a + (n_b - 1) * var_b) / (n_a + n_b - 2))
    if pooled == 0.0:
        note = ("no variance and equal means" if mean_a == mean_b
                else "no variance in either sample")
        return Comparison(mean_a, mean_b, n_a, n_b, NAN, NAN, NAN, NAN, NAN, note)
    se2_a, se2_b = var_a / n_a, var_b / n_b
    se = math.sqrt(se2_a + se2_b)
    df = (se2_a + se2_b) ** 2 / (se2_a**2 / (n_a - 1) + se2_b**2 / (n_b - 1))
    with quiet_moments():
        result = stats.ttest_ind(x, y, equal_var=False)
    half = float(stats.t.ppf(1 - ALPHA / 2, df)) * se
    diff = mean_a - mean_b
    return Comparison(mean_a, mean_b, n_a, n_b, float(result.statistic), float(result.pvalue),
                      diff / pooled, diff - half, diff + half)


def p_greater(values: Sequence[float], floor: Sequence[float]) -> float:
    """One-sided Welch t-test p-value of ``mean(values) > mean(floor)`` (NaN when undefined).

    Two samples without any variance give 0 when the values lie above the floor and 1
    otherwise (the test statistic is infinite or undefined there).
    """
    x, y = sample(values, "values"), sample(floor, "floor")
    if x.size < 2 or y.size < 2:
        return NAN
    if np.ptp(x) == 0 and np.ptp(y) == 0:
        return 0.0 if x.mean() > y.mean() else 1.0
    with quiet_moments():
        return float(stats.ttest_ind(x, y, equal_var=False, alternative="greater").pvalue)


@contextmanager
def quiet_moments() -> Iterator[None]:
    """SciPy's warning that a sample's values are nearly equal left out of the output: the
    runs of a cell often end on the same fitness to the last bits, and the test's result is
    what the report states (a sample with no variance at all is handled before the test)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Precision loss occurred", RuntimeWarning)
        yield


def _moments(x: np.ndarray) -> tuple[float, float, int]:
    mean = float(x.mean()) if x.size else NAN
    var = float(x.var(ddof=1)) if x.size >= 2 else NAN
    return mean, var, int(x.size)
