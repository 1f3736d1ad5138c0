"""Checks shared by the route tests: distances to mines and the curvature of a polyline."""
from __future__ import annotations

import numpy as np


def min_range(points: np.ndarray, mines: np.ndarray) -> float:
    """Smallest distance from any point (K, 2) to any mine (N, 2)."""
    d = np.hypot(points[:, None, 0] - mines[None, :, 0], points[:, None, 1] - mines[None, :, 1])
    return float(np.min(d))


def circumcircle_curvature(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed curvature of the circle through each three consecutive points (K - 2,) and the
    length of the segment from the middle point to the next (K - 2,)."""
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ca = (np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    return 2.0 * cross / (ab * bc * ca), bc
