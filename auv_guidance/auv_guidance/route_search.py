"""Hybrid A* route search over (x, y, heading) with constant-curvature arc primitives.

One search implementation shared by the planning avoidance mode (``planner``) and the
full-knowledge feasibility check (``feasibility``). Method: Dolgov, Thrun, Montemerlo and
Diebel (2008), "Practical search techniques in path planning for autonomous driving": A* over
a grid of (x, y, heading) cells whose nodes keep their continuous position; a cell is closed
when first expanded. Here the headings are discrete (``heading_bins``) and every primitive is
an arc of length ``step_m`` whose curvature is a fraction of kappa_max chosen so that it ends
exactly on a heading bin, so the primitives are precomputed per heading (a lattice in heading,
continuous in x, y). Frame ``map_ned`` (x north, y east, heading clockwise from north).

Collision: every primitive is sampled ``samples`` times along its length; a sample is free
when its distance to every mine is >= ``clearance_m``. From a start already inside the
clearance (a start inside R_avoid, a mine discovered close) the nodes inside may not come
closer than the start's clearance less ``escape_slack_m``: the way out is the shortest one
that does not close the range further.

The search is bounded by ``max_expansions`` (never by wall time), so it is deterministic.
"""
from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from auv_dynamics.jit import jit
from auv_guidance.errors import GuidanceError

__all__ = ['SearchResult', 'SearchSpec', 'clothoid_resolution', 'min_clearance',
           'path_clearance', 'point_clearance', 'search_box', 'search_route']

FloatArray = NDArray[np.float64]
GoalTest = Callable[[float, float, int], bool]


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


@dataclass(frozen=True)
class SearchResult:
    """Outcome of ``search_route``.

    Attributes:
        found: a node satisfying the goal test was reached.
        exhausted: the open set emptied (no route at this resolution); False on budget.
        expansions: nodes expanded.
        points_xy_m: (K, 2) dense route polyline (start, every sample of every primitive).
        curvatures_per_m: (K - 1,) curvature at the middle of each polyline segment.
        dkds_per_m2: (K - 1,) dkappa/ds of the primitive each segment belongs to (clothoid
            ramps; 0 on arcs).
    """

    found: bool
    exhausted: bool
    expansions: int
    points_xy_m: FloatArray
    curvatures_per_m: FloatArray
    dkds_per_m2: FloatArray


_Prims = tuple[list[list[FloatArray]], list[list[NDArray[np.int64]]],
               list[list[FloatArray]], list[list[FloatArray]]]


@lru_cache(maxsize=8)
def _primitives(spec: SearchSpec) -> _Prims:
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


def min_clearance(points_xy: FloatArray, mines_xy: FloatArray) -> FloatArray:
    """Distance from each point (..., 2) to its nearest mine; +inf without mines."""
    pts = np.asarray(points_xy, dtype=np.float64)
    if len(mines_xy) == 0:
        return np.full(pts.shape[:-1], np.inf)
    m = np.asarray(mines_xy, dtype=np.float64)
    dx, dy = pts[..., None, 0] - m[:, 0], pts[..., None, 1] - m[:, 1]
    out: FloatArray = np.sqrt(np.min(dx * dx + dy * dy, axis=-1))  # (dx^2 + dy^2, in this order)
    return out


@jit
def path_clearance(points_xy: FloatArray, mines_xy: FloatArray) -> float:
    """``min(min_clearance(points_xy, mines_xy))`` of (M >= 1, 2) points and finite (N, 2)
    mines, the same float (the squares summed as there; the root of the least); +inf
    without mines. Compiled in the offline engine."""
    best = math.inf
    for j in range(len(mines_xy)):
        dx = points_xy[:, 0] - mines_xy[j, 0]
        dy = points_xy[:, 1] - mines_xy[j, 1]
        best = min(best, np.min(dx * dx + dy * dy))
    return math.sqrt(best)


@jit
def point_clearance(x_m: float, y_m: float, mines_xy: FloatArray) -> float:
    """``min_clearance`` of the point (x, y) to finite (N, 2) mines, the same float; +inf
    without mines. Compiled in the offline engine."""
    if len(mines_xy) == 0:
        return math.inf
    dx = x_m - mines_xy[:, 0]
    dy = y_m - mines_xy[:, 1]
    return math.sqrt(np.min(dx * dx + dy * dy))


