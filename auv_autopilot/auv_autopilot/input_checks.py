"""Checks of the autopilot node's input messages (message types, no rclpy, no node state).

Each check returns a list of problems ``(field, what is wrong)``; the field is the message
field path prefixed by ``odometry.`` or ``reference.`` (an empty list: the input is usable).
Both: ``header.stamp.nanosec`` must be < 1e9 (a normalized stamp). Odometry: every problem of
:func:`auv_dynamics.ros_input.odometry_problems` (``header.frame_id`` must be the map frame,
``map_ned`` by default, the pose and twist fields read by
:func:`auv_dynamics.ros_common.state_from_odometry` finite and within their bounds, and the
orientation a unit quaternion, |norm - 1| <= 1e-3, the same tolerance). Reference:
``header.frame_id`` the map frame and the nine fields the law reads (Yd, Yd_dot, Yd_ddot)
finite and within :data:`REFERENCE_BOUNDS`; the other fields (curvature, mode, ...) are
informative and not checked.
"""
from __future__ import annotations

import math
from functools import reduce

import numpy as np
from auv_msgs.msg import GuidanceReference
from nav_msgs.msg import Odometry
from numpy.typing import NDArray

from auv_dynamics.ros_common import FRAME_MAP
from auv_dynamics.ros_input import MAX_POSITION_M, ODOMETRY_FIELDS, Problem
from auv_dynamics.ros_input import odometry_problems as _odometry_problems

__all__ = ['Problem', 'ODOMETRY_FIELDS', 'REFERENCE_FIELDS', 'REFERENCE_BOUNDS',
           'odometry_problems', 'reference_problems', 'reference_arrays']

FloatArray = NDArray[np.float64]

#: Yd = [psi, x, y], then its first and second time derivatives (map_ned, SI).
REFERENCE_FIELDS = ('heading_rad', 'x_m', 'y_m', 'heading_rate_rad_s', 'x_rate_m_s',
                    'y_rate_m_s', 'heading_accel_rad_s2', 'x_accel_m_s2', 'y_accel_m_s2')
#: Magnitude bounds of the reference fields (a finite 1e300 is refused): heading 1e4 rad
#: (an unwrapped path heading of ~1600 turns), positions 1e6 m, rates 100 rad/s and m/s,
#: accelerations 1000 rad/s^2 and m/s^2.
REFERENCE_BOUNDS = dict(zip(REFERENCE_FIELDS, (1e4, MAX_POSITION_M, MAX_POSITION_M, 100.0,
                                               100.0, 100.0, 1000.0, 1000.0, 1000.0),
                            strict=True))


def _value(msg: object, path: str) -> float:
    return float(reduce(getattr, path.split('.'), msg))


def _stamp(kind: str, msg: Odometry | GuidanceReference) -> list[Problem]:
    if msg.header.stamp.nanosec < 1_000_000_000:
        return []
    return [(f'{kind}.header.stamp.nanosec', (f'{msg.header.stamp.nanosec}, '
             'expected < 1e9 (a normalized builtin_interfaces/Time)'))]


def odometry_problems(msg: Odometry, frame_map: str = FRAME_MAP) -> list[Problem]:
    """Why ``msg`` cannot be used as the vehicle state (empty: it can)."""
    return _stamp('odometry', msg) + [(f'odometry.{field}', detail)
                                      for field, detail in _odometry_problems(msg, frame_map)]


def reference_problems(msg: GuidanceReference, frame_map: str = FRAME_MAP) -> list[Problem]:
    """Why ``msg`` cannot be used as the reference (empty: it can)."""
    out = _stamp('reference', msg)
    if msg.header.frame_id != frame_map:
        out.append(('reference.header.frame_id',
                    f"'{msg.header.frame_id}', expected '{frame_map}'"))
    for path in REFERENCE_FIELDS:
        value = _value(msg, path)
        if not math.isfinite(value):
            out.append((f'reference.{path}', f'not finite ({value})'))
        elif abs(value) > REFERENCE_BOUNDS[path]:
            out.append((f'reference.{path}',
                        f'|{value!r}| exceeds the bound {REFERENCE_BOUNDS[path]!r}'))
    return out


def reference_arrays(msg: GuidanceReference) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(Yd, Yd_dot, Yd_ddot) of a reference message; raises ValueError naming a bad field."""
    bad = [f for f, _ in reference_problems(msg, msg.header.frame_id)]
    if bad:
        raise ValueError(f'{", ".join(bad)} not finite')
    a = np.array([_value(msg, n) for n in REFERENCE_FIELDS])
    return a[0:3], a[3:6], a[6:9]
