"""The logistic unit shared by every controller, compiled and bit-reproducible.

``math.exp`` is the platform's libm and NumPy's ``np.exp`` has its own SIMD kernels; the two
disagree in the last bit for about one input in twenty on AVX-512 machines, and libm differs
between operating systems. A controller is a chaotic system (an argmax picks the action), so a
one-ulp difference can change a whole lifetime. The exponential below is built from IEEE-754
basic operations only (Cody-Waite range reduction, a degree-12 Taylor polynomial, the power of
two assembled from its bits), so the compiled engine, the NumPy reference (through the
``numba.vectorize`` ufunc of the same function) and any machine give the same bits. Relative
error is below 4e-16 on the clamped range. It has no branch and no call, so a layer of units
compiles to SIMD code (``error_model="numpy"`` drops Numba's division-by-zero check, which
would otherwise stop the vectoriser).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from conevo.validation import InputError

#: Pre-activations are clamped to this magnitude; the logistic is 1 - 2e-22 there.
CLAMP = 50.0
_INV_LN2 = 1.4426950408889634
# ln 2 split so that k * _LN2_HI is exact for |k| < 2**20 (the low 21 bits are zero).
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
#: Taylor coefficients of e^r, highest degree first (Horner order).
_TAYLOR = tuple(1.0 / math.factorial(n) for n in range(12, -1, -1))
_EXPONENT_BIAS = 1023.0
_MANTISSA_BITS = 52
# Adding 2**52 to an integer-valued float in [0, 2**52) leaves the integer in the low mantissa bits.
_TWO_52 = 4503599627370496.0


@intrinsic
def _float_from_bits(typingctx, bits):
    """Reinterpret the 64 bits of an integer as a float64 (no conversion)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@intrinsic
def _bits_from_float(typingctx, x):
    """Reinterpret a float64 as the 64 bits of an integer (no conversion)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@numba.njit(cache=True, error_model="numpy")
def exp_clamped(x: float) -> float:
    """exp(x) for x clamped to [-CLAMP, CLAMP], from basic float operations only."""
    x = min(max(x, -CLAMP), CLAMP)
    # k stays a float: a float-to-integer conversion has no vector instruction before AVX-512,
    # so it would split every SIMD lane apart. The biased exponent k + 1023 (in [950, 1096])
    # reaches the integer unit through the 2**52 trick instead: the same bits, vectorised.
    k = np.floor(x * _INV_LN2 + 0.5)
    r = (x - k * _LN2_HI) - k * _LN2_LO
    p = _TAYLOR[0]
    for i in range(1, len(_TAYLOR)):
        p = p * r + _TAYLOR[i]
    biased = _bits_from_float((k + _EXPONENT_BIAS) + _TWO_52)
    return p * _float_from_bits(biased << _MANTISSA_BITS)


@numba.njit(cache=True, error_model="numpy")
def sigmoid(z: float, slope: float) -> float:
    """Logistic 1 / (1 + exp(-slope * z)); slope 1 is CONE-2's unit, 4.9 NEAT's steepened one."""
    return 1.0 / (1.0 + exp_clamped(-slope * z))


@numba.vectorize(["float64(float64, float64)"], cache=True)
def sigmoid_ufunc(z, slope):  # pragma: no cover - compiled
    """Element-wise :func:`sigmoid` for NumPy code: the same bits as the compiled scalar."""
    return 1.0 / (1.0 + exp_clamped(-slope * z))


def check_slope(slope: float, what: str) -> float:
    """``slope`` if it is a finite positive number, else a ``ValueError`` naming ``what``
    (at zero, below or at infinity every unit becomes a constant or a step)."""
    if not (math.isfinite(slope) and slope > 0):
        raise InputError(f"{what} must be a positive number, got {slope!r}")
    return slope
