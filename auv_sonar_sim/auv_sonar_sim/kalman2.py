"""2x2 float algebra of the mine localizer's Kalman filter, bit for bit numpy's on this stack.

numpy's 2x2 ``@`` goes to OpenBLAS's small-matrix kernels and ``np.linalg.inv`` to LAPACK
``gesv``; both use fused multiply-adds. With the track state held as floats, these functions
give exactly their floats (test/auv_sonar_sim/test_sonar_fast_paths.py checks them against
numpy on random
general, covariance-like, diagonal and signed-zero matrices):

- a sum of two products ``a0 b0 + a1 b1`` is ``fma(a1, b1, fma(a0, b0, +0))`` (``_dot2``);
  ``A @ B`` sums over k = 0, 1, ``A @ v`` (gemv) over k = 1, 0;
- the inverse is LU with partial pivoting, ``l = c (1/a)``, ``u = d - l b``, then back
  substitution by reciprocal pivots with a fused ``y0 - b x1`` (``_inv2``).

``fma`` is C99's (libm through ctypes; ``math.fma`` from Python 3.13), called only when
rounding can differ: a product with a zero factor, or added to a zero, is exact, so the
noise-free sonar's diagonal matrices never reach it (``kalman_update_diagonal``).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import math
import sys
from collections.abc import Callable
from fractions import Fraction

import numpy as np
from numpy.typing import NDArray

__all__ = ['Mat2', 'kalman_update', 'matmul2', 'matmul2_t']

FloatArray = NDArray[np.float64]
Mat2 = tuple[float, float, float, float]  # (m00, m01, m10, m11)
_SFMIN = sys.float_info.min

try:  # np.linalg.inv of a float64 matrix is this gufunc under this error state; calling it
    # directly skips the wrapper's checks and conversions (about 2 us of its 3.7 us), same bits
    from numpy.linalg import _linalg as _la
    from numpy.linalg import _umath_linalg as _ula

    @np.errstate(call=_la._raise_linalgerror_singular,  # type: ignore[attr-defined]
                 invalid='call', over='ignore', divide='ignore', under='ignore')
    def _inv(a: FloatArray) -> FloatArray:
        """``np.linalg.inv`` of a float64 (2, 2) array (LinAlgError when singular)."""
        return _ula.inv(a, signature='d->d')  # type: ignore[no-any-return]
except (ImportError, AttributeError):  # pragma: no cover - another numpy: its public inv
    _inv = np.linalg.inv  # type: ignore[assignment]



def _fma_exact(a: float, b: float, c: float) -> float:  # pragma: no cover - no libm fma
    """``a * b + c`` rounded once (exact rational arithmetic; finite inputs)."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def _libm_fma() -> Callable[[float, float, float], float]:
    """C99 ``fma`` (correctly rounded): ``math.fma`` (Python >= 3.13) or libm's via ctypes."""
    if hasattr(math, 'fma'):  # pragma: no cover - Python >= 3.13
        return math.fma  # type: ignore[no-any-return]
    for name in ('libm.so.6', None):
        try:  # (find_library runs ldconfig: only when the usual name is missing)
            fn = ctypes.CDLL(name or ctypes.util.find_library('m')).fma
        except (OSError, AttributeError, TypeError):  # pragma: no cover - no libm
            continue
        fn.argtypes = (ctypes.c_double, ctypes.c_double, ctypes.c_double)
        fn.restype = ctypes.c_double
        return fn
    return _fma_exact  # pragma: no cover


_FMA = _libm_fma()


def _fma(a: float, b: float, c: float) -> float:
    """``a * b + c`` rounded once, as OpenBLAS's 2x2 kernels compute a sum of two products.

    When ``a`` or ``b`` is zero the product is an exact signed zero, and when ``c`` is zero
    and the product does not underflow the sum is the product: then one rounding of the plain
    expression is the fused one (the noise-free filter's diagonal matrices never reach libm).
    """
    if a == 0.0 or b == 0.0:
        return a * b + c
    if c == 0.0:
        ab = a * b
        if ab != 0.0:
            return ab + c
    return _FMA(a, b, c)


def _inv2(m: Mat2) -> Mat2:
    """``np.linalg.inv`` of a 2x2 matrix, bit for bit: LAPACK ``gesv`` against the identity as
    OpenBLAS computes it (partial pivoting, ``l = c (1/a)``, ``u = d - l b``, back substitution
    by reciprocal pivots with a fused ``y0 - b x1``); numpy's own gufunc (raising
    ``LinAlgError`` when singular) for a zero pivot or a non-finite result."""
    a, b, c, d = m
    swap = abs(c) > abs(a)
    if swap:
        a, b, c, d = c, d, a, b
    if abs(a) >= _SFMIN:  # (LAPACK divides by a smaller pivot)
        l = c * (1.0 / a)
        u = d - l * b
        if u != 0.0:
            ia, iu = 1.0 / a, 1.0 / u
            # right-hand sides (1, 0) and (0, 1) (the columns of P I): forward y1 - l y0
            xa1, xb1 = (0.0 - l) * iu, (1.0 - l * 0.0) * iu
            xa0, xb0 = _fma(-b, xa1, 1.0) * ia, _fma(-b, xb1, 0.0) * ia
            out = (xb0, xa0, xb1, xa1) if swap else (xa0, xb0, xa1, xb1)
            if math.isfinite(out[0] + out[1] + out[2] + out[3]):
                return out
    return tuple(_inv(np.array(m).reshape(2, 2)).ravel().tolist())  # type: ignore[return-value]


