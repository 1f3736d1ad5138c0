"""2x2 float algebra of the mine localizer's Kalman filter, in explicit fixed-order arithmetic.

Every entry is written out as IEEE-754 double operations in a fixed order, with no library
call: a sum of two products ``a0 b0 + a1 b1`` is two rounded products and one rounded sum
(``_dot2``, no fused multiply-add), the inverse is the adjugate over the determinant
(``inv2``). The result is therefore the same on every CPU, whatever BLAS or LAPACK kernel
numpy would pick there (numpy's ``@`` and ``np.linalg.inv`` go to OpenBLAS, which chooses
its kernel, FMA or not, per CPU). test/auv_sonar_sim/test_sonar_fast_paths.py checks these
functions against exact rational arithmetic (``fractions.Fraction``) with stated error bounds.
"""
from __future__ import annotations

import math
import sys

import numpy as np

__all__ = ['Mat2', 'inv2', 'kalman_update', 'kalman_update_diagonal', 'mahalanobis2',
           'matmul2', 'matmul2_t']

Mat2 = tuple[float, float, float, float]  # (m00, m01, m10, m11)
_SFMIN = sys.float_info.min


def _dot2(a0: float, b0: float, a1: float, b1: float) -> float:
    """``a0 b0 + a1 b1``: two rounded products, then their rounded sum (no fused step)."""
    return a0 * b0 + a1 * b1


def inv2(m: Mat2) -> Mat2:
    """The inverse of a 2x2 matrix: ``(d, -b, -c, a) / (a d - b c)``, each entry divided by
    the determinant; ``np.linalg.LinAlgError`` when the determinant is zero or the inverse is
    not finite (a singular or overflowing matrix)."""
    a, b, c, d = m
    det = a * d - b * c
    if det != 0.0:
        out = (d / det, -b / det, -c / det, a / det)
        if math.isfinite(out[0] + out[1] + out[2] + out[3]):
            return out
    raise np.linalg.LinAlgError('Singular matrix')


def matmul2(a: Mat2, b: Mat2) -> Mat2:
    """``a @ b`` of 2x2 matrices, each entry ``_dot2`` over k = 0, 1."""
    return (_dot2(a[0], b[0], a[1], b[2]), _dot2(a[0], b[1], a[1], b[3]),
            _dot2(a[2], b[0], a[3], b[2]), _dot2(a[2], b[1], a[3], b[3]))


def matmul2_t(a: Mat2, b: Mat2) -> Mat2:
    """``a @ b.T`` of 2x2 matrices, each entry ``_dot2`` over k = 0, 1."""
    return (_dot2(a[0], b[0], a[1], b[1]), _dot2(a[0], b[2], a[1], b[3]),
            _dot2(a[2], b[0], a[3], b[1]), _dot2(a[2], b[2], a[3], b[3]))


def mahalanobis2(nu: tuple[float, float], s: Mat2) -> float:
    """``nu^T s^-1 nu`` of a 2-vector: ``inv2(s)`` applied to ``nu`` (``_dot2`` per row),
    then ``nu0 w0 + nu1 w1`` (LinAlgError when ``s`` is singular)."""
    si = inv2(s)
    n0, n1 = nu
    return _dot2(n0, _dot2(si[0], n0, si[1], n1), n1, _dot2(si[2], n0, si[3], n1))


def kalman_update(x: tuple[float, float], p: Mat2, z: tuple[float, float], rz: Mat2
                  ) -> tuple[tuple[float, float], Mat2]:
    """One static-point Kalman update: ``K = P (P + Rz)^-1``, ``x + K (z - x)``,
    ``P' = (I - K) P``, returned symmetrized, ``(P' + P'^T) / 2``. Diagonal P > 0 and Rz
    take ``kalman_update_diagonal`` (the noise-free sonar's case)."""
    p00, p01, p10, p11 = p
    if p01 == 0.0 and p10 == 0.0 and rz[1] == 0.0 and rz[2] == 0.0 and p00 > 0.0 \
            and p11 > 0.0:
        out = kalman_update_diagonal(x, p00, p11, z, p00 + rz[0], p11 + rz[3])
        if out is not None:
            return out
    return _kalman_general(x, p, z, rz)


def _kalman_general(x: tuple[float, float], p: Mat2, z: tuple[float, float], rz: Mat2
                    ) -> tuple[tuple[float, float], Mat2]:
    """``kalman_update`` for any P and Rz, written out in 2x2 products (``matmul2``, ``inv2``)."""
    s = (p[0] + rz[0], p[1] + rz[1], p[2] + rz[2], p[3] + rz[3])
    k = matmul2(p, inv2(s))
    n0, n1 = z[0] - x[0], z[1] - x[1]
    xn = (x[0] + _dot2(k[0], n0, k[1], n1), x[1] + _dot2(k[2], n0, k[3], n1))
    q = matmul2((1.0 - k[0], 0.0 - k[1], 0.0 - k[2], 1.0 - k[3]), p)
    off = 0.5 * (q[1] + q[2])
    return xn, (q[0], off, off, q[3])


def kalman_update_diagonal(x: tuple[float, float], p00: float, p11: float,
                           z: tuple[float, float], s00: float, s11: float
                           ) -> tuple[tuple[float, float], Mat2] | None:
    """``kalman_update`` for diagonal P and Rz (``s = P + Rz`` given by its diagonal): the
    axes are independent, ``k = p / s``, ``x + k (z - x)``, ``(1 - k) p``, zero off-diagonals.
    None (the general path) when a pivot is not a normal float."""
    if not (s00 >= _SFMIN and s11 >= _SFMIN):
        return None
    k00, k11 = p00 / s00, p11 / s11
    xn = (x[0] + k00 * (z[0] - x[0]), x[1] + k11 * (z[1] - x[1]))
    return xn, ((1.0 - k00) * p00, 0.0, 0.0, (1.0 - k11) * p11)
