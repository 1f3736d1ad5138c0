"""Path-keeping steering function of the curvature path generator (thesis IV-10 .. IV-16).

Frame ``map_ned``: x north, y east, heading theta clockwise from north.

Sign convention of the cross-track distance ``D`` (same as Appendix B AVOID2.M): ``D > 0`` when
the path point lies to the *starboard* (right) of the leg, looking along the leg; ``D < 0`` to
port. With this sign ``dD/ds = sin(theta - theta_leg)``, so ``D' ~ dtheta``, ``D'' = kappa -
kappa_track`` and ``D''' = dkappa/ds``: the steering law IV-13 with IV-15 gives
``(rho + k)^3 D = 0`` (IV-14) and D, dtheta, dkappa -> 0.

Errata fixed: Appendix B's distance formula ``sqrt((m^2 x - m(y-b))^2 + ...)/(m^2+1)`` uses the
slope m (fails for vertical legs) and its left/right test compares ``atan2`` angles (fails across
+-pi); the signed cross product used here is exact for every leg direction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from auv_common.jit import jit
from auv_common.units import wrap_angle
from auv_guidance.errors import GuidanceError

__all__ = ['Leg', 'SteeringMode', 'along_track', 'along_xy', 'cross_xy', 'leg_geometry',
           'saturated_law', 'signed_cross_track', 'steering_dkds', 'steering_dkds_saturated']

_wrap = jit(wrap_angle)  # the same function, for the compiled laws below


class SteeringMode(Enum):
    """Path-keeping law: the thesis' linear IV-13, or its nested-saturation form."""

    LINEAR = 'linear'
    SATURATED = 'saturated'


@dataclass(frozen=True)
class Leg:
    """Straight track leg from (x0, y0) to (x1, y1) in ``map_ned`` (a directed track)."""

    x0_m: float
    y0_m: float
    x1_m: float
    y1_m: float

    def __post_init__(self) -> None:
        values = (self.x0_m, self.y0_m, self.x1_m, self.y1_m)
        if not all(math.isfinite(v) for v in values):
            raise GuidanceError(f'Leg: coordinates must be finite, got {values}')
        length, ux, uy, heading = leg_geometry(*values)
        # derived once (not fields): the length, the unit direction and the heading
        object.__setattr__(self, '_length_m', length)
        object.__setattr__(self, '_unit', (ux, uy))
        object.__setattr__(self, '_heading', heading)

    @property
    def length_m(self) -> float:
        """Leg length."""
        return self._length_m  # type: ignore[attr-defined, no-any-return]

    @property
    def unit(self) -> tuple[float, float]:
        """Unit direction (x, y) of the leg."""
        return self._unit  # type: ignore[attr-defined, no-any-return]

    @property
    def heading_rad(self) -> float:
        """Track orientation theta_im (IV-11), clockwise from north, in [-pi, pi]."""
        return self._heading  # type: ignore[attr-defined, no-any-return]


def leg_geometry(x0_m: float, y0_m: float, x1_m: float, y1_m: float
                 ) -> tuple[float, float, float, float]:
    """(length, unit x, unit y, heading) of the leg from (x0, y0) to (x1, y1).

    Plain Python on purpose (never compiled): ``math.hypot`` of CPython is not libm's.
    """
    length = math.hypot(x1_m - x0_m, y1_m - y0_m)
    if length <= 0.0:
        raise GuidanceError('Leg: start and end must differ (length_m > 0)')
    return (length, (x1_m - x0_m) / length, (y1_m - y0_m) / length,
            math.atan2(y1_m - y0_m, x1_m - x0_m))


@jit
def cross_xy(x_m: float, y_m: float, x0_m: float, y0_m: float, ux: float, uy: float) -> float:
    """``signed_cross_track`` on floats: leg start (x0, y0), unit direction (ux, uy)."""
    return ux * (y_m - y0_m) - uy * (x_m - x0_m)