@lru_cache(maxsize=8)
def _expansion_tables(spec: SearchSpec) -> tuple[list[list[FloatArray]], list[list[FloatArray]],
                                                 list[list[FloatArray]], list[list[list[int]]],
                                                 list[list[float]]]:
    """Per heading bin and level: the primitives' sample offsets in x and in y (T * S,),
    primitive-major; the unit vectors (T, 2) to starboard of each primitive's end heading (a
    holding circle's centre direction; numpy's cos and sin, as the search used); the end bins
    (as ints). Per level and transition: the cost of the primitive without a clearance cost
    (the search's expression, in Python floats: numpy's floats)."""
    off, end_bin, th_s, _ = _primitives(spec)
    off_x = [[o[:, :, 0].flatten() for o in per_bin] for per_bin in off]
    off_y = [[o[:, :, 1].flatten() for o in per_bin] for per_bin in off]
    sides = [[np.stack([np.cos(hd[:, -1] + 0.5 * math.pi), np.sin(hd[:, -1] + 0.5 * math.pi)],
                       axis=-1) for hd in per_bin] for per_bin in th_s]
    ends = [[e.tolist() for e in per_bin] for per_bin in end_bin]
    fr, step = list(spec.curvature_fractions), spec.step_m
    cost = [[step * (1.0 + spec.turn_cost * abs(fr[j]) + spec.switch_cost * abs(fr[j] - fr[lv])
                     + 0.0) for j in spec.transitions(lv)] for lv in range(len(fr))]
    return off_x, off_y, sides, ends, cost


@jit
def _clearances(px: FloatArray, py: FloatArray, mines_xy: FloatArray) -> FloatArray:
    """``min_clearance`` of the points (px, py) (P,) to finite (N >= 1, 2) mines, the same
    floats (few array operations when interpreted)."""
    dx = px[:, None] - mines_xy[:, 0][None, :]  # (P, N)
    dy = py[:, None] - mines_xy[:, 1][None, :]
    d2 = dx * dx + dy * dy
    best = d2[:, 0].copy()
    for j in range(1, len(mines_xy)):  # the least over the mines (numba has no min(axis=))
        best = np.minimum(best, d2[:, j])
    out: FloatArray = np.sqrt(best)
    return out


@jit
def _expand(off_x: FloatArray, off_y: FloatArray, s_n: int, x_m: float, y_m: float,
            mines_xy: FloatArray, floor_m: float, sides: FloatArray, hold_radius_m: float,
            hold_clear_m: float, start_holds: bool, x0_m: float, y0_m: float, box: FloatArray
            ) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """One node expansion's geometry: the primitives' end points (T, 2), the clearance of
    each end (T,) and which primitives are valid (T,): every sample >= ``floor_m`` from every
    mine, with ``hold_radius_m`` > 0 a holding circle clear by ``hold_clear_m`` on either side
    of the end (or the end within two radii of the start while the start has none), inside
    ``box`` (xmin, xmax, ymin, ymax; empty: unbounded). ``off_x``, ``off_y``: the primitives'
    sample offsets (T * S,), S samples each; ``sides``: their unit vectors (T, 2) of
    ``_expansion_tables``."""
    t_n = len(off_x) // s_n
    px = off_x + x_m  # (T * S,), primitive-major
    py = off_y + y_m
    ends = np.empty((t_n, 2))
    ends[:, 0] = px[s_n - 1::s_n]
    ends[:, 1] = py[s_n - 1::s_n]
    hold = hold_radius_m > 0.0 and len(mines_xy) > 0
    if hold:  # the samples and the circle centres to either side of each end, at once
        sx, sy = sides[:, 0] * hold_radius_m, sides[:, 1] * hold_radius_m
        px = np.concatenate((px, ends[:, 0] + sx, ends[:, 0] - sx))
        py = np.concatenate((py, ends[:, 1] + sy, ends[:, 1] - sy))
    clr = _clearances(px, py, mines_xy) if len(mines_xy) else np.full(len(px), np.inf)
    n = t_n * s_n
    ok = clr[0:n:s_n] >= floor_m  # every sample of each primitive: sample i of all,
    for i in range(1, s_n):  # for i < S
        ok &= clr[i:n:s_n] >= floor_m
    if hold and ok.any():
        hold_ok = (clr[n:n + t_n] >= hold_clear_m) | (clr[n + t_n:] >= hold_clear_m)
        if not start_holds:
            hold_ok |= np.hypot(ends[:, 0] - x0_m, ends[:, 1] - y0_m) < 2.0 * hold_radius_m
        ok &= hold_ok
    if len(box):
        ok &= ((ends[:, 0] >= box[0]) & (ends[:, 0] <= box[1])
               & (ends[:, 1] >= box[2]) & (ends[:, 1] <= box[3]))
    return ends, clr[s_n - 1:n:s_n].copy(), ok


