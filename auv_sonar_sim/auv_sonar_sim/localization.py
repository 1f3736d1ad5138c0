"""Mine localization from sonar contacts and the vehicle pose (thesis section IV-D).

Each contact (range R, bearing b relative to heading psi, + starboard) from the vehicle at
(x, y) in ``map_ned`` is a world position ``z = (x + R cos a, y + R sin a)`` with ``a = psi + b``
and covariance ``Rz = J diag(sr^2, sb^2) J^T + floor^2 I``, ``J = [[cos a, -R sin a],
[sin a, R cos a]]`` (first-order propagation of the range/bearing noise; the floor keeps Rz
invertible for a noise-free sonar). The vehicle pose is taken as exact.

Association per scan: global nearest neighbour, greedy on increasing distance between a
contact's position and a track estimate, each track and contact used at most once, accepted
inside the gate (Euclidean ``gate_m``, or additionally the Mahalanobis distance
``nu^T (P + Rz)^-1 nu <= gate_chi2`` with ``GateMode.MAHALANOBIS``). Unassociated contacts open
new tracks. Each track is a linear Kalman filter of a static point (equivalently a weighted
least-squares mean): ``K = P (P + Rz)^-1``, ``x += K nu``, ``P = (I - K) P``.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from fractions import Fraction

import numpy as np
from numpy.typing import NDArray

from auv_dynamics.param_schema import meta, validate_fields
from auv_dynamics.units import ft
from auv_sonar_sim.errors import SonarSimError
from auv_sonar_sim.minefield import Minefield
from auv_sonar_sim.sonar import Detection

__all__ = ['GateMode', 'LocalizationParams', 'MineEstimate', 'MineLocalizer',
           'localization_errors', 'estimates_xy']

FloatArray = NDArray[np.float64]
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


class GateMode(Enum):
    """Association gate."""

    EUCLIDEAN = 'euclidean'
    MAHALANOBIS = 'mahalanobis'


@dataclass(frozen=True)
class LocalizationParams:
    """Localizer parameters, SI; noise std should match the sonar's."""

    gate_m: float = field(default=ft(10.0), metadata=meta(
        'association gate: max distance contact - estimate', 'm', gt=0.0))
    range_noise_std_m: float = field(default=0.0, metadata=meta(
        'sonar range noise std assumed by the filter', 'm', ge=0.0))
    bearing_noise_std_rad: float = field(default=0.0, metadata=meta(
        'sonar bearing noise std assumed by the filter', 'rad', ge=0.0))
    min_detections_to_report: int = field(default=1, metadata=meta(
        'contacts a track needs before it is published', ge=1))
    position_noise_floor_m: float = field(default=0.01, metadata=meta(
        'std floor added to every contact position', 'm', gt=0.0))
    gate_mode: GateMode = field(default=GateMode.EUCLIDEAN, metadata=meta(
        'association gate (mahalanobis: plus the chi-square test)'))
    gate_chi2: float = field(default=13.8, metadata=meta(  # chi-square 2 dof, p = 0.001
        'Mahalanobis gate threshold (chi-square, 2 dof)', gt=0.0))

    def __post_init__(self) -> None:
        validate_fields(self, SonarSimError)
        if not isinstance(self.gate_mode, GateMode):
            raise SonarSimError('LocalizationParams.gate_mode must be a GateMode')


@dataclass(frozen=True)
class MineEstimate:
    """Estimated mine position in ``map_ned`` with its 2x2 covariance (m^2)."""

    id: int
    x_m: float
    y_m: float
    covariance_m2: FloatArray
    detection_count: int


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


Mat2 = tuple[float, float, float, float]  # (m00, m01, m10, m11)
_SFMIN = sys.float_info.min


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


def _matmul2(a: Mat2, b: Mat2) -> Mat2:
    """``a @ b`` of 2x2 float64 arrays as numpy computes it (``_dot2`` over k = 0, 1)."""
    return (_dot2(a[0], b[0], a[1], b[2]), _dot2(a[0], b[1], a[1], b[3]),
            _dot2(a[2], b[0], a[3], b[2]), _dot2(a[2], b[1], a[3], b[3]))


