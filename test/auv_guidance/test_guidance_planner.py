"""Planned avoidance mode and the feasibility check on small hand-made fields (docs/planner.md).

The path generator alone (pure core) in the issue-9 setting: track (-50, -50) -> (50, 50) ft,
45 deg, 2 ft/s, Appendix B limits, R_avoid 20 ft. Mines are handed to it as estimates either
all at once (full knowledge) or as a 50 ft sonar at the path point would find them.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from auv_common.units import ft
from auv_guidance.avoidance import AvoidanceMode, AvoidanceParams
from auv_guidance.feasibility import check_feasibility
from auv_guidance.kinematics import PathState
from auv_guidance.path_generator import GuidanceMode, PathGenerator, PathGeneratorParams
from auv_guidance.planner import RoutePurpose
from auv_guidance.route_search import RouteQuery, SearchSpec, search_route
from auv_guidance.waypoints import Track, Waypoint
from test.support.route_checks import circumcircle_curvature, min_range

R_AVOID = ft(20.0)
KMAX = 0.05 / ft(1.0)
DKDS = 0.005 / ft(1.0) ** 2
START = PathState(ft(-50.0), ft(-50.0), math.pi / 4.0)
GOAL = (ft(50.0), ft(50.0))
TOL = 1e-9


def _generator(goal: tuple[float, float] = GOAL, start: PathState = START) -> PathGenerator:
    av = AvoidanceParams(sensor_range_m=ft(50.0), avoid_range_m=R_AVOID,
                         mode=AvoidanceMode.PLANNED)
    track = Track([Waypoint(start.x_m, start.y_m), Waypoint(*goal)], speed_m_s=ft(2.0),
                  reached_radius_m=ft(5.0))
    return PathGenerator(track, PathGeneratorParams(avoidance=av), start=start)


def _fly(mines: np.ndarray, *, sonar_m: float | None = None, steps: int = 1500,
         goal: tuple[float, float] = GOAL, start: PathState = START) -> dict[str, object]:
    """Run the generator; ``sonar_m``: mines become known once within that range."""
    pg = _generator(goal, start)
    known: list[int] = []
    xy, kap, dkds, speed, modes, msgs = [], [], [], [], [], []
    for _ in range(steps):
        st = pg.state
        if sonar_m is None:
            known = list(range(len(mines)))
        else:
            d = np.hypot(*(mines - [st.x_m, st.y_m]).T)
            known += [int(i) for i in np.flatnonzero(d <= sonar_m) if int(i) not in known]
        out = pg.step(mines[known] if known else None)
        xy.append((out.reference.x_m, out.reference.y_m))
        kap.append(out.reference.curvature_per_m)
        dkds.append(out.reference.dkds_per_m2)
        speed.append(out.reference.speed_m_s)
        modes.append(out.mode)
        msgs.append(out.message)
        if out.finished:
            break
    p = np.array(xy)
    rng = np.min(np.hypot(p[:, None, 0] - mines[None, :, 0], p[:, None, 1] - mines[None, :, 1]),
                 axis=1)
    return {'xy': p, 'kappa': np.array(kap), 'dkds': np.array(dkds),
            'speed': np.array(speed), 'modes': modes, 'msgs': msgs, 'range': rng, 'pg': pg}


def _assert_flyable(run: dict[str, object]) -> None:
    kappa, dkds, speed = run['kappa'], run['dkds'], run['speed']
    assert np.max(np.abs(kappa)) <= KMAX + TOL  # type: ignore[arg-type]
    # |dkappa/ds| <= the Appendix B limit scaled by nominal / actual speed (the speed lever)
    lim = DKDS * np.maximum(1.0, ft(2.0) / np.maximum(speed, 1e-9))  # type: ignore[operator]
    assert np.all(np.abs(dkds) <= lim + TOL)  # type: ignore[operator]


def test_gap_just_wide_enough_is_threaded() -> None:
    # two mines abeam of the track midpoint, 2 (R_avoid + 2.5 ft) apart: the only way through
    # short of a long detour is the gap; walls of mines either side close the detours
    half = R_AVOID + ft(2.5)
    n = np.array([1.0, -1.0]) / math.sqrt(2.0)  # normal to the track
    mines = np.array([s * (half + j * 1.8 * R_AVOID) * n for s in (1.0, -1.0)
                      for j in range(5)])  # a wall across the track, one gap at its middle
    run = _fly(mines)
    assert run['modes'][-1] is GuidanceMode.FINISHED
    assert float(np.min(run['range'])) >= R_AVOID + ft(1.0) - 0.05  # rollout margin, 5 cm
    assert float(np.hypot(*(run['xy'][-1] - GOAL))) <= ft(5.0) + 0.05  # type: ignore[operator]
    _assert_flyable(run)


def test_gap_too_narrow_is_not_entered() -> None:
    half = R_AVOID - ft(2.0)  # gap narrower than 2 R_avoid: never through it
    n = np.array([1.0, -1.0]) / math.sqrt(2.0)
    mines = np.array([k * half * n for k in (1.0, -1.0)])
    run = _fly(mines)
    assert float(np.min(run['range'])) >= R_AVOID
    assert run['modes'][-1] is GuidanceMode.FINISHED  # around the pair
    _assert_flyable(run)


def test_dead_end_pocket_is_not_entered() -> None:
    # a U of mines 33 m wide opening toward the start, across the track (full knowledge: a
    # wall found head-on at the 50 ft sonar range is at the edge of what a 40 ft turning
    # circle plus R_avoid can escape, see docs/planner.md)
    t = np.array([1.0, 1.0]) / math.sqrt(2.0)
    n = np.array([1.0, -1.0]) / math.sqrt(2.0)
    pts = [ft(20.0) * t + k * ft(18.0) * n for k in range(-3, 4)]
    pts += [ft(20.0) * t + s * 3 * ft(18.0) * n - j * ft(18.0) * t for s in (1, -1)
            for j in (1, 2)]
    mines = np.array(pts)
    run = _fly(mines, steps=1500)
    assert float(np.min(run['range'])) >= R_AVOID + ft(1.0) - 0.05
    assert run['modes'][-1] is GuidanceMode.FINISHED
    _assert_flyable(run)


def test_mine_on_the_goal_stops_at_the_closest_safe_point() -> None:
    mines = np.array([GOAL])
    run = _fly(mines, steps=1500)
    assert float(np.min(run['range'])) >= R_AVOID
    assert run['modes'][-1] is GuidanceMode.BLOCKED
    assert any('closest safe point' in m for m in run['msgs'])  # type: ignore[attr-defined]
    # holding near the goal: within the closest safe point's distance plus a loiter diameter
    d_end = float(np.hypot(*(run['xy'][-1] - GOAL)))  # type: ignore[operator]
    assert d_end <= R_AVOID + ft(3.0) + 2.0 * 1.25 / KMAX + ft(5.0)


def test_start_inside_r_avoid_leaves_first_then_arrives() -> None:
    # a mine 12 ft to starboard of the start pose, inside R_avoid
    side = np.array([-1.0, 1.0]) / math.sqrt(2.0)
    mines = np.array([np.array([START.x_m, START.y_m]) + ft(12.0) * side])
    run = _fly(mines)
    rng = run['range']
    assert 'start inside R_avoid' in run['msgs'][0]  # type: ignore[index]
    # never closer than at the start (2 cm of integration tolerance), out of R_avoid in 20 s
    assert float(np.min(rng)) >= float(rng[0]) - 0.02  # type: ignore[index]
    assert float(np.max(rng[:200])) >= R_AVOID  # type: ignore[index]
    assert run['modes'][-1] is GuidanceMode.FINISHED
    _assert_flyable(run)


def test_blocked_ring_holds_clear_with_mode_blocked() -> None:
    ring = [(GOAL[0] + 9.0 * math.cos(a), GOAL[1] + 9.0 * math.sin(a))
            for a in 2.0 * math.pi * np.arange(9) / 9]
    mines = np.array(ring)
    run = _fly(mines, sonar_m=ft(50.0), steps=1500)
    assert float(np.min(run['range'])) >= R_AVOID
    assert run['modes'][-1] is GuidanceMode.BLOCKED
    assert any(m.startswith('BLOCKED') or 'BLOCKED:' in m for m in run['msgs'])  # type: ignore[attr-defined]
    _assert_flyable(run)


def test_new_knowledge_opens_the_route_again() -> None:
    # a false wall: BLOCKED while it is known, the route resumes once the estimates clear
    ring = np.array([(GOAL[0] + 9.0 * math.cos(a), GOAL[1] + 9.0 * math.sin(a))
                     for a in 2.0 * math.pi * np.arange(9) / 9])
    pg = _generator()
    modes = [pg.step(ring).mode for _ in range(100)]
    assert modes[-1] is GuidanceMode.BLOCKED
    for _ in range(200):
        out = pg.step(None)
    assert out.mode is GuidanceMode.TRACKING


def test_planning_is_deterministic() -> None:
    mines = np.array([(0.0, 0.0), (4.0, -9.0), (-8.0, 3.0)])
    a, b = _fly(mines, sonar_m=ft(50.0)), _fly(mines, sonar_m=ft(50.0))
    np.testing.assert_array_equal(a['xy'], b['xy'])


def test_thesis_modes_keep_their_finishing_criterion() -> None:
    av = AvoidanceParams(mode=AvoidanceMode.IMPROVED)
    track = Track([Waypoint(0.0, 0.0), Waypoint(10.0, 0.0)], speed_m_s=0.6,
                  reached_radius_m=0.5)
    pg = PathGenerator(track, PathGeneratorParams(avoidance=av), start=PathState(0.0, 5.0, 0.0))
    assert pg.track.criterion.value == 'radius_or_perpendicular'
    assert pg.route is None
    assert pg.route_version == 0


# ---- feasibility (full knowledge) ----

def _feas(mines: np.ndarray, **kw: object):  # type: ignore[no-untyped-def]
    args = {'start': START, 'goal_xy_m': GOAL, 'goal_radius_m': ft(10.0),
            'avoid_range_m': R_AVOID, 'kappa_max_per_m': KMAX}
    args.update(kw)
    return check_feasibility(mines, **args)  # type: ignore[arg-type]


def test_feasible_certificate_keeps_r_avoid_and_ends_in_the_goal_disc() -> None:
    mines = np.array([(0.0, 0.0), (5.0, -3.0), (-6.0, 6.0)])
    r = _feas(mines)
    assert (r.verdict, r.reason) == ('feasible', 'path found')
    p = r.path_xy_m
    assert p is not None
    assert min_range(p, mines) >= R_AVOID
    assert float(np.hypot(*(p[-1] - GOAL))) <= ft(10.0)
    # discrete curvature of the certificate (circumcircle of consecutive samples) <= kappa_max
    assert float(np.max(np.abs(circumcircle_curvature(p)[0]))) <= KMAX * 1.02


def test_infeasible_start_inside_and_goal_covered() -> None:
    assert _feas(np.array([(START.x_m + 1.0, START.y_m)])).reason == 'start inside R_avoid'
    r = _feas(np.array([GOAL]))
    assert (r.verdict, r.reason) == ('infeasible', 'goal disc covered')


def test_infeasible_ring_is_a_point_robot_disconnection() -> None:
    ring = np.array([(GOAL[0] + 9.0 * math.cos(a), GOAL[1] + 9.0 * math.sin(a))
                     for a in 2.0 * math.pi * np.arange(9) / 9])
    r = _feas(ring)
    assert (r.verdict, r.reason) == ('infeasible', 'point-robot disconnected')


def test_budget_gives_undetermined() -> None:
    mines = np.array([(x, y) for x in (-8.0, 8.0) for y in (-8.0, 8.0)] + [(0.0, 0.0)])
    r = _feas(mines, max_expansions=3)
    assert (r.verdict, r.reason, r.expansions) == ('undetermined', 'budget', 3)


def test_search_spec_rejects_off_bin_curvatures() -> None:
    with pytest.raises(Exception, match='curvature_fractions'):
        SearchSpec(kappa_max_per_m=KMAX, curvature_fractions=(0.3,))


def test_clothoid_primitives_respect_the_dkds_limit() -> None:
    spec = SearchSpec(kappa_max_per_m=KMAX, clothoid=True,
                      curvature_fractions=(-1.0, -0.5, 0.0, 0.5, 1.0))
    assert spec.dkds_per_m2() <= DKDS
    res = search_route(np.zeros((0, 2)), RouteQuery((0.0, 0.0), 0.0, 1.0, goal_xy_m=(-20.0, 0.0),
                                                    goal_radius_m=2.0), spec)
    assert res.found
    k = res.curvatures_per_m
    ds = spec.step_m / spec.samples
    assert float(np.max(np.abs(np.diff(k)))) / ds <= DKDS + TOL
    assert float(np.max(np.abs(k))) <= KMAX + TOL


def test_planned_params_validated() -> None:
    with pytest.raises(Exception, match='plan_margin_m'):
        AvoidanceParams(plan_margin_m=0.1, plan_rollout_margin_m=0.2)
    with pytest.raises(Exception, match='plan_loiter_radius_factor'):
        replace(AvoidanceParams(), plan_loiter_radius_factor=0.5)


def test_speed_lever_clears_a_mine_the_nominal_speed_cannot() -> None:
    # a mine 12 m dead ahead of the start: at 2 ft/s the curvature ramp (3.05 m to full turn)
    # takes the path 6 cm into R_avoid; slowed to 1 ft/s the per-metre ramp limit doubles
    h = np.array([math.cos(START.theta_rad), math.sin(START.theta_rad)])
    mines = np.array([np.array([START.x_m, START.y_m]) + 12.0 * h])
    runs = {}
    for lever in (False, True):
        pg = _generator()
        pg = PathGenerator(pg.track, replace(pg.params, avoidance=replace(
            pg.params.avoidance, plan_speed_lever=lever)), start=START)
        xy, speed, kap, dkds = [], [], [], []
        for _ in range(1500):
            out = pg.step(mines)
            if out.finished:
                break
            xy.append((out.reference.x_m, out.reference.y_m))
            speed.append(out.reference.speed_m_s)
            kap.append(out.reference.curvature_per_m)
            dkds.append(out.reference.dkds_per_m2)
        runs[lever] = {'range': np.hypot(*(np.array(xy) - mines[0]).T), 'kappa': np.array(kap),
                       'speed': np.array(speed), 'dkds': np.array(dkds)}
    assert float(np.min(runs[False]['range'])) < R_AVOID  # measured 6.033 m < 6.096 m
    assert float(np.min(runs[True]['range'])) >= R_AVOID + 0.1  # measured 6.236 m
    assert float(np.min(runs[True]['speed'])) < ft(2.0) - 0.1  # it slowed down
    assert float(np.min(runs[False]['speed'])) >= ft(2.0) - TOL
    _assert_flyable(runs[True])  # dkappa/ds within the limit scaled by 2 ft/s / speed


def test_background_replan_gives_the_route_of_the_step_and_never_waits() -> None:
    # real time: the replan runs on an executor; until it is done the core follows a straight
    # route; the route taken over is the one the synchronous core plans from the same state
    from concurrent.futures import ThreadPoolExecutor
    mines = np.array([(0.0, 0.0), (4.0, -9.0), (-8.0, 3.0)])
    sync = _generator()
    sync.step(mines)
    route_sync = sync.route
    pg = _generator()
    with ThreadPoolExecutor(1) as ex:
        assert pg.planner is not None
        pg.planner.executor = ex
        first = pg.step(mines)
        assert pg.route is not None and pg.route.purpose is RoutePurpose.STRAIGHT
        pending = pg.planner._pending
        assert pending is not None
        pending.result(timeout=30.0)
        out = pg.step(mines)  # takes the plan over
    assert route_sync is not None and pg.route is not None
    np.testing.assert_array_equal(pg.route.points_xy_m, route_sync.points_xy_m)
    assert 'route planned' in out.message
    assert out.reference.arc_length_m > first.reference.arc_length_m  # it kept moving
