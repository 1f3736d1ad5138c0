"""Path kinematics of the curvature path generator (thesis IV-1 .. IV-9, IV-17 .. IV-21).

Frame: ``map_ned`` as in the thesis: x north, y east, heading theta clockwise from north.
A path is dead-reckoned in steps of dt with a constant curvature over each step (a circular
arc, IV-5); the reference handed to the autopilot at step i is the pose at i with its first
and second time derivatives (IV-20, IV-21).

Two modes:
- ``KinematicsMode.EXACT`` (default): positions advance along the exact chord of the arc
  (IV-8/IV-9, ``d = ds * sinc(dtheta/2)``, finite at zero turn), rates are the instantaneous
  derivatives at i, accelerations are analytic (x'' = U' cos(theta) - U^2 kappa sin(theta), ...).
- ``KinematicsMode.COTTLE1993``: Appendix B / IV-19 as printed: the step uses ds, not the
  chord; rates use the mid-step angle; x and y accelerations are backward differences of the
  rates (IV-21). (Appendix B's heading-overwrite bug is *not* reproduced: it is a bug.)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from auv_common.jit import jit
from auv_common.param_schema import meta
from auv_common.units import wrap_angle

__all__ = ['KinematicsMode', 'PathState', 'Reference', 'advance', 'advance_floats', 'reference']

_wrap = jit(wrap_angle)  # the same function, for the compiled step below

FloatArray = NDArray[np.float64]


class KinematicsMode(Enum):
    """How the path is integrated and differentiated (see module docstring)."""

    EXACT = 'exact'
    COTTLE1993 = 'cottle1993'


@dataclass(frozen=True)
class PathState:
    """Pose of the generated path in ``map_ned`` (x north, y east, theta cw from north)."""

    x_m: float = field(metadata=meta('path start x (north)', 'm'))
    y_m: float = field(metadata=meta('path start y (east)', 'm'))
    theta_rad: float = field(metadata=meta(
        'path start heading, clockwise from north', 'rad', name='heading_rad'))
    kappa_per_m: float = field(default=0.0, metadata=meta('path start curvature', '1/m'))
    s_m: float = 0.0
    t_s: float = 0.0

    @classmethod
    def of(cls, x_m: float, y_m: float, theta_rad: float, kappa_per_m: float, s_m: float,
           t_s: float) -> PathState:
        """The object the constructor makes (all fields, positional), without its per-field
        ``object.__setattr__`` of a frozen dataclass (the per-step call)."""
        out = object.__new__(cls)
        d = out.__dict__
        d['x_m'] = x_m
        d['y_m'] = y_m
        d['theta_rad'] = theta_rad
        d['kappa_per_m'] = kappa_per_m
        d['s_m'] = s_m
        d['t_s'] = t_s
        return out


@dataclass(frozen=True)
class Reference:
    """Desired outputs Yd = [psi, x, y] (III-22) with rates and accelerations, ``map_ned``."""

    t_s: float
    heading_rad: float
    x_m: float
    y_m: float
    heading_rate_rad_s: float
    x_rate_m_s: float
    y_rate_m_s: float
    heading_accel_rad_s2: float
    x_accel_m_s2: float
    y_accel_m_s2: float
    speed_m_s: float
    curvature_per_m: float
    dkds_per_m2: float
    arc_length_m: float
    dkds_path_per_m2: float = 0.0
    dkds_avoid_per_m2: float = 0.0

    @classmethod
    def of(cls, t_s: float, heading_rad: float, x_m: float, y_m: float,
           heading_rate_rad_s: float, x_rate_m_s: float, y_rate_m_s: float,
           heading_accel_rad_s2: float, x_accel_m_s2: float, y_accel_m_s2: float,
           speed_m_s: float, curvature_per_m: float, dkds_per_m2: float, arc_length_m: float,
           dkds_path_per_m2: float, dkds_avoid_per_m2: float) -> Reference:
        """The object the constructor makes (all fields, positional), without its per-field
        ``object.__setattr__`` of a frozen dataclass (the per-step call)."""
        out = object.__new__(cls)
        d = out.__dict__
        d['t_s'] = t_s
        d['heading_rad'] = heading_rad
        d['x_m'] = x_m
        d['y_m'] = y_m
        d['heading_rate_rad_s'] = heading_rate_rad_s
        d['x_rate_m_s'] = x_rate_m_s
        d['y_rate_m_s'] = y_rate_m_s
        d['heading_accel_rad_s2'] = heading_accel_rad_s2
        d['x_accel_m_s2'] = x_accel_m_s2
        d['y_accel_m_s2'] = y_accel_m_s2
        d['speed_m_s'] = speed_m_s
        d['curvature_per_m'] = curvature_per_m
        d['dkds_per_m2'] = dkds_per_m2
        d['arc_length_m'] = arc_length_m
        d['dkds_path_per_m2'] = dkds_path_per_m2
        d['dkds_avoid_per_m2'] = dkds_avoid_per_m2
        return out

    def yd(self) -> FloatArray:
        """Yd = [psi_d, x_d, y_d]."""
        return np.array([self.heading_rad, self.x_m, self.y_m])

    def yd_dot(self) -> FloatArray:
        """First time derivative of Yd."""
        return np.array([self.heading_rate_rad_s, self.x_rate_m_s, self.y_rate_m_s])

    def yd_ddot(self) -> FloatArray:
        """Second time derivative of Yd."""
        return np.array([self.heading_accel_rad_s2, self.x_accel_m_s2, self.y_accel_m_s2])


@jit
def _sinc_half(dtheta: float) -> float:
    """sin(dtheta/2) / (dtheta/2), finite at zero (the thesis' 0/0 at K=0)."""
    h = 0.5 * dtheta
    return 1.0 - h * h / 6.0 if abs(h) < 1e-6 else math.sin(h) / h


def advance(state: PathState, *, speed_m_s: float, dkds_per_m2: float, dt_s: float,
            mode: KinematicsMode = KinematicsMode.EXACT) -> PathState:
    """Advance the path one step (IV-17 .. IV-19); curvature changes at the step's end."""
    return PathState.of(*advance_floats(state.x_m, state.y_m, state.theta_rad, state.kappa_per_m,
                                        state.s_m, state.t_s, speed_m_s, dkds_per_m2, dt_s,
                                        mode is KinematicsMode.EXACT))


@jit
def advance_floats(x_m: float, y_m: float, theta_rad: float, kappa_per_m: float, s_m: float,
                   t_s: float, speed_m_s: float, dkds_per_m2: float, dt_s: float, exact: bool
                   ) -> tuple[float, float, float, float, float, float]:
    """``advance`` on the state's floats (x, y, theta, kappa, s, t), positional (compiled in
    the route rollout, ``planner.rollout``); ``exact``: ``KinematicsMode.EXACT``."""
    ds = speed_m_s * dt_s
    dtheta = kappa_per_m * ds
    chord = ds * _sinc_half(dtheta) if exact else ds
    mid = theta_rad + 0.5 * dtheta
    return (x_m + chord * math.cos(mid), y_m + chord * math.sin(mid),
            _wrap(theta_rad + dtheta), kappa_per_m + dkds_per_m2 * ds, s_m + ds, t_s + dt_s)


def reference(state: PathState, *, speed_m_s: float, speed_rate_m_s2: float,
              dkds_per_m2: float, dt_s: float,
              mode: KinematicsMode = KinematicsMode.EXACT,
              previous: Reference | None = None, dkds_path_per_m2: float = 0.0,
              dkds_avoid_per_m2: float = 0.0) -> Reference:
    """Reference at the current path state (IV-20, IV-21).

    ``previous`` is the reference of the step before; only COTTLE1993 uses it (backward
    differences), and its first step has zero x/y acceleration. ``dkds_path_per_m2`` and
    ``dkds_avoid_per_m2`` are carried as they are (the path-keeping and avoidance parts
    of dk/ds, IV-22).
    """
    u, k, th = speed_m_s, state.kappa_per_m, state.theta_rad
    heading_rate = u * k
    heading_accel = u * u * dkds_per_m2 + speed_rate_m_s2 * k
    if mode is KinematicsMode.EXACT:
        c, s = math.cos(th), math.sin(th)
        x_rate, y_rate = u * c, u * s
        x_accel = speed_rate_m_s2 * c - u * heading_rate * s
        y_accel = speed_rate_m_s2 * s + u * heading_rate * c
    else:
        mid = th + 0.5 * heading_rate * dt_s
        x_rate, y_rate = u * math.cos(mid), u * math.sin(mid)
        if previous is None:
            x_accel = y_accel = 0.0
        else:
            x_accel = (x_rate - previous.x_rate_m_s) / dt_s
            y_accel = (y_rate - previous.y_rate_m_s) / dt_s
    return Reference.of(
        state.t_s, th, state.x_m, state.y_m, heading_rate, x_rate, y_rate, heading_accel,
        x_accel, y_accel, u, k, dkds_per_m2, state.s_m, dkds_path_per_m2, dkds_avoid_per_m2)