def _matmul2_t(a: Mat2, b: Mat2) -> Mat2:
    """``a @ b.T`` (a transposed view) as numpy computes it."""
    return (_dot2(a[0], b[0], a[1], b[1]), _dot2(a[0], b[2], a[1], b[3]),
            _dot2(a[2], b[0], a[3], b[1]), _dot2(a[2], b[2], a[3], b[3]))


def _kalman(x: tuple[float, float], p: Mat2, z: tuple[float, float], rz: Mat2
            ) -> tuple[tuple[float, float], Mat2]:
    """One static-point Kalman update in floats, bit for bit numpy's 2x2 algebra:
    ``K = P (P + Rz)^-1``, ``x + K (z - x)``, ``P' = (I - K) P``, ``(P' + P'^T) / 2``."""
    p00, p01, p10, p11 = p
    if p01 == 0.0 and p10 == 0.0 and rz[1] == 0.0 and rz[2] == 0.0 and p00 > 0.0 \
            and p11 > 0.0:
        out = _kalman_diagonal(x, p00, p11, z, p00 + rz[0], p11 + rz[3])
        if out is not None:
            return out
    s = (p00 + rz[0], p01 + rz[1], p10 + rz[2], p11 + rz[3])
    k = _matmul2(p, _inv2(s))
    n0, n1 = z[0] - x[0], z[1] - x[1]
    # matrix @ vector (gemv): over k = 1, 0
    xn = (x[0] + _dot2(k[1], n1, k[0], n0), x[1] + _dot2(k[3], n1, k[2], n0))
    q = _matmul2((1.0 - k[0], 0.0 - k[1], 0.0 - k[2], 1.0 - k[3]), p)
    off = 0.5 * (q[1] + q[2])
    return xn, (0.5 * (q[0] + q[0]), off, 0.5 * (q[2] + q[1]), 0.5 * (q[3] + q[3]))


