"""Unit conversions between the thesis' US customary units and SI (the one place they live).

The thesis (Cottle 1993, Table III-1) works in feet, slugs, lbf and ft/s. Code, parameters and
messages of this project are SI and radians (REP-103); feet appear only at the edges
(thesis comparisons, figures labelled in feet).
"""
from __future__ import annotations

import math

__all__ = [
    'FT_TO_M', 'M_TO_FT', 'SLUG_TO_KG', 'LBF_TO_N', 'KNOT_TO_MPS', 'G_FT_S2',
    'SLUG_FT2_TO_KG_M2', 'SLUG_FT3_TO_KG_M3', 'ft', 'to_ft', 'deg', 'to_deg', 'knots',
    'wrap_angle', 'seconds_to_ns',
]

FT_TO_M = 0.3048
M_TO_FT = 1.0 / FT_TO_M
SLUG_TO_KG = 14.593902937206364
LBF_TO_N = 4.4482216152605
KNOT_TO_MPS = 1852.0 / 3600.0
G_FT_S2 = 32.2  # the thesis' g (Appendix A), ft/s^2
SLUG_FT2_TO_KG_M2 = SLUG_TO_KG * FT_TO_M**2
SLUG_FT3_TO_KG_M3 = SLUG_TO_KG / FT_TO_M**3


def ft(value_ft: float) -> float:
    """Feet to metres."""
    return value_ft * FT_TO_M


def to_ft(value_m: float) -> float:
    """Metres to feet."""
    return value_m * M_TO_FT


def deg(value_deg: float) -> float:
    """Degrees to radians."""
    return math.radians(value_deg)


def to_deg(value_rad: float) -> float:
    """Radians to degrees."""
    return math.degrees(value_rad)


def knots(value_kn: float) -> float:
    """Knots to metres per second."""
    return value_kn * KNOT_TO_MPS


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi) (the thesis' ``normal``)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def seconds_to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds (rounded: lockstep stamps are exact multiples of dt)."""
    return round(t_s * 1e9)
