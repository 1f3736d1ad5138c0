"""Frame ids of the contract and heading <-> quaternion for the horizontal plane.

Poses are in :data:`FRAME_MAP` (``map_ned``: x north, y east, z down; yaw about z-down),
body quantities in :data:`FRAME_BODY` (``base_link_frd``: x forward, y starboard, z down).

Odometry carries the heading as a quaternion. The offline simulator passes every heading
through :func:`heading_through_quaternion` exactly as a node receives it, so that an offline
run and a lockstep graph run see bit-identical inputs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ['FRAME_MAP', 'FRAME_BODY', 'Frames', 'heading_to_quaternion',
           'quaternion_to_heading', 'heading_through_quaternion']

#: World frame id of poses (x north, y east, z down).
FRAME_MAP = 'map_ned'
#: Body frame id (x forward, y starboard, z down).
FRAME_BODY = 'base_link_frd'


@dataclass(frozen=True)
class Frames:
    """Frame ids a node checks and writes (parameters ``frame.map``, ``frame.base_link``)."""

    map: str = FRAME_MAP
    base_link: str = FRAME_BODY


def heading_to_quaternion(psi_rad: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``psi_rad`` about z (down): clockwise from north."""
    half = 0.5 * psi_rad
    return 0.0, 0.0, math.sin(half), math.cos(half)


def quaternion_to_heading(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad, in [-pi, pi]) of a quaternion; roll and pitch are ignored."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def heading_through_quaternion(psi_rad: float) -> float:
    """The heading a node reads back from odometry carrying ``psi_rad``."""
    return quaternion_to_heading(*heading_to_quaternion(psi_rad))
