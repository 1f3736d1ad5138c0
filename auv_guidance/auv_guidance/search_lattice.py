"""The lattice of the route search: resolution and limits (``SearchSpec``) and the arc or
clothoid primitives precomputed per heading bin and curvature level (``route_search``'s tables).

Frame ``map_ned`` (x north, y east, heading clockwise from north), SI.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from auv_guidance.errors import GuidanceError

__all__ = ['SearchSpec', 'clothoid_resolution', 'expansion_tables', 'primitives']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SearchSpec:
    """Resolution and limits of one search (SI, ``map_ned``).

    Attributes:
        kappa_max_per_m: largest |curvature| of a primitive.
        heading_bins: number of discrete headings (72: 5 deg).
        turn_bins: heading bins turned by one full-curvature primitive; sets the primitive
            length ``step_m = turn_bins * 2 pi / heading_bins / kappa_max``.
        curvature_fractions: primitive curvatures as fractions of kappa_max that turn an
            integral number of bins (fraction * turn_bins must be an integer).
        clothoid: False: arcs of constant curvature (any fraction after any other: curvature
            jumps, the feasibility check's |kappa|-only model). True: the node keeps its
            curvature level and a primitive ramps it linearly to the same or an adjacent
            level (a clothoid: continuous curvature, |dkappa/ds| = level step / step_m), so
            a dkappa/ds-limited generator can follow the route closely; the state is then
            (x, y, heading, curvature level).
        cell_m: x, y cell size of the closed set.
        samples: collision samples per primitive.
        heuristic_weight: weighted A* factor on the distance-to-goal heuristic (>= 1).
        switch_cost: extra cost per metre of primitive per unit change of the curvature
            fraction (prefers smooth routes that a dkappa/ds-limited path can follow).
        turn_cost: extra cost per metre per unit |curvature fraction| (prefers straight).
        max_expansions: search budget (deterministic bound).
        soft_clearance_m: > 0: a primitive whose samples come closer than this to a mine
            costs ``clearance_cost`` per metre per unit of the mean shortfall (as a fraction
            of it): prefers routes with room to turn (wide gaps), 0: off.
        clearance_cost: weight of that cost.
    """

    kappa_max_per_m: float
    heading_bins: int = 72
    turn_bins: int = 4
    curvature_fractions: tuple[float, ...] = (-1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0)
    clothoid: bool = False
    cell_m: float = 1.0
    samples: int = 3
    heuristic_weight: float = 1.5
    switch_cost: float = 0.3
    turn_cost: float = 0.05
    max_expansions: int = 20_000
    soft_clearance_m: float = 0.0
    clearance_cost: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.kappa_max_per_m) and self.kappa_max_per_m > 0.0):
            raise GuidanceError(f'SearchSpec.kappa_max_per_m must be > 0 (1/m), '
                                f'got {self.kappa_max_per_m}')
        if self.heading_bins < 8 or self.turn_bins < 1 or self.samples < 1:
            raise GuidanceError('SearchSpec: heading_bins >= 8, turn_bins >= 1, samples >= 1')
        fr = self.curvature_fractions
        sums = [0.5 * (a + b) for a, b in itertools.pairwise(fr)] if self.clothoid else []
        for f in (*fr, *sums):
            if not (-1.0 <= f <= 1.0 and abs(f * self.turn_bins - round(f * self.turn_bins))
                    < 1e-9):
                raise GuidanceError(f'SearchSpec.curvature_fractions: {f} must be in [-1, 1] '
                                    f'and turn an integral number of bins ({self.turn_bins})')
        if list(fr) != sorted(fr):
            raise GuidanceError('SearchSpec.curvature_fractions must be increasing')
        if not (self.cell_m > 0.0 and self.heuristic_weight >= 1.0 and self.max_expansions >= 1):
            raise GuidanceError('SearchSpec: cell_m > 0, heuristic_weight >= 1, '
                                'max_expansions >= 1')

    def dkds_per_m2(self) -> float:
        """Largest |dkappa/ds| of a clothoid primitive (0 for arcs)."""
        if not self.clothoid:
            return 0.0
        gaps = np.diff(np.array(self.curvature_fractions))
        return float(np.max(gaps, initial=0.0)) * self.kappa_max_per_m / self.step_m

    def transitions(self, level: int) -> tuple[int, ...]:
        """Levels a primitive may end at, from ``level``."""
        n = len(self.curvature_fractions)
        if not self.clothoid:
            return tuple(range(n))
        return tuple(j for j in (level - 1, level, level + 1) if 0 <= j < n)

    @property
    def step_m(self) -> float:
        """Arc length of one primitive (m)."""
        return self.turn_bins * 2.0 * math.pi / self.heading_bins / self.kappa_max_per_m


def clothoid_resolution(kappa_max_per_m: float, dkds_max_per_m2: float) -> tuple[int, int]:
    """(heading_bins, turn_bins) of a clothoid lattice over the levels {-1, -1/2, 0, 1/2, 1}
    kappa_max whose ramps are as steep as ``dkds_max`` allows, no steeper.

    Half a level per primitive of length ``turn 2 pi / (bins kappa_max)`` is
    ``bins kappa_max^2 / (4 pi turn)``: the most bins within the limit (at most 144, at
    least 8, with more turn bins when the limit is that low)."""
    turn = 4
    while True:
        bins = math.floor(4.0 * math.pi * turn * dkds_max_per_m2 / kappa_max_per_m ** 2)
        if bins >= 8 or turn >= 64:
            break
        turn *= 2
    if bins < 8:
        raise GuidanceError(f'dkds_max_per_m2 {dkds_max_per_m2} too small for kappa_max_per_m '
                            f'{kappa_max_per_m}: no clothoid lattice')
    return min(bins, 144), turn


_Prims = tuple[list[list[FloatArray]], list[list[NDArray[np.int64]]],
               list[list[FloatArray]], list[list[FloatArray]]]


@lru_cache(maxsize=8)
def primitives(spec: SearchSpec) -> _Prims:
    """Per heading bin b and start level i, over the transitions of i: sample offsets
    (T, S, 2), end bins (T,), sample headings (T, S), curvature of each sample segment (T, S).
    Clothoids are integrated with 16 substeps per sample (midpoint headings)."""
    nb, s_n, step = spec.heading_bins, spec.samples, spec.step_m
    fr = np.array(spec.curvature_fractions)
    kmax = spec.kappa_max_per_m
    sub = 16
    u = (np.arange(s_n * sub) + 0.5) / (s_n * sub)  # midpoints of the substeps, in [0, 1]
    offs: list[list[FloatArray]] = []
    ends: list[list[NDArray[np.int64]]] = []
    heads: list[list[FloatArray]] = []
    kaps: list[list[FloatArray]] = []
    for b in range(nb):
        th0 = 2.0 * math.pi * b / nb
        offs.append([])
        ends.append([])
        heads.append([])
        kaps.append([])
        for i in range(len(fr)):
            tr = spec.transitions(i)
            o = np.zeros((len(tr), s_n, 2))
            hd = np.zeros((len(tr), s_n))
            kp = np.zeros((len(tr), s_n))
            eb = np.zeros(len(tr), dtype=np.int64)
            for t, j in enumerate(tr):
                k0 = fr[i] * kmax if spec.clothoid else fr[j] * kmax
                k1 = fr[j] * kmax
                th = th0 + step * (k0 * u + 0.5 * (k1 - k0) * u * u)
                ds = step / (s_n * sub)
                cx = np.cumsum(ds * np.cos(th)).reshape(s_n, sub)[:, -1]
                cy = np.cumsum(ds * np.sin(th)).reshape(s_n, sub)[:, -1]
                o[t] = np.column_stack([cx, cy])
                us = np.arange(1, s_n + 1) / s_n
                hd[t] = th0 + step * (k0 * us + 0.5 * (k1 - k0) * us * us)
                kp[t] = k0 + (k1 - k0) * (np.arange(s_n) + 0.5) / s_n
                turn = (0.5 * (fr[i] + fr[j]) if spec.clothoid else fr[j]) * spec.turn_bins
                eb[t] = (b + round(turn)) % nb
            offs[b].append(o)
            ends[b].append(eb)
            heads[b].append(hd)
            kaps[b].append(kp)
    return offs, ends, heads, kaps


@lru_cache(maxsize=8)
def expansion_tables(spec: SearchSpec) -> tuple[list[list[FloatArray]], list[list[FloatArray]],
                                                 list[list[FloatArray]], list[list[list[int]]],
                                                 list[list[float]]]:
    """Per heading bin and level: the primitives' sample offsets in x and in y (T * S,),
    primitive-major; the unit vectors (T, 2) to starboard of each primitive's end heading (a
    holding circle's centre direction; numpy's cos and sin, as the search used); the end bins
    (as ints). Per level and transition: the cost of the primitive without a clearance cost
    (the search's expression, in Python floats: numpy's floats)."""
    off, end_bin, th_s, _ = primitives(spec)
    off_x = [[o[:, :, 0].flatten() for o in per_bin] for per_bin in off]
    off_y = [[o[:, :, 1].flatten() for o in per_bin] for per_bin in off]
    sides = [[np.stack([np.cos(hd[:, -1] + 0.5 * math.pi), np.sin(hd[:, -1] + 0.5 * math.pi)],
                       axis=-1) for hd in per_bin] for per_bin in th_s]
    ends = [[e.tolist() for e in per_bin] for per_bin in end_bin]
    fr, step = list(spec.curvature_fractions), spec.step_m
    cost = [[step * (1.0 + spec.turn_cost * abs(fr[j]) + spec.switch_cost * abs(fr[j] - fr[lv])
                     + 0.0) for j in spec.transitions(lv)] for lv in range(len(fr))]
    return off_x, off_y, sides, ends, cost
