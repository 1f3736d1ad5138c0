"""Flyable routes: the clothoid lattice at the generator's dkappa/ds limit, the route follower,
the flyable and safe-hold verdicts of the feasibility check (docs/planner.md).

Issue-9 setting: Appendix B limits (|kappa| <= 0.05 1/ft, |dkappa/ds| <= 0.005 1/ft^2),
R_avoid 20 ft, 2 ft/s.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from auv_common.units import ft
from auv_guidance.feasibility import check_feasibility, check_safe_hold
from auv_guidance.kinematics import KinematicsMode, PathState
from auv_guidance.planner import FollowLimits, Route, RoutePurpose, rollout
from auv_guidance.route_search import RouteQuery, SearchSpec, clothoid_resolution, search_route
from test.support.route_checks import circumcircle_curvature, min_range

R_AVOID = ft(20.0)
KMAX = 0.05 / ft(1.0)
DKDS = 0.005 / ft(1.0) ** 2
ORIGIN = PathState(0.0, 0.0, 0.0)


def _spec(bins: int, turn: int) -> SearchSpec:
    return SearchSpec(kappa_max_per_m=KMAX, heading_bins=bins, turn_bins=turn, clothoid=True,
                      curvature_fractions=(-1.0, -0.5, 0.0, 0.5, 1.0))


def test_clothoid_resolution_is_the_steepest_ramp_within_the_limit() -> None:
    bins, turn = clothoid_resolution(KMAX, DKDS)
    assert (bins, turn) == (100, 4)  # 1.53 m primitives, 3.6 deg headings
    assert _spec(bins, turn).dkds_per_m2() <= DKDS
    assert _spec(bins + 4, turn).dkds_per_m2() > DKDS  # one more bin would be too steep


def _polyline_distance(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(np.einsum('pij,ij->pi', points[:, None, :] - a, ab) / np.sum(ab * ab, axis=1),
                0.0, 1.0)
    foot = a + t[..., None] * ab
    return np.min(np.hypot(*(points[:, None, :] - foot).transpose(2, 0, 1)), axis=1)


def test_the_follower_flies_a_clothoid_route_within_centimetres() -> None:
    # a mine 14 m dead ahead: the route swings round it at the lattice's steepest ramps
    mines = np.array([[14.0, 0.0]])
    spec = _spec(*clothoid_resolution(KMAX, DKDS))
    res = search_route(mines, RouteQuery((0.0, 0.0), 0.0, R_AVOID + 0.3, goal_xy_m=(30.0, 0.0),
                                         goal_radius_m=1.0), spec)
    assert res.found
    assert float(np.max(np.abs(res.dkds_per_m2))) <= DKDS
    route = Route(res.points_xy_m, res.curvatures_per_m, RoutePurpose.GOAL,
                  dkds_per_m2=res.dkds_per_m2)
    lim = FollowLimits(k_per_m=0.1 / ft(1.0), kappa_max_per_m=KMAX, dkds_max_per_m2=DKDS,
                       dt_s=0.1, approach_angle_max_rad=math.radians(60.0),
                       kinematics=KinematicsMode.EXACT)
    path = rollout(ORIGIN, route, ft(2.0), ft(2.0), lim, 2000)
    assert float(np.hypot(*(path[-1] - res.points_xy_m[-1]))) < 0.5  # it got to the end
    # the generated path stays within 8 cm of the route (measured 4.8 cm); without the ramps
    # fed forward the steering law lags them (measured 43 cm)
    assert float(np.max(_polyline_distance(path, res.points_xy_m))) < 0.08
    lagging = rollout(ORIGIN, replace(route, dkds_per_m2=None), ft(2.0), ft(2.0), lim, 2000)
    assert float(np.max(_polyline_distance(lagging, res.points_xy_m))) > 0.2


def _verdicts(ahead_m: float) -> tuple[str, str, str]:
    mines = np.array([[ahead_m, 0.0]])
    goal = (2.0 * ahead_m + 10.0, 0.0)
    kw = {'start': ORIGIN, 'goal_xy_m': goal, 'goal_radius_m': ft(10.0),
          'avoid_range_m': R_AVOID, 'kappa_max_per_m': KMAX}
    kappa_only = check_feasibility(mines, **kw).verdict  # type: ignore[arg-type]
    flyable = check_feasibility(mines, **kw, dkds_max_per_m2=DKDS).verdict  # type: ignore[arg-type]
    hold = check_safe_hold(mines, start=ORIGIN, avoid_range_m=R_AVOID, kappa_max_per_m=KMAX,
                           dkds_max_per_m2=DKDS).verdict
    return kappa_only, flyable, hold


def test_a_mine_dead_ahead_is_flyable_only_beyond_the_curvature_ramp() -> None:
    # |kappa| only: a full turn at once clears a mine >= sqrt((2R)^2 - R^2) = 10.56 m ahead;
    # from a straight start the curvature ramps over kappa_max / dkds_max = 3.05 m first
    # (the circle's centre half of that further on): about 12.1 m
    assert _verdicts(10.0) == ('infeasible', 'infeasible', 'infeasible')
    assert _verdicts(11.5) == ('feasible', 'infeasible', 'infeasible')
    assert _verdicts(13.0) == ('feasible', 'feasible', 'feasible')


def test_flyable_certificate_keeps_both_limits() -> None:
    mines = np.array([[13.0, 0.0], [20.0, -12.0]])
    r = check_feasibility(mines, start=ORIGIN, goal_xy_m=(35.0, 0.0), goal_radius_m=ft(10.0),
                          avoid_range_m=R_AVOID, kappa_max_per_m=KMAX, dkds_max_per_m2=DKDS)
    assert (r.verdict, r.reason) == ('feasible', 'path found')
    p = r.path_xy_m
    assert p is not None
    assert min_range(p, mines) >= R_AVOID
    kappa, seg = circumcircle_curvature(p)  # discrete curvature and its change per metre
    assert float(np.max(np.abs(kappa))) <= KMAX * 1.02
    assert float(np.max(np.abs(np.diff(kappa)) / seg[:-1])) <= DKDS * 1.1


def test_safe_hold_in_open_water_and_inside_r_avoid() -> None:
    free = check_safe_hold(np.zeros((0, 2)), start=ORIGIN, avoid_range_m=R_AVOID,
                           kappa_max_per_m=KMAX, dkds_max_per_m2=DKDS)
    assert free.verdict == 'feasible'
    inside = check_safe_hold(np.array([[1.0, 0.0]]), start=ORIGIN, avoid_range_m=R_AVOID,
                             kappa_max_per_m=KMAX, dkds_max_per_m2=DKDS)
    assert (inside.verdict, inside.reason) == ('infeasible', 'start inside R_avoid')


def test_clearance_cost_prefers_room_to_turn() -> None:
    # a gap 1 m wider than 2 R_avoid on the straight line, open water round the pair
    mines = np.array([[20.0, R_AVOID + 0.5], [20.0, -R_AVOID - 0.5]])

    def closest(cost: float) -> float:
        spec = replace(_spec(*clothoid_resolution(KMAX, DKDS)), max_expansions=20_000,
                       soft_clearance_m=R_AVOID + 1.0 / KMAX, clearance_cost=cost)
        r = search_route(mines, RouteQuery((0.0, 0.0), 0.0, R_AVOID + 0.3,
                                           goal_xy_m=(45.0, 0.0), goal_radius_m=1.0), spec)
        assert r.found
        return min_range(r.points_xy_m, mines)
    assert closest(0.0) < R_AVOID + 0.6   # through the gap (measured 6.60 m)
    assert closest(5.0) > R_AVOID + 4.0   # round the pair (measured 11.12 m)
