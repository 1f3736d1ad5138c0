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
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from auv_dynamics.param_schema import meta, validate_fields
from auv_dynamics.units import ft
from auv_sonar_sim.errors import SonarSimError
from auv_sonar_sim.minefield import Minefield

__all__ = ['SonarParams', 'Detection', 'Sonar']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SonarParams:
    """Sonar model parameters, SI (thesis: 50 ft range, omnidirectional, closing only)."""

    range_max_m: float = field(default=ft(50.0), metadata=meta(
        'sensor range R_sensor (thesis 50 ft)', 'm', gt=0.0))
    fov_rad: float = field(default=2.0 * math.pi, metadata=meta(
        'field of view, centred on the bow', 'rad', gt=0.0, le=2.0 * math.pi))
    closing_only: bool = field(default=True, metadata=meta(
        'report a mine only while its range decreases (SENSOR_M.M)'))
    range_noise_std_m: float = field(default=0.0, metadata=meta(
        'Gaussian range noise std', 'm', ge=0.0))
    bearing_noise_std_rad: float = field(default=0.0, metadata=meta(
        'Gaussian bearing noise std', 'rad', ge=0.0))
    detection_probability: float = field(default=1.0, metadata=meta(
        'probability of detecting a mine in view per scan', ge=0.0, le=1.0))
    false_alarm_rate_per_scan: float = field(default=0.0, metadata=meta(
        'Poisson mean of clutter contacts per scan', ge=0.0))
    seed: int = field(default=0, metadata=meta('seed of the numpy random generator', ge=0))

    def __post_init__(self) -> None:
        validate_fields(self, SonarSimError)


@dataclass(frozen=True)
class Detection:
    """One contact: range (m) and bearing (rad, rel. heading, + starboard), base_link_frd."""

    range_m: float
    bearing_rad: float


_TWO_PI = 2.0 * math.pi


class Sonar:
    """Sonar over a ground-truth ``Minefield`` (module docstring)."""

    def __init__(self, minefield: Minefield, params: SonarParams | None = None) -> None:
        self.minefield = minefield
        self.params = params if params is not None else SonarParams()
        self._rng = np.random.default_rng(self.params.seed)
        self._prev = [math.inf] * len(minefield)
        self._first = True

    def scan(self, x_m: float, y_m: float, psi_rad: float) -> list[Detection]:
        """Contacts from the vehicle at (x, y) with heading psi (``map_ned``)."""
        if not (math.isfinite(x_m) and math.isfinite(y_m) and math.isfinite(psi_rad)):
            raise SonarSimError(f'Sonar.scan: pose must be finite, got ({x_m}, {y_m}, '
                                f'{psi_rad})')
        p = self.params
        pos = self.minefield.positions_m
        dx, dy = pos[:, 0] - x_m, pos[:, 1] - y_m
        # np.hypot and np.arctan2 (numpy's, whose last bits differ from math's); the rest per
        # mine in float math (the same floats as numpy's elementwise operations)
        r = np.hypot(dx, dy).tolist()
        angle = np.arctan2(dy, dx).tolist()
        u = self._rng.random(len(r)).tolist()  # one draw per mine and scan, detected or not
        half_fov, closing = 0.5 * p.fov_rad, p.closing_only and not self._first
        rr: list[float] = []
        bb: list[float] = []
        for i, ri in enumerate(r):  # in view, (closing,) drawn: seen, in mine order
            if ri <= p.range_max_m and (not p.closing_only or (closing and ri < self._prev[i])) \
                    and u[i] < p.detection_probability:
                bi = (angle[i] - psi_rad + math.pi) % _TWO_PI - math.pi
                if abs(bi) <= half_fov:
                    rr.append(ri)
                    bb.append(bi)
        self._prev, self._first = r, False
        if rr:  # (no contact: no normal draw; a draw of none leaves the stream as it is)
            rr = [v + p.range_noise_std_m * z for v, z in
                  zip(rr, self._rng.standard_normal(len(rr)).tolist(), strict=True)]
            bb = [v + p.bearing_noise_std_rad * z for v, z in
                  zip(bb, self._rng.standard_normal(len(bb)).tolist(), strict=True)]
        n_fa = int(self._rng.poisson(p.false_alarm_rate_per_scan)) \
            if p.false_alarm_rate_per_scan > 0.0 else 0
        if n_fa:  # (no false alarm draws nothing from the stream)
            rr += (p.range_max_m * np.sqrt(self._rng.random(n_fa))).tolist()
            bb += ((self._rng.random(n_fa) - 0.5) * p.fov_rad).tolist()
        rr = [v if v > 0.0 else 0.0 for v in rr]  # (never -0.0: r >= +0)
        bb = [(v + math.pi) % _TWO_PI - math.pi for v in bb]
        order = sorted(range(len(bb)), key=bb.__getitem__)  # stable, as argsort's
        return [Detection(rr[i], bb[i]) for i in order]