def _kalman_diagonal(x: tuple[float, float], p00: float, p11: float, z: tuple[float, float],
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


class _TrackFilter:
    __slots__ = ('_estimate', 'id', 'n', 'p', 'x')

    def __init__(self, tid: int, z: tuple[float, float], rz: Mat2) -> None:
        self.id, self.x, self.p, self.n = tid, z, rz, 1
        self._estimate: MineEstimate | None = None

    def update(self, z: tuple[float, float], rz: Mat2) -> None:
        self.x, self.p = _kalman(self.x, self.p, z, rz)
        self.n += 1
        self._estimate = None

    def estimate(self) -> MineEstimate:
        if self._estimate is None:  # unchanged since the last call: the same (frozen) value
            cov = np.array(self.p).reshape(2, 2)
            cov.setflags(write=False)
            self._estimate = MineEstimate(self.id, self.x[0], self.x[1], cov, self.n)
        return self._estimate


class MineLocalizer:
    """Multi-mine localizer (module docstring)."""

    def __init__(self, params: LocalizationParams | None = None) -> None:
        self.params = params if params is not None else LocalizationParams()
        self._tracks: list[_TrackFilter] = []
        self._reported: list[MineEstimate] = []
        p = self.params
        sr2, sb2 = p.range_noise_std_m ** 2, p.bearing_noise_std_rad ** 2
        self._r_polar: Mat2 = (sr2, 0.0, 0.0, sb2)
        f = p.position_noise_floor_m ** 2
        self._r_floor: Mat2 = (f * 1.0, f * 0.0, f * 0.0, f * 1.0)  # (floor^2 I, as numpy's)
        # a noise-free sonar: J 0 J^T + floor is the floor itself, bit for bit (every term is
        # a signed zero, and a signed zero plus the floor's entries gives them unchanged)
        self._noise_free = sr2 == 0.0 and sb2 == 0.0
        # |dx| > gate implies hypot(dx, dy) > gate (a faithful hypot is >= |dx|); the margin
        # keeps the shortcut clear of the last bit
        self._gate_box = p.gate_m * (1.0 + 1e-12)

    def _measure(self, d: Detection, x: float, y: float, psi: float
                 ) -> tuple[tuple[float, float], Mat2]:
        a, r = psi + d.bearing_rad, d.range_m
        c, s = math.cos(a), math.sin(a)
        z = (x + r * c, y + r * s)
        if self._noise_free and abs(r) < 1e300:  # (no overflow to inf in the Jacobian)
            return z, self._r_floor
        jac = (c, -r * s, s, r * c)
        j = _matmul2_t(_matmul2(jac, self._r_polar), jac)
        f = self._r_floor
        return z, (j[0] + f[0], j[1] + f[1], j[2] + f[2], j[3] + f[3])

    def _mahalanobis_rejects(self, tr: _TrackFilter, z: tuple[float, float], rz: Mat2
                             ) -> bool:
        nu = np.array(z) - np.array(tr.x)
        s = np.array(tr.p).reshape(2, 2) + np.array(rz).reshape(2, 2)
        return float(nu @ np.linalg.solve(s, nu)) > self.params.gate_chi2

    def update(self, detections: Sequence[Detection], x_m: float, y_m: float,
               psi_rad: float) -> list[MineEstimate]:
        """Fuse one scan taken at vehicle pose (x, y, psi) in ``map_ned``; returns estimates."""
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(psi_rad)):
            raise SonarSimError('MineLocalizer.update: pose must be finite')
        if not detections:
            return list(self._reported)
        meas = [self._measure(d, x_m, y_m, psi_rad) for d in detections
                if math.isfinite(d.range_m) and math.isfinite(d.bearing_rad)]
        gate, box, pairs = self.params.gate_m, self._gate_box, []
        mahalanobis = self.params.gate_mode is GateMode.MAHALANOBIS
        tracks = self._tracks
        for j, (z, rz) in enumerate(meas):
            z0, z1 = z
            for i, tr in enumerate(tracks):
                dx, dy = z0 - tr.x[0], z1 - tr.x[1]
                if dx > box or -dx > box or dy > box or -dy > box:
                    continue  # (hypot >= max(|dx|, |dy|) > gate)
                dist = math.hypot(dx, dy)
                if dist > gate or (mahalanobis and self._mahalanobis_rejects(tr, z, rz)):
                    continue
                pairs.append((dist, i, j))
        used_m: set[int] = set()
        if pairs:
            used_t: set[int] = set()
            if len(pairs) > 1:
                pairs.sort()
            for _, i, j in pairs:
                if i in used_t or j in used_m:
                    continue
                used_t.add(i)
                used_m.add(j)
                tracks[i].update(*meas[j])
        for j, (z, rz) in enumerate(meas):
            if j not in used_m:
                tracks.append(_TrackFilter(len(tracks), z, rz))
        if meas:
            n = self.params.min_detections_to_report
            self._reported = [t.estimate() for t in tracks if t.n >= n]
        return list(self._reported)

    @property
    def estimates(self) -> list[MineEstimate]:
        """Tracks with at least ``min_detections_to_report`` contacts, in creation order."""
        return list(self._reported)


def estimates_xy(estimates: Sequence[MineEstimate]) -> FloatArray:
    """(N, 2) positions of the estimates (e.g. ``PathGenerator.step`` input), ``map_ned``."""
    return np.array([[e.x_m, e.y_m] for e in estimates], dtype=np.float64).reshape(-1, 2)


def localization_errors(estimates: Sequence[MineEstimate], minefield: Minefield) -> FloatArray:
    """Per true mine: distance (m) to the nearest estimate; inf if there are no estimates."""
    truth = minefield.positions_m
    est = estimates_xy(estimates)
    if est.shape[0] == 0:
        return np.full(truth.shape[0], np.inf)
    d = np.hypot(truth[:, None, 0] - est[None, :, 0], truth[:, None, 1] - est[None, :, 1])
    return np.asarray(np.min(d, axis=1), dtype=np.float64)
