"""Full-knowledge feasibility of a minefield crossing (issue 10 item 3), ``map_ned``, SI.

Question: is there a path from the start pose to the goal disc with |kappa| <= kappa_max that
keeps at least R_avoid from every mine? Checks, in order (docs/planner.md):

1. start inside R_avoid -> ``infeasible`` ('start inside R_avoid'): a proof.
2. goal disc covered: every point of a 0.05 m sample grid of the goal disc is inside some
   mine's R_avoid disc -> ``infeasible`` ('goal disc covered'), at that sample resolution.
3. point-robot disconnection: an over-approximation of the free plane (a cell is marked free
   when its centre is farther than R_avoid - half its diagonal from every mine, so every cell
   holding a free point is marked) is searched 8-connected from the start to the goal disc in a
   box whose border ring is free. No connection -> ``infeasible`` ('point-robot disconnected'):
   a proof for any path, curvature-limited or not.
4. the shared Hybrid A* (``route_search``, the planner's search) with clearance R_avoid:
   found -> ``feasible`` with the route as a certificate (arcs with |kappa| <= kappa_max,
   sampled); open set exhausted -> ``infeasible`` ('search exhausted at resolution ...'): NOT a
   proof, a finer resolution might find a route; budget spent -> ``undetermined`` ('budget').

With ``dkds_max_per_m2`` the question is the stricter one of a *flyable* path (issue 9's
"a route the vehicle can fly"): |kappa| <= kappa_max **and** |dkappa/ds| <= dkds_max from the
start's curvature. Step 4 then searches clothoid primitives (``SearchSpec.clothoid``) whose
curvature ramps between the levels {-1, -1/2, 0, 1/2, 1} kappa_max at most at dkds_max
(``flyable_spec``: the heading resolution is chosen so that half a level per primitive is
within the limit), so a route found is a certificate that respects both limits.

``check_safe_hold`` asks whether staying out of R_avoid was possible at all: can the vehicle,
knowing the field, fly (|kappa|, |dkappa/ds|) from the start to a pose whose tangent circle of
radius 1 / kappa_max keeps R_avoid from every mine (a hold it can keep for ever)? The same
clothoid search, its goal test a clear circle entered at the dkappa/ds limit; 'feasible' with
the route as a certificate, 'infeasible' when the search is exhausted at its resolution (a
violation was then unavoidable, at this resolution), 'undetermined' on the budget.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_guidance.errors import GuidanceError
from auv_guidance.kinematics import PathState
from auv_guidance.route_search import (RouteQuery, SearchResult, SearchSpec,
                                       clothoid_resolution, min_clearance, search_box,
                                       search_route)

__all__ = ['FeasibilityResult', 'check_feasibility', 'check_safe_hold', 'flyable_spec']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FeasibilityResult:
    """Verdict of ``check_feasibility``.

    Attributes:
        verdict: 'feasible' | 'infeasible' | 'undetermined'.
        reason: 'path found', 'start inside R_avoid', 'goal disc covered',
            'point-robot disconnected', 'search exhausted at resolution ...', 'budget'.
        path_xy_m: (K, 2) certificate path when feasible, else None.
        expansions: Hybrid A* nodes expanded (0 when decided before the search).
    """

    verdict: str
    reason: str
    path_xy_m: FloatArray | None
    expansions: int


def _goal_covered(mines: FloatArray, goal: FloatArray, radius: float, avoid: float) -> bool:
    n = max(2, math.ceil(2.0 * radius / 0.05) + 1)
    g = np.linspace(-radius, radius, n)
    xx, yy = np.meshgrid(g, g)
    inside = xx ** 2 + yy ** 2 <= radius ** 2
    pts = np.column_stack([xx[inside] + goal[0], yy[inside] + goal[1]])
    if len(pts) == 0:
        pts = goal.reshape(1, 2)
    return bool(np.all(min_clearance(pts, mines) < avoid))


def _point_connected(mines: FloatArray, start: FloatArray, goal: FloatArray, radius: float,
                     avoid: float, cell: float) -> bool:
    """8-connected flood fill on the over-approximated free cells (module docstring)."""
    x0, x1, y0, y1 = search_box(mines, np.vstack([start, goal]), avoid + 3.0 * cell)
    nx, ny = math.ceil((x1 - x0) / cell), math.ceil((y1 - y0) / cell)
    cx = x0 + (np.arange(nx) + 0.5) * cell
    cy = y0 + (np.arange(ny) + 0.5) * cell
    centres = np.stack(np.meshgrid(cx, cy, indexing='ij'), axis=-1)
    free = min_clearance(centres, mines) > avoid - cell * math.sqrt(0.5)
    dist_goal = np.hypot(centres[..., 0] - goal[0], centres[..., 1] - goal[1])
    at_goal = free & (dist_goal <= radius + cell * math.sqrt(0.5))
    si, sj = int((start[0] - x0) // cell), int((start[1] - y0) // cell)
    seen = np.zeros_like(free)
    seen[si, sj] = free[si, sj]
    while True:  # 8-connected dilation restricted to the free cells, to a fixed point
        grown = seen.copy()
        grown[1:] |= seen[:-1]
        grown[:-1] |= seen[1:]
        g2 = grown.copy()
        g2[:, 1:] |= grown[:, :-1]
        g2[:, :-1] |= grown[:, 1:]
        g2 &= free
        if np.any(g2 & at_goal):
            return True
        if np.array_equal(g2, seen):
            return False
        seen = g2


def flyable_spec(kappa_max_per_m: float, dkds_max_per_m2: float, max_expansions: int
                 ) -> SearchSpec:
    """Clothoid lattice whose ramps keep |dkappa/ds| <= dkds_max (module docstring)."""
    bins, turn = clothoid_resolution(kappa_max_per_m, dkds_max_per_m2)
    return SearchSpec(kappa_max_per_m=kappa_max_per_m, heading_bins=bins, turn_bins=turn,
                      clothoid=True, curvature_fractions=(-1.0, -0.5, 0.0, 0.5, 1.0),
                      cell_m=0.5, max_expansions=max_expansions, switch_cost=0.0,
                      turn_cost=0.0, heuristic_weight=1.5)


def check_feasibility(mines_xy_m: ArrayLike, *, start: PathState, goal_xy_m: ArrayLike,
                      goal_radius_m: float, avoid_range_m: float, kappa_max_per_m: float,
                      max_expansions: int = 200_000, dkds_max_per_m2: float | None = None
                      ) -> FeasibilityResult:
    """Feasibility of the crossing with full knowledge of the field (module docstring).

    Args:
        mines_xy_m: (N, 2) true mine positions, ``map_ned``.
        start: start pose (x, y, heading; its curvature is the clothoid search's start).
        goal_xy_m: goal centre (2,); goal_radius_m: goal disc radius (> 0).
        avoid_range_m: R_avoid; kappa_max_per_m: curvature limit (> 0).
        max_expansions: Hybrid A* budget.
        dkds_max_per_m2: None: |kappa| only; else also |dkappa/ds| <= this (flyable).
    """
    mines = np.asarray(mines_xy_m, dtype=np.float64).reshape(-1, 2)
    goal = np.asarray(goal_xy_m, dtype=np.float64).reshape(2)
    _check_inputs(mines, goal, start, goal_radius_m, avoid_range_m, kappa_max_per_m,
                  dkds_max_per_m2)
    st = np.array([start.x_m, start.y_m])
    if len(mines) and float(min_clearance(st, mines)) < avoid_range_m:
        return FeasibilityResult('infeasible', 'start inside R_avoid', None, 0)
    if len(mines) and _goal_covered(mines, goal, goal_radius_m, avoid_range_m):
        return FeasibilityResult('infeasible', 'goal disc covered', None, 0)
    spec = SearchSpec(kappa_max_per_m=kappa_max_per_m, cell_m=0.5,
                      max_expansions=max_expansions, switch_cost=0.0, turn_cost=0.0,
                      heuristic_weight=1.5) if dkds_max_per_m2 is None else \
        flyable_spec(kappa_max_per_m, dkds_max_per_m2, max_expansions)
    pad = avoid_range_m + 4.0 / kappa_max_per_m
    query = RouteQuery((start.x_m, start.y_m), start.theta_rad, avoid_range_m + 1e-6,
                       goal_xy_m=(float(goal[0]), float(goal[1])), goal_radius_m=goal_radius_m,
                       bounds=search_box(mines, np.vstack([st, goal]), pad),
                       start_kappa_per_m=start.kappa_per_m)
    return _search_verdict(mines, query, spec, st, goal, avoid_range_m)


def _check_inputs(mines: FloatArray, goal: FloatArray, start: PathState, goal_radius_m: float,
                  avoid_range_m: float, kappa_max_per_m: float,
                  dkds_max_per_m2: float | None) -> None:
    """``check_feasibility``'s arguments: finite, and the limits in range."""
    vals = (goal_radius_m, avoid_range_m, kappa_max_per_m, start.x_m, start.y_m, start.theta_rad)
    if not (np.all(np.isfinite(mines)) and np.all(np.isfinite(goal))
            and all(math.isfinite(v) for v in vals)):
        raise GuidanceError('check_feasibility: mines, start, goal and limits must be finite')
    if dkds_max_per_m2 is not None and not (math.isfinite(dkds_max_per_m2)
                                            and dkds_max_per_m2 > 0.0):
        raise GuidanceError(f'check_feasibility: dkds_max_per_m2 must be > 0 (1/m^2), got '
                            f'{dkds_max_per_m2}')
    if not (goal_radius_m > 0.0 and avoid_range_m >= 0.0 and kappa_max_per_m > 0.0):
        raise GuidanceError('check_feasibility: goal_radius_m > 0, avoid_range_m >= 0, '
                            'kappa_max_per_m > 0 required')


def _search_verdict(mines: FloatArray, query: RouteQuery, spec: SearchSpec, st: FloatArray,
                    goal: FloatArray, avoid_range_m: float) -> FeasibilityResult:
    """Step 4 (module docstring) from ``st`` to the disc at ``goal``: a small budget first
    (most feasible fields are found quickly), the point-robot test (step 3) when that fails,
    then the whole budget."""
    goal_radius_m, max_expansions = query.goal_radius_m, spec.max_expansions

    def run(budget: int) -> SearchResult:
        return search_route(mines, query, replace(spec, max_expansions=budget))
    res = run(min(max_expansions, 3000))  # most feasible fields: found quickly
    if not res.found:
        if len(mines) and not _point_connected(mines, st, goal, goal_radius_m, avoid_range_m,
                                               0.25):
            return FeasibilityResult('infeasible', 'point-robot disconnected', None,
                                     res.expansions)
        if not res.exhausted and max_expansions > 3000:
            res = run(max_expansions)
    if res.found:
        return FeasibilityResult('feasible', 'path found', res.points_xy_m, res.expansions)
    if res.exhausted:
        return FeasibilityResult('infeasible', f'search exhausted at resolution cell '
                                 f'{spec.cell_m} m, {spec.heading_bins} headings, '
                                 f'{"clothoids" if spec.clothoid else "arcs"} '
                                 f'{spec.step_m:.2f} m', None, res.expansions)
    return FeasibilityResult('undetermined', 'budget', None, res.expansions)


def check_safe_hold(mines_xy_m: ArrayLike, *, start: PathState, avoid_range_m: float,
                    kappa_max_per_m: float, dkds_max_per_m2: float,
                    max_expansions: int = 100_000) -> FeasibilityResult:
    """Whether a flyable path to a hold clear of R_avoid exists (module docstring).

    A pose of the clothoid search holds when the circle of radius 1 / kappa_max that a path
    turning at the dkappa/ds limit from it would fly (centre one ramp length kappa_max /
    dkds_max / 2 ahead of the tangent circle's, to either side) keeps R_avoid from every mine.
    """
    mines = np.asarray(mines_xy_m, dtype=np.float64).reshape(-1, 2)
    if not (np.all(np.isfinite(mines)) and math.isfinite(start.x_m)
            and math.isfinite(start.y_m) and math.isfinite(start.theta_rad)):
        raise GuidanceError('check_safe_hold: mines and start must be finite')
    st = np.array([start.x_m, start.y_m])
    if len(mines) and float(min_clearance(st, mines)) < avoid_range_m:
        return FeasibilityResult('infeasible', 'start inside R_avoid', None, 0)
    spec = flyable_spec(kappa_max_per_m, dkds_max_per_m2, max_expansions)
    radius, lead = 1.0 / kappa_max_per_m, 0.5 * kappa_max_per_m / dkds_max_per_m2
    nb = spec.heading_bins

    def holds(x: float, y: float, b: int) -> bool:
        th = 2.0 * math.pi * b / nb
        for side in (1.0, -1.0):
            c = np.array([x + lead * math.cos(th) + radius * math.cos(th + side * 0.5 * math.pi),
                          y + lead * math.sin(th) + radius * math.sin(th + side * 0.5 * math.pi)])
            if float(min_clearance(c, mines)) >= avoid_range_m + radius:
                return True
        return False
    pad = avoid_range_m + 4.0 / kappa_max_per_m
    res = search_route(mines, RouteQuery(
        (start.x_m, start.y_m), start.theta_rad, avoid_range_m + 1e-6, goal_test=holds,
        bounds=search_box(mines, st.reshape(1, 2), pad), start_kappa_per_m=start.kappa_per_m),
        spec)
    if res.found:
        return FeasibilityResult('feasible', 'hold reachable', res.points_xy_m, res.expansions)
    if res.exhausted:
        return FeasibilityResult('infeasible', 'no clear hold reachable at resolution', None,
                                 res.expansions)
    return FeasibilityResult('undetermined', 'budget', None, res.expansions)
