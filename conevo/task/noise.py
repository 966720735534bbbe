"""Motor noise that every engine draws identically: a counter-based Gaussian.

A compiled kernel running trials in parallel threads cannot share one sequential random
stream and stay reproducible, so each noise value is a pure function of
``(key, counter)``: the key comes from the trial's seeded scenario, the counter names the
lifetime step, robot and axis. SplitMix64's finaliser hashes the pair; the top 12 bits pick one
of 4096 standard-normal quantiles (scaled to unit variance, tails cut at 3.5 sigma). Integer
arithmetic and a table lookup give the same bits in the NumPy reference and in Numba.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.special import ndtri

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_S30, _S27, _S31, _S52 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(52)

#: Noise counters give each robot index this many slots, whatever the team size.
NOISE_ROBOT_STRIDE = 1024

_q = ndtri((np.arange(4096) + 0.5) / 4096)
#: 4096 equiprobable standard-normal values with unit variance.
GAUSS_TABLE = _q / np.sqrt(np.mean(_q * _q))


def mix(key, counter):
    """SplitMix64 finaliser of ``key + (counter + 1) * golden``; works on scalars and arrays."""
    z = key + (counter + np.uint64(1)) * _GOLDEN
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


mix_compiled = numba.njit(cache=True, inline="always")(mix)


@numba.njit(cache=True, error_model="numpy", inline="always")
def gaussian(key: np.uint64, counter: np.uint64) -> float:
    """A standard-normal draw named by ``(key, counter)``."""
    return GAUSS_TABLE[np.int64(mix_compiled(key, counter) >> _S52)]


def gaussian_numpy(key: np.ndarray, counter: np.ndarray) -> np.ndarray:
    """:func:`gaussian` over arrays of keys and counters (uint64)."""
    with np.errstate(over="ignore"):
        return GAUSS_TABLE[(mix(key, counter) >> _S52).astype(np.int64)]


def noise_counter(step, robot, axis, n_robots):
    """The counter that names one noise value: step-major, then robot, then axis."""
    return (step * n_robots + robot) * 2 + axis
