"""Checks of the autopilot node's input messages (message types, no rclpy, no node state).

Each check returns a list of problems ``(field, what is wrong)``; the field is the message
field path prefixed by ``odometry.`` or ``reference.`` (an empty list: the input is usable).
Both: ``header.stamp.nanosec`` must be < 1e9 (a normalized stamp). Odometry: every problem of
:func:`auv_dynamics.ros_input.odometry_problems` (``header.frame_id`` must be ``map_ned``, the
pose and twist fields read by :func:`auv_dynamics.ros_common.state_from_odometry` finite, and
the orientation a unit quaternion, |norm - 1| <= 1e-3, the same tolerance). Reference:
``header.frame_id`` ``map_ned`` and the nine fields the law reads (Yd, Yd_dot, Yd_ddot)
finite; the other fields (curvature, mode, ...) are informative and not checked.
"""
from __future__ import annotations

import math
from functools import reduce

import numpy as np
from auv_msgs.msg import GuidanceReference
from nav_msgs.msg import Odometry
from numpy.typing import NDArray

from auv_dynamics.ros_common import FRAME_MAP
from auv_dynamics.ros_input import ODOMETRY_FIELDS, Problem
from auv_dynamics.ros_input import odometry_problems as _odometry_problems

__all__ = ['Problem', 'ODOMETRY_FIELDS', 'REFERENCE_FIELDS', 'odometry_problems',
           'reference_problems', 'reference_arrays']

FloatArray = NDArray[np.float64]

#: Yd = [psi, x, y], then its first and second time derivatives (map_ned, SI).
REFERENCE_FIELDS = ('heading_rad', 'x_m', 'y_m', 'heading_rate_rad_s', 'x_rate_m_s',
                    'y_rate_m_s', 'heading_accel_rad_s2', 'x_accel_m_s2', 'y_accel_m_s2')


def _value(msg: object, path: str) -> float:
    return float(reduce(getattr, path.split('.'), msg))


def _stamp(kind: str, msg: Odometry | GuidanceReference) -> list[Problem]:
    if msg.header.stamp.nanosec < 1_000_000_000:
        return []
    return [(f'{kind}.header.stamp.nanosec', (f'{msg.header.stamp.nanosec}, '
             'expected < 1e9 (a normalized builtin_interfaces/Time)'))]


def _common(kind: str, msg: GuidanceReference, fields: tuple[str, ...]) -> list[Problem]:
    out = _stamp(kind, msg)
    if msg.header.frame_id != FRAME_MAP:
        out.append((f'{kind}.header.frame_id',
                    f"'{msg.header.frame_id}', expected '{FRAME_MAP}'"))
    for path in fields:
        value = _value(msg, path)
        if not math.isfinite(value):
            out.append((f'{kind}.{path}', f'not finite ({value})'))
    return out


def odometry_problems(msg: Odometry) -> list[Problem]:
    """Why ``msg`` cannot be used as the vehicle state (empty: it can)."""
    return _stamp('odometry', msg) + [(f'odometry.{field}', detail)
                                      for field, detail in _odometry_problems(msg)]


def reference_problems(msg: GuidanceReference) -> list[Problem]:
    """Why ``msg`` cannot be used as the reference (empty: it can)."""
    return _common('reference', msg, REFERENCE_FIELDS)


def reference_arrays(msg: GuidanceReference) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(Yd, Yd_dot, Yd_ddot) of a reference message; raises ValueError naming a bad field."""
    bad = [f for f, _ in reference_problems(msg) if not f.endswith('frame_id')]
    if bad:
        raise ValueError(f'{", ".join(bad)} not finite')
    a = np.array([_value(msg, n) for n in REFERENCE_FIELDS])
    return a[0:3], a[3:6], a[6:9]
