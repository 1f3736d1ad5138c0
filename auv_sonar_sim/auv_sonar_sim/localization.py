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

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum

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
_EYE2 = np.eye(2)
_EYE2.setflags(write=False)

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


class _TrackFilter:
    def __init__(self, tid: int, z: FloatArray, rz: FloatArray) -> None:
        self.id, self.x, self.p, self.n = tid, z.copy(), rz.copy(), 1
        self.xy = (float(self.x[0]), float(self.x[1]))  # the gate's view of x
        self._estimate: MineEstimate | None = None

    def update(self, z: FloatArray, rz: FloatArray) -> None:
        gain = self.p @ _inv(self.p + rz)
        self.x = self.x + gain @ (z - self.x)
        p = (_EYE2 - gain) @ self.p
        self.p = 0.5 * (p + p.T)
        self.n += 1
        self.xy = (float(self.x[0]), float(self.x[1]))
        self._estimate = None

    def estimate(self) -> MineEstimate:
        if self._estimate is None:  # unchanged since the last call: the same (frozen) value
            cov = self.p.copy()
            cov.setflags(write=False)
            self._estimate = MineEstimate(self.id, self.xy[0], self.xy[1], cov, self.n)
        return self._estimate


class MineLocalizer:
    """Multi-mine localizer (module docstring)."""

    def __init__(self, params: LocalizationParams | None = None) -> None:
        self.params = params if params is not None else LocalizationParams()
        self._tracks: list[_TrackFilter] = []
        p = self.params
        self._r_polar = np.diag([p.range_noise_std_m ** 2, p.bearing_noise_std_rad ** 2])
        self._r_floor = p.position_noise_floor_m ** 2 * np.eye(2)
        self._r_floor.setflags(write=False)
        # a noise-free sonar: J 0 J^T + floor is the floor itself, bit for bit (every term is
        # a signed zero, and a signed zero plus the floor's entries gives them unchanged)
        self._noise_free = not self._r_polar.any()

    def _measure(self, d: Detection, x: float, y: float, psi: float
                 ) -> tuple[FloatArray, FloatArray]:
        a, r = psi + d.bearing_rad, d.range_m
        c, s = math.cos(a), math.sin(a)
        if self._noise_free and abs(r) < 1e300:  # (no overflow to inf in the Jacobian)
            return np.array([x + r * c, y + r * s]), self._r_floor
        jac = np.array([[c, -r * s], [s, r * c]])
        rz = jac @ self._r_polar @ jac.T
        return np.array([x + r * c, y + r * s]), rz + self._r_floor

    def update(self, detections: Sequence[Detection], x_m: float, y_m: float,
               psi_rad: float) -> list[MineEstimate]:
        """Fuse one scan taken at vehicle pose (x, y, psi) in ``map_ned``; returns estimates."""
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(psi_rad)):
            raise SonarSimError('MineLocalizer.update: pose must be finite')
        meas = [self._measure(d, x_m, y_m, psi_rad) for d in detections
                if math.isfinite(d.range_m) and math.isfinite(d.bearing_rad)]
        p, pairs = self.params, []
        track_xy = [tr.xy for tr in self._tracks]
        for j, (z, rz) in enumerate(meas):
            z0, z1 = float(z[0]), float(z[1])
            for i, (tx, ty) in enumerate(track_xy):
                dist = math.hypot(z0 - tx, z1 - ty)
                if dist > p.gate_m:
                    continue
                tr = self._tracks[i]
                if p.gate_mode is GateMode.MAHALANOBIS:
                    nu = z - tr.x
                    if float(nu @ np.linalg.solve(tr.p + rz, nu)) > p.gate_chi2:
                        continue
                pairs.append((dist, i, j))
        used_t: set[int] = set()
        used_m: set[int] = set()
        for _, i, j in sorted(pairs):
            if i in used_t or j in used_m:
                continue
            used_t.add(i)
            used_m.add(j)
            self._tracks[i].update(*meas[j])
        for j, (z, rz) in enumerate(meas):
            if j not in used_m:
                self._tracks.append(_TrackFilter(len(self._tracks), z, rz))
        return self.estimates

    @property
    def estimates(self) -> list[MineEstimate]:
        """Tracks with at least ``min_detections_to_report`` contacts, in creation order."""
        n = self.params.min_detections_to_report
        return [t.estimate() for t in self._tracks if t.n >= n]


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