@jit
def along_xy(x_m: float, y_m: float, x0_m: float, y0_m: float, ux: float, uy: float) -> float:
    """``along_track`` on floats: leg start (x0, y0), unit direction (ux, uy)."""
    return ux * (x_m - x0_m) + uy * (y_m - y0_m)


def signed_cross_track(x_m: float, y_m: float, leg: Leg) -> float:
    """Signed perpendicular distance D from the point to the leg's line (IV-13), ``map_ned``.

    ``D = u x r`` (z of the cross product) with u the unit leg direction and r the vector from
    the leg start to the point; positive to starboard of the leg (see module docstring).
    """
    ux, uy = leg.unit
    return cross_xy(x_m, y_m, leg.x0_m, leg.y0_m, ux, uy)


def along_track(x_m: float, y_m: float, leg: Leg) -> float:
    """Along-track progress of the point's projection from the leg start (m, ``map_ned``)."""
    ux, uy = leg.unit
    return along_xy(x_m, y_m, leg.x0_m, leg.y0_m, ux, uy)


def steering_dkds(*, kappa: float, kappa_track: float, dtheta: float, cross_track: float,
                  k: float) -> float:
    """Path-keeping dkappa/ds = -(3k dkappa + 3k^2 dtheta + k^3 D) (IV-13 with IV-15).

    Args:
        kappa: path curvature (1/m).
        kappa_track: curvature of the directed track kappa_im (1/m), 0 for straight legs.
        dtheta: heading error theta - theta_im (rad); wrapped to [-pi, pi) here (IV-11).
        cross_track: signed cross-track distance D (m), positive to starboard.
        k: maneuver sharpness (1/m); 1/k is the characteristic length (IV-16).

    Returns:
        delKp, the path-keeping dkappa/ds in 1/m^2.
    """
    if not k > 0.0:
        raise GuidanceError(f'steering_dkds: k must be > 0 (1/m), got {k}')
    dk = kappa - kappa_track
    return -(3.0 * k * dk + 3.0 * k * k * wrap_angle(dtheta) + k ** 3 * cross_track)


def steering_dkds_saturated(*, kappa: float, kappa_track: float, dtheta: float,
                            cross_track: float, k: float, approach_angle_max_rad: float,
                            kappa_max: float) -> float:
    """IV-13/IV-15 in cascade form with saturated intermediate commands (large errors).

    IV-13 with IV-15 factors exactly as ``-3k (kappa - kappa_c)``, ``kappa_c = kappa_track -
    k (dtheta - dtheta_c)``, ``dtheta_c = -(k/3) D``. Here ``dtheta_c`` is limited to
    +-approach_angle_max_rad and ``kappa_c - kappa_track`` to +-kappa_max, so far from the
    track the path closes it at a bounded angle and curvature instead of the saturated triple
    integrator winding up (limit cycle / divergence with the linear law under the kappa and
    dkappa/ds clips). Inside the unsaturated region it equals ``steering_dkds`` exactly.
    """
    if not k > 0.0:
        raise GuidanceError(f'steering_dkds_saturated: k must be > 0 (1/m), got {k}')
    if not 0.0 < approach_angle_max_rad <= math.pi:
        raise GuidanceError('steering_dkds_saturated: approach_angle_max_rad must be in '
                            f'(0, pi], got {approach_angle_max_rad}')
    if not kappa_max > 0.0:
        raise GuidanceError(f'steering_dkds_saturated: kappa_max must be > 0, got {kappa_max}')
    return saturated_law(kappa, kappa_track, dtheta, cross_track, k, approach_angle_max_rad,
                         kappa_max)


@jit
def saturated_law(kappa: float, kappa_track: float, dtheta: float, cross_track: float, k: float,
                  amax: float, kappa_max: float) -> float:
    """The body of ``steering_dkds_saturated`` (arguments checked there), positional, on floats
    (compiled in the route rollout, ``planner.rollout``)."""
    dtheta_c = min(max(-k * cross_track / 3.0, -amax), amax)
    kappa_c = min(max(-k * _wrap(dtheta - dtheta_c), -kappa_max), kappa_max)
    return -3.0 * k * (kappa - kappa_track - kappa_c)