def search_box(mines: FloatArray, points: FloatArray, pad_m: float
               ) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) holding the mines and points with ``pad_m`` around them."""
    allp = np.vstack([mines.reshape(-1, 2), points.reshape(-1, 2)])
    lo, hi = allp.min(axis=0) - pad_m, allp.max(axis=0) + pad_m
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def search_route(mines_xy_m: FloatArray, *, start_xy_m: tuple[float, float],
                 start_heading_rad: float, clearance_m: float, spec: SearchSpec,
                 goal_xy_m: tuple[float, float] | None = None, goal_radius_m: float = 0.0,
                 goal_test: GoalTest | None = None,
                 bounds: tuple[float, float, float, float] | None = None,
                 escape_slack_m: float = 0.0, start_kappa_per_m: float = 0.0,
                 hold_radius_m: float = 0.0) -> SearchResult:
    """Hybrid A* from the start pose to the goal disc (or the first node ``goal_test`` accepts).

    Args:
        mines_xy_m: (N, 2) mine positions (the discs to keep ``clearance_m`` from).
        start_xy_m: start position; start_heading_rad: its heading (snapped to a bin).
        clearance_m: required distance of every sample to every mine.
        spec: resolution and budget.
        goal_xy_m, goal_radius_m: goal disc; its distance is the heuristic.
        goal_test: optional goal predicate (x, y, heading bin) used instead of the disc; with
            no goal disc the heuristic is 0 (Dijkstra: the nearest such node).
        bounds: (xmin, xmax, ymin, ymax) the route must stay in; None: unbounded.
        escape_slack_m: a start inside the clearance may dip this far below its own
            clearance on the way out (a pose heading at a mine cannot open the range at once).
        start_kappa_per_m: clothoid mode: the start curvature (snapped to the nearest level).
        hold_radius_m: > 0: a node is valid only where a holding circle of this radius,
            tangent to its pose on either side, keeps ``clearance_m`` from every mine (the
            route never leaves a known-clear way to stop; nodes near the start are exempt
            while the start itself has none).
    """
    mines = np.asarray(mines_xy_m, dtype=np.float64).reshape(-1, 2)
    mines = mines[np.all(np.isfinite(mines), axis=1)]
    off, _, _, kap = _primitives(replace(spec, max_expansions=1))  # cache key
    nb, cell, step = spec.heading_bins, spec.cell_m, spec.step_m
    fr = np.array(spec.curvature_fractions)
    lv0 = int(np.argmin(np.abs(fr * spec.kappa_max_per_m - start_kappa_per_m))) \
        if spec.clothoid else int(np.argmin(np.abs(fr)))
    w = spec.heuristic_weight
    gx, gy = goal_xy_m if goal_xy_m is not None else (0.0, 0.0)

    def h(x: float, y: float) -> float:
        if goal_xy_m is None:
            return 0.0
        return w * max(math.hypot(x - gx, y - gy) - goal_radius_m, 0.0)

    def is_goal(x: float, y: float, b: int) -> bool:
        if goal_test is not None:
            return goal_test(x, y, b)
        return math.hypot(x - gx, y - gy) <= goal_radius_m

    x0, y0 = float(start_xy_m[0]), float(start_xy_m[1])
    b0 = round(start_heading_rad / (2.0 * math.pi) * nb) % nb
    c0 = float(min_clearance(np.array([x0, y0]), mines))
    start_holds = True
    if hold_radius_m > 0.0 and len(mines):
        th0 = 2.0 * math.pi * b0 / nb
        side0 = np.array([math.cos(th0 + 0.5 * math.pi), math.sin(th0 + 0.5 * math.pi)])
        cc0 = np.array([[x0, y0]]) + np.stack([side0, -side0]) * hold_radius_m
        start_holds = bool(np.any(min_clearance(cc0, mines) >= clearance_m + hold_radius_m))
    trs = [spec.transitions(lv) for lv in range(len(fr))]
    off_x, off_y, sides, end_bins, costs = _expansion_tables(replace(spec, max_expansions=1))
    s_n = spec.samples
    hold_clear = clearance_m + hold_radius_m
    box = np.array(bounds if bounds is not None else (), dtype=np.float64)
    soft = spec.soft_clearance_m
    soft_cost = soft > 0.0 and spec.clearance_cost > 0.0 and len(mines) > 0
    # node: (x, y, bin, curvature level, transition index (-1 start), parent id, clearance)
    nodes: list[tuple[float, float, int, int, int, int, float]] = [(x0, y0, b0, lv0, -1, -1,
                                                                     c0)]
    g_cost = [0.0]
    best: dict[tuple[int, int, int, int], float] = {}
    closed: set[tuple[int, int, int, int]] = set()
    heap: list[tuple[float, int]] = [(h(x0, y0), 0)]
    expansions = 0
    goal_node = -1
    if is_goal(x0, y0, b0):
        goal_node = 0
    while heap and goal_node < 0 and expansions < spec.max_expansions:
        _, nid = heapq.heappop(heap)
        x, y, b, lv, _, _, c = nodes[nid]
        key = (math.floor(x / cell), math.floor(y / cell), b, lv if spec.clothoid else 0)
        if key in closed:
            continue
        closed.add(key)
        expansions += 1
        tr = trs[lv]
        ends_a, clr_end, ok = _expand(off_x[b][lv], off_y[b][lv], s_n, x, y, mines,
                                      clearance_m if c >= clearance_m else  # inside: never
                                      min(c0, clearance_m) - escape_slack_m,  # below start
                                      sides[b][lv], hold_radius_m, hold_clear, start_holds,
                                      x0, y0, box)
        f_prev = fr[lv]
        short = spec.clearance_cost * np.mean(np.clip(
            1.0 - min_clearance(off[b][lv] + (x, y), mines) / soft, 0.0, None), axis=1) \
            if soft_cost else None
        ends_l, clr_l = ends_a.tolist(), clr_end.tolist()
        bins_l, cost_l, g0 = end_bins[b][lv], costs[lv], g_cost[nid]
        for t, good in enumerate(ok.tolist()):
            if not good:
                continue
            j = tr[t]
            nx, ny = ends_l[t]
            nbin = bins_l[t]
            k2 = (math.floor(nx / cell), math.floor(ny / cell), nbin, j if spec.clothoid else 0)
            if k2 in closed:
                continue
            g = g0 + (cost_l[t] if short is None else step * (
                1.0 + spec.turn_cost * abs(fr[j]) + spec.switch_cost * abs(fr[j] - f_prev)
                + float(short[t])))
            if g >= best.get(k2, math.inf):
                continue
            best[k2] = g
            nodes.append((nx, ny, nbin, j, t, nid, clr_l[t]))
            g_cost.append(g)
            new_id = len(nodes) - 1
            if is_goal(nx, ny, nbin):
                goal_node = new_id
                break
            heapq.heappush(heap, (g + h(nx, ny), new_id))
    if goal_node < 0:
        empty = np.zeros((0, 2))
        return SearchResult(False, not heap, expansions, empty, np.zeros(0), np.zeros(0))
    chain = []
    n = goal_node
    while n >= 0:
        chain.append(n)
        n = nodes[n][5]
    chain.reverse()
    pts_out = [(x0, y0)]
    kaps: list[float] = []
    ramps: list[float] = []
    for a, bnode in itertools.pairwise(chain):
        xa, ya, ba, la, _, _, _ = nodes[a]
        tb = nodes[bnode][4]
        ramp = (fr[nodes[bnode][3]] - fr[la]) * spec.kappa_max_per_m / step \
            if spec.clothoid else 0.0
        for si in range(spec.samples):
            o = off[ba][la][tb, si]
            pts_out.append((xa + float(o[0]), ya + float(o[1])))
            kaps.append(float(kap[ba][la][tb, si]))
            ramps.append(float(ramp))
    return SearchResult(True, False, expansions, np.array(pts_out), np.array(kaps),
                        np.array(ramps))
