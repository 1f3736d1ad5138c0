"""Simulated forward-looking mine sonar (thesis SENSOR_M.M as a sensor), ``base_link_frd``.

What a real sonar driver reports: range and bearing of each contact relative to the vehicle,
never a mine identity. Bearing is relative to the vehicle heading psi, positive clockwise
(starboard), wrapped to [-pi, pi): ``b = atan2(dy, dx) - psi`` with dx north, dy east
(``map_ned``), i.e. the contact is at ``(R cos b, R sin b)`` in ``base_link_frd``.

Per scan and true mine: detected when its range is <= ``range_max_m``, |b| <= fov/2, (with
``closing_only``, as SENSOR_M.M) its range is smaller than at the previous scan — so the first
scan detects nothing —, and a uniform draw is below ``detection_probability``. Range and bearing
get independent Gaussian noise (range clipped to >= 0). ``false_alarm_rate_per_scan`` is the
Poisson mean of clutter contacts per scan, uniform in area over the field of view. The
contacts are sorted by bearing. All randomness comes from one ``numpy.random.Generator(seed)``:
the same calls give the same detections.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from auv_dynamics.units import ft
from auv_sonar_sim.errors import SonarSimError
from auv_sonar_sim.minefield import Minefield

__all__ = ['SonarParams', 'Detection', 'Sonar']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SonarParams:
    """Sonar model parameters, SI (thesis: 50 ft range, omnidirectional, closing only)."""

    range_max_m: float = ft(50.0)
    fov_rad: float = 2.0 * math.pi
    closing_only: bool = True
    range_noise_std_m: float = 0.0
    bearing_noise_std_rad: float = 0.0
    detection_probability: float = 1.0
    false_alarm_rate_per_scan: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.range_max_m) and self.range_max_m > 0.0):
            raise SonarSimError(f'SonarParams.range_max_m must be > 0 (m), '
                                f'got {self.range_max_m}')
        if not 0.0 < self.fov_rad <= 2.0 * math.pi:
            raise SonarSimError(f'SonarParams.fov_rad must be in (0, 2 pi], got {self.fov_rad}')
        for name in ('range_noise_std_m', 'bearing_noise_std_rad', 'false_alarm_rate_per_scan'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise SonarSimError(f'SonarParams.{name} must be finite and >= 0, got {v}')
        if not 0.0 <= self.detection_probability <= 1.0:
            raise SonarSimError('SonarParams.detection_probability must be in [0, 1], '
                                f'got {self.detection_probability}')
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SonarSimError(f'SonarParams.seed must be an integer >= 0, got {self.seed}')


@dataclass(frozen=True)
class Detection:
    """One contact: range (m) and bearing (rad, rel. heading, + starboard), base_link_frd."""

    range_m: float
    bearing_rad: float


def _wrap(a: FloatArray) -> FloatArray:
    return np.mod(a + math.pi, 2.0 * math.pi) - math.pi


class Sonar:
    """Sonar over a ground-truth ``Minefield`` (module docstring)."""

    def __init__(self, minefield: Minefield, params: SonarParams | None = None) -> None:
        self.minefield = minefield
        self.params = params if params is not None else SonarParams()
        self._rng = np.random.default_rng(self.params.seed)
        self._prev = np.full(len(minefield), np.inf)
        self._first = True

    def scan(self, x_m: float, y_m: float, psi_rad: float) -> list[Detection]:
        """Contacts from the vehicle at (x, y) with heading psi (``map_ned``)."""
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(psi_rad)):
            raise SonarSimError(f'Sonar.scan: pose must be finite, got ({x_m}, {y_m}, '
                                f'{psi_rad})')
        p = self.params
        pos = self.minefield.positions_m
        dx, dy = pos[:, 0] - x_m, pos[:, 1] - y_m
        r = np.hypot(dx, dy)
        b = _wrap(np.arctan2(dy, dx) - psi_rad)
        seen = (r <= p.range_max_m) & (np.abs(b) <= 0.5 * p.fov_rad)
        if p.closing_only:
            seen &= (r < self._prev) & (not self._first)
        self._prev, self._first = r, False
        u = self._rng.random(r.size)  # one draw per mine and scan, detected or not
        seen &= u < p.detection_probability
        n = int(np.count_nonzero(seen))
        rr = r[seen] + p.range_noise_std_m * self._rng.standard_normal(n)
        bb = b[seen] + p.bearing_noise_std_rad * self._rng.standard_normal(n)
        n_fa = int(self._rng.poisson(p.false_alarm_rate_per_scan)) \
            if p.false_alarm_rate_per_scan > 0.0 else 0
        if n_fa:  # (no false alarm draws nothing from the stream)
            fr = p.range_max_m * np.sqrt(self._rng.random(n_fa))
            fb = (self._rng.random(n_fa) - 0.5) * p.fov_rad
            rr, bb = np.concatenate([rr, fr]), np.concatenate([bb, fb])
        rr = np.maximum(rr, 0.0)
        bb = _wrap(bb)
        order = np.argsort(bb, kind='stable')
        return [Detection(float(rr[i]), float(bb[i])) for i in order]