def _dot2(a0: float, b0: float, a1: float, b1: float) -> float:
    """``a0 b0 + a1 b1`` as OpenBLAS's small kernels sum it: ``fma(a1, b1, fma(a0, b0, +0))``
    (the +0 accumulator turns an exact -0 product into +0)."""
    acc = a0 * b0 + 0.0 if a0 == 0.0 or b0 == 0.0 else a0 * b0
    return _fma(a1, b1, acc)


def matmul2(a: Mat2, b: Mat2) -> Mat2:
    """``a @ b`` of 2x2 float64 arrays as numpy computes it (``_dot2`` over k = 0, 1)."""
    return (_dot2(a[0], b[0], a[1], b[2]), _dot2(a[0], b[1], a[1], b[3]),
            _dot2(a[2], b[0], a[3], b[2]), _dot2(a[2], b[1], a[3], b[3]))


def matmul2_t(a: Mat2, b: Mat2) -> Mat2:
    """``a @ b.T`` (a transposed view) as numpy computes it."""
    return (_dot2(a[0], b[0], a[1], b[1]), _dot2(a[0], b[2], a[1], b[3]),
            _dot2(a[2], b[0], a[3], b[1]), _dot2(a[2], b[2], a[3], b[3]))


def kalman_update(x: tuple[float, float], p: Mat2, z: tuple[float, float], rz: Mat2
            ) -> tuple[tuple[float, float], Mat2]:
    """One static-point Kalman update in floats, bit for bit numpy's 2x2 algebra:
    ``K = P (P + Rz)^-1``, ``x + K (z - x)``, ``P' = (I - K) P``, ``(P' + P'^T) / 2``."""
    p00, p01, p10, p11 = p
    if p01 == 0.0 and p10 == 0.0 and rz[1] == 0.0 and rz[2] == 0.0 and p00 > 0.0 \
            and p11 > 0.0:
        out = kalman_update_diagonal(x, p00, p11, z, p00 + rz[0], p11 + rz[3])
        if out is not None:
            return out
    s = (p00 + rz[0], p01 + rz[1], p10 + rz[2], p11 + rz[3])
    k = matmul2(p, _inv2(s))
    n0, n1 = z[0] - x[0], z[1] - x[1]
    # matrix @ vector (gemv): over k = 1, 0
    xn = (x[0] + _dot2(k[1], n1, k[0], n0), x[1] + _dot2(k[3], n1, k[2], n0))
    q = matmul2((1.0 - k[0], 0.0 - k[1], 0.0 - k[2], 1.0 - k[3]), p)
    off = 0.5 * (q[1] + q[2])
    return xn, (0.5 * (q[0] + q[0]), off, 0.5 * (q[2] + q[1]), 0.5 * (q[3] + q[3]))


def kalman_update_diagonal(x: tuple[float, float], p00: float, p11: float, z: tuple[float, float],
                     s00: float, s11: float) -> tuple[tuple[float, float], Mat2] | None:
    """``_kalman`` for diagonal P > 0 and Rz (signed-zero off-diagonals), the noise-free
    sonar's case: every fused sum then has one non-zero product, the inverse is
    ``(1/s00, +0, +0, 1/s11)``, K, I - K and P' are diagonal with +0 off-diagonals. None (the
    general path) when a pivot is tiny or a product is zero (signed zeros, underflow)."""
    if not (s00 >= _SFMIN and s11 >= _SFMIN):
        return None
    k00, k11 = p00 * (1.0 / s00), p11 * (1.0 / s11)
    n0, n1 = z[0] - x[0], z[1] - x[1]
    w0, w1 = k00 * n0, k11 * n1  # (+0 for z = x, as the fused sums give)
    q00, q11 = (1.0 - k00) * p00, (1.0 - k11) * p11
    if (w0 == 0.0 and (n0 != 0.0 or math.copysign(1.0, n0) < 0.0)) or q00 == 0.0 \
            or (w1 == 0.0 and (n1 != 0.0 or math.copysign(1.0, n1) < 0.0)) or q11 == 0.0:
        return None
    return (x[0] + w0, x[1] + w1), (0.5 * (q00 + q00), 0.0, 0.0, 0.5 * (q11 + q11))
