"""Route planning for the ``planned`` avoidance mode (docs/planner.md), ``map_ned``, SI.

A ``Route`` is a dense polyline (the samples of the Hybrid A* arcs of ``route_search``) with the
curvature of the arc each segment belongs to. The path generator follows it with the thesis'
steering law (IV-13/IV-15, nested-saturation form) leg by leg, with the route curvature as
the track curvature feed-forward (``route_dkds``), so the continuous-curvature generator still
produces the reference and the dkappa/ds and kappa limits hold by construction.

``plan_route`` searches from the current path state and verifies each candidate by rolling
the generator's own step (``rollout``: the same ``route_dkds`` and ``integrate``) forward: a
route is accepted only when the path it will actually generate keeps R_avoid +
``plan_rollout_margin_m`` from every known mine. Candidates are searched with the clearance
R_avoid + ``plan_margin_m`` first, then R_avoid + ``plan_rollout_margin_m``.

``loiter_route`` builds a holding circle of radius ``plan_loiter_radius_factor / kappa_max``
tangent to the current pose (BLOCKED); ``plan_loiter`` finds one that is clear, searching for a
clear spot (possibly behind: turning back) when neither side of the current pose is clear.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, replace
from enum import Enum
from typing import cast

import numpy as np
from numpy.typing import NDArray

from auv_common.jit import jit, jit_active
from auv_common.units import wrap_angle
from auv_guidance.errors import GuidanceError
from auv_guidance.kinematics import KinematicsMode, PathState, advance_floats
from auv_guidance.route_search import (RouteQuery, SearchSpec, min_clearance, path_clearance,
                                       point_clearance, search_route)
from auv_guidance.steering import Leg, along_xy, cross_xy, leg_geometry, saturated_law

__all__ = ['FollowLimits', 'Route', 'RoutePurpose', 'approach_speed', 'closest_safe_point',
           'follow_floats', 'follow_route', 'integrate', 'integrate_floats', 'loiter_route',
           'plan_loiter', 'plan_route', 'rollout', 'rollout_floats', 'route_dkds',
           'route_dkds_floats', 'route_done', 'straight_route']

FloatArray = NDArray[np.float64]

_wrap = jit(wrap_angle)  # the same function, for the compiled route follower below


@dataclass(frozen=True)
class FollowLimits:
    """What the route follower and the rollout need of the generator's parameters."""

    k_per_m: float
    kappa_max_per_m: float
    dkds_max_per_m2: float
    dt_s: float
    approach_angle_max_rad: float
    kinematics: KinematicsMode
    speed_nominal_m_s: float = 0.0
    speed_rate_m_s2: float = 0.0

    def dkds_limit(self, speed_m_s: float) -> float:
        """|dkappa/ds| limit at this speed: the rudders' rate per second is fixed, so the
        per-metre limit grows as 1/speed below the nominal speed (0 nominal: no scaling)."""
        return _dkds_limit(self.dkds_max_per_m2, self.speed_nominal_m_s, speed_m_s)


@jit
def _dkds_limit(dkds_max: float, speed_nominal: float, speed_m_s: float) -> float:
    """``FollowLimits.dkds_limit`` on floats."""
    if speed_nominal <= 0.0 or speed_m_s >= speed_nominal:
        return dkds_max
    return dkds_max * speed_nominal / max(speed_m_s, 1e-6)


def approach_speed(speed: float, target: float, lim: FollowLimits) -> tuple[float, float]:
    """Speed moved toward the target at the rate limit; (new speed, rate)."""
    new = _speed_toward(speed, target, lim.speed_rate_m_s2, lim.dt_s)
    return new, (new - speed) / lim.dt_s


@jit
def _speed_toward(speed: float, target: float, rate: float, dt_s: float) -> float:
    """The new speed of ``approach_speed``."""
    step = rate * dt_s
    return speed + min(max(target - speed, -step), step)


class RoutePurpose(Enum):
    """What a ``Route`` is for: what the planned step does when the path reaches its end."""

    GOAL = 'goal'  # ends in the goal disc (ended short of it: replan)
    SAFE_POINT = 'safe_point'  # ends at the closest safe point to a goal covered by a mine
    TO_LOITER = 'to_loiter'  # ends where a clear loiter circle starts (then that circle)
    STRAIGHT = 'straight'  # straight on while a first plan is computed
    LOITER = 'loiter'  # a closed circle (cyclic: never ends)
    LOITER_AHEAD = 'loiter_ahead'  # best-effort hold: a straight lead-in, once round a circle
    REJECTED = 'rejected'  # a route whose rollout keeps too little clearance (plan_route)


@dataclass(frozen=True)
class Route:
    """Polyline route (K >= 2 points) with per-segment curvature; ``cyclic``: a loiter loop;
    ``purpose``: what it is for (``RoutePurpose``)."""

    points_xy_m: FloatArray
    curvatures_per_m: FloatArray
    purpose: RoutePurpose
    cyclic: bool = False
    rollout_clearance_m: float = math.inf
    dkds_per_m2: FloatArray | None = None  # per segment: the clothoid ramp (None: arcs)

    @property
    def n_segments(self) -> int:
        """Number of polyline segments."""
        return len(self.points_xy_m) - 1

    def leg(self, i: int) -> Leg:
        """Segment i as a steering leg."""
        a, b = self.points_xy_m[i], self.points_xy_m[i + 1]
        return Leg(float(a[0]), float(a[1]), float(b[0]), float(b[1]))

    def table(self) -> FloatArray:
        """Per segment (rows): x0, y0, unit x, unit y, length, heading (``Leg``'s geometry),
        curvature and dkappa/ds ramp; built once per route, shared by its copies with the same
        arrays (the follower and the rollouts use it on every step). Interpreted (no compiled
        kernels): a list of rows of floats."""
        key = (id(self.points_xy_m), jit_active())
        hit = _TABLES.get(key)
        if hit is not None and hit[0] is self.points_xy_m and \
                hit[1] is self.curvatures_per_m and hit[2] is self.dkds_per_m2:
            return cast(FloatArray, hit[3])  # (interpreted: the rows, indexed alike)
        pts = self.points_xy_m
        if not np.isfinite(pts).all():
            bad = int(np.flatnonzero(~np.isfinite(pts).all(axis=1))[0])
            raise GuidanceError(f'Leg: coordinates must be finite, got point {bad}: '
                                f'{pts[bad].tolist()}')
        xy = pts.tolist()
        kaps = self.curvatures_per_m.tolist()
        ramps = [0.0] * len(kaps) if self.dkds_per_m2 is None else self.dkds_per_m2.tolist()
        rows = []
        for i in range(len(xy) - 1):
            (x0, y0), (x1, y1) = xy[i], xy[i + 1]
            length, ux, uy, heading = leg_geometry(x0, y0, x1, y1)
            rows.append([x0, y0, ux, uy, length, heading, kaps[i], ramps[i]])
        tab = np.array(rows, dtype=np.float64).reshape(-1, 8) if key[1] else rows
        with _TABLES_LOCK:  # (a node's background replan builds tables too)
            if len(_TABLES) >= 64:  # a few routes are alive at a time: drop the oldest
                del _TABLES[next(iter(_TABLES))]
            # the entry holds the arrays, so their ids stay theirs while it lives
            _TABLES[key] = (pts, self.curvatures_per_m, self.dkds_per_m2, tab)
        return cast(FloatArray, tab)


# Route.table() per (id of the points array, compiled): (points, curvatures, ramps, table)
_TABLES: dict[tuple[int, bool], tuple[FloatArray, FloatArray, FloatArray | None,
                                      FloatArray | list[list[float]]]] = {}
_TABLES_LOCK = threading.Lock()

# columns of Route.table()
_X0, _Y0, _UX, _UY, _LEN, _HEAD, _KAP, _RAMP = range(8)


def route_dkds(st: PathState, route: Route, seg: int, lim: FollowLimits) -> tuple[float, int]:
    """Path-keeping dkappa/ds along the route and the (advanced) segment index.

    At the path point's projection on the segment the route's tangent heading and curvature
    are those of its arc (the chord's heading turned by kappa (a - L/2), the curvature moved by
    the ramp); the steering law closes the errors to them and the ramp is fed forward, so a
    path started on the route follows its clothoids without the law's lag."""
    dkp, seg, _ = route_dkds_floats(st.x_m, st.y_m, st.theta_rad, st.kappa_per_m, route.table(),
                                    seg, route.cyclic, lim.k_per_m, lim.kappa_max_per_m,
                                    lim.approach_angle_max_rad)
    return dkp, seg


@jit
def route_dkds_floats(x_m: float, y_m: float, theta_rad: float, kappa_per_m: float,
                      table: FloatArray, seg: int, cyclic: bool, k: float, kappa_max: float,
                      amax: float) -> tuple[float, int, bool]:
    """``route_dkds`` on the state's floats and the route's ``table()``; also whether the point
    has passed the end of a non-cyclic route (``route_done`` at the segment returned)."""
    n = len(table)
    while True:
        row = table[seg]
        a = along_xy(x_m, y_m, row[_X0], row[_Y0], row[_UX], row[_UY])
        if a < row[_LEN]:
            break
        if seg + 1 < n:
            seg += 1
        elif cyclic:
            seg = 0
        else:
            break
    length, kap, ramp = row[_LEN], row[_KAP], row[_RAMP]
    off = min(max(a, 0.0), length) - 0.5 * length
    dkp = ramp + saturated_law(kappa_per_m, kap + ramp * off,
                               _wrap(theta_rad - row[_HEAD] - kap * off),
                               cross_xy(x_m, y_m, row[_X0], row[_Y0], row[_UX], row[_UY]),
                               k, amax, kappa_max)
    done = not cyclic and seg + 1 >= n and a >= length
    return dkp, seg, done


def route_done(st: PathState, route: Route, seg: int) -> bool:
    """The path point has passed the end of a non-cyclic route."""
    if route.cyclic or seg + 1 < route.n_segments:
        return False
    row = route.table()[seg]
    return bool(along_xy(st.x_m, st.y_m, row[_X0], row[_Y0], row[_UX], row[_UY]) >= row[_LEN])


def integrate(st: PathState, dkds: float, speed_m_s: float, lim: FollowLimits
              ) -> tuple[float, PathState]:
    """Clip dkappa/ds, apply the kappa clip's effective dkappa/ds, advance (as the generator)."""
    total, *new = integrate_floats(st.x_m, st.y_m, st.theta_rad, st.kappa_per_m, st.s_m, st.t_s,
                                   dkds, speed_m_s, lim.kappa_max_per_m, lim.dkds_max_per_m2,
                                   lim.speed_nominal_m_s, lim.dt_s,
                                   lim.kinematics is KinematicsMode.EXACT)
    return total, PathState.of(*new)


@jit
def integrate_floats(x_m: float, y_m: float, theta_rad: float, kappa_per_m: float, s_m: float,
                     t_s: float, dkds: float, speed_m_s: float, kappa_max: float,
                     dkds_max: float, speed_nominal: float, dt_s: float, exact: bool
                     ) -> tuple[float, float, float, float, float, float, float]:
    """``integrate`` on the state's floats: (dkappa/ds applied, x, y, theta, kappa, s, t)."""
    kmax, ds, dmax = kappa_max, speed_m_s * dt_s, _dkds_limit(dkds_max, speed_nominal, speed_m_s)
    total = min(max(dkds, -dmax), dmax)
    k_next = kappa_per_m + total * ds
    if ds > 0.0 and abs(k_next) > kmax:
        total = (math.copysign(kmax, k_next) - kappa_per_m) / ds
    x, y, th, k, s, t = advance_floats(x_m, y_m, theta_rad, kappa_per_m, s_m, t_s, speed_m_s,
                                       total, dt_s, exact)
    if not -kmax <= k <= kmax:  # the kappa clip
        k = min(max(k, -kmax), kmax)
    return total, x, y, th, k, s, t


def follow_route(st: PathState, route: Route, seg: int, dkds_avoid: float, speed_m_s: float,
                 lim: FollowLimits) -> tuple[float, int, float, PathState]:
    """One step along the route: ``route_dkds`` then ``integrate`` of it plus ``dkds_avoid``;
    (path-keeping dkappa/ds, segment, dkappa/ds applied, next state)."""
    dkp, seg, total, *new = follow_floats(
        st.x_m, st.y_m, st.theta_rad, st.kappa_per_m, st.s_m, st.t_s, route.table(), seg,
        route.cyclic, dkds_avoid, speed_m_s, lim.k_per_m, lim.kappa_max_per_m,
        lim.approach_angle_max_rad, lim.dkds_max_per_m2, lim.speed_nominal_m_s, lim.dt_s,
        lim.kinematics is KinematicsMode.EXACT)
    return dkp, seg, total, PathState.of(*new)


@jit
def follow_floats(x_m: float, y_m: float, theta_rad: float, kappa_per_m: float, s_m: float,
                  t_s: float, table: FloatArray, seg: int, cyclic: bool, dkds_avoid: float,
                  speed_m_s: float, k: float, kappa_max: float, amax: float, dkds_max: float,
                  speed_nominal: float, dt_s: float, exact: bool
                  ) -> tuple[float, int, float, float, float, float, float, float, float]:
    """``follow_route`` on the state's floats: (dkp, seg, total, x, y, theta, kappa, s, t)."""
    dkp, seg, _ = route_dkds_floats(x_m, y_m, theta_rad, kappa_per_m, table, seg, cyclic, k,
                                    kappa_max, amax)
    total, x, y, th, kap, s, t = integrate_floats(x_m, y_m, theta_rad, kappa_per_m, s_m, t_s,
                                                  dkp + dkds_avoid, speed_m_s, kappa_max,
                                                  dkds_max, speed_nominal, dt_s, exact)
    return dkp, seg, total, x, y, th, kap, s, t


def rollout(st: PathState, route: Route, speed_m_s: float, target_m_s: float,
            lim: FollowLimits, max_steps: int, seg: int = 0) -> FloatArray:
    """Path points (M, 2) the generator will produce following ``route`` from segment
    ``seg``, its speed moving from ``speed_m_s`` toward ``target_m_s`` (as ``PlannerCore``)."""
    return rollout_floats(st.x_m, st.y_m, st.theta_rad, st.kappa_per_m, st.s_m, st.t_s,
                          route.table(), seg, route.cyclic, speed_m_s, target_m_s,
                          lim.k_per_m, lim.kappa_max_per_m, lim.approach_angle_max_rad,
                          lim.dkds_max_per_m2, lim.speed_nominal_m_s, lim.speed_rate_m_s2,
                          lim.dt_s, lim.kinematics is KinematicsMode.EXACT, max_steps)


@jit
def rollout_floats(x_m: float, y_m: float, theta_rad: float, kappa_per_m: float, s_m: float,
                   t_s: float, table: FloatArray, seg: int, cyclic: bool, speed_m_s: float,
                   target_m_s: float, k: float, kappa_max: float, amax: float,
                   dkds_max: float, speed_nominal: float, speed_rate: float, dt_s: float,
                   exact: bool, max_steps: int) -> FloatArray:
    """``rollout`` on the state's floats and the route's ``table()`` (one compiled loop)."""
    pts = np.empty((max_steps + 1, 2))
    pts[0, 0], pts[0, 1] = x_m, y_m
    n = 1
    x, y, th, kap, s, t, speed = x_m, y_m, theta_rad, kappa_per_m, s_m, t_s, speed_m_s
    for _ in range(max_steps):
        dkp, seg, done = route_dkds_floats(x, y, th, kap, table, seg, cyclic, k, kappa_max,
                                           amax)
        if done:
            break
        speed = _speed_toward(speed, target_m_s, speed_rate, dt_s)
        _, x, y, th, kap, s, t = integrate_floats(x, y, th, kap, s, t, dkp, speed, kappa_max,
                                                  dkds_max, speed_nominal, dt_s, exact)
        pts[n, 0], pts[n, 1] = x, y
        n += 1
    return pts[:n]


def plan_route(st: PathState, mines: FloatArray, goal_xy: tuple[float, float],
               goal_radius_m: float, *, avoid_m: float, margins_m: tuple[float, ...],
               rollout_margin_m: float, spec: SearchSpec, speed_m_s: float,
               targets_m_s: tuple[float, ...], lim: FollowLimits,
               purpose: RoutePurpose = RoutePurpose.GOAL,
               bounds: tuple[float, float, float, float] | None = None,
               escape_slack_m: float = 0.0, hold_radius_m: float = 0.0
               ) -> tuple[Route | None, float, int, str]:
    """Search and verify a route to the goal disc (module docstring).

    Each route found is rolled out at each target speed in turn (nominal first, then slower:
    the speed lever); the first that keeps the clearance is taken.

    Returns:
        (route, its target speed, expansions used, reason when rejected). A route whose
        rollout keeps too little clearance comes back with purpose REJECTED (the best
        effort, for the BLOCKED fallback), None when the search found none.
    """
    expansions = 0
    best: Route | None = None
    best_v = targets_m_s[0]
    c_now = float(min_clearance(np.array([st.x_m, st.y_m]), mines))
    need = avoid_m + rollout_margin_m
    reason = 'no route'
    tries = [(m, hold_radius_m) for m in margins_m[:1]] if hold_radius_m > 0.0 else []
    tries += [(m, 0.0) for m in margins_m]  # a route keeping a holding circle first
    share = max(1, spec.max_expansions // len(tries))  # one budget, equal shares per try
    for margin, hold in tries:
        res = search_route(mines, RouteQuery(
            (st.x_m, st.y_m), st.theta_rad, avoid_m + margin, goal_xy_m=goal_xy,
            goal_radius_m=goal_radius_m, bounds=bounds, escape_slack_m=escape_slack_m,
            start_kappa_per_m=st.kappa_per_m, hold_radius_m=hold),
            replace(spec, max_expansions=share))
        expansions += res.expansions
        if not res.found:
            reason = 'search exhausted' if res.exhausted else 'search budget spent'
            continue
        pts, kaps, ramps = res.points_xy_m, res.curvatures_per_m, res.dkds_per_m2
        if len(pts) < 2:  # already in the goal disc: a short straight stub
            pts = np.array([[st.x_m, st.y_m], [st.x_m + math.cos(st.theta_rad),
                                                st.y_m + math.sin(st.theta_rad)]])
            kaps = ramps = np.zeros(1)
        length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
        for v in targets_m_s:
            steps = int(length / max(min(v, speed_m_s) * lim.dt_s, 1e-6)) + 200
            route = Route(pts, kaps, purpose, dkds_per_m2=ramps)
            path = rollout(st, route, speed_m_s, v, lim, steps)
            clr = path_clearance(path, mines)
            route = replace(route, rollout_clearance_m=clr)
            if clr >= need:
                return route, v, expansions, ''
            if best is None or clr > best.rollout_clearance_m:
                best, best_v = route, v
            reason = f'rollout clearance {clr:.2f} m < {need:.2f} m'
    if best is not None and (best.rollout_clearance_m >= avoid_m + 0.1
                             or best.rollout_clearance_m >= c_now - 0.05):
        return best, best_v, expansions, ''
    rejected = None if best is None else replace(best, purpose=RoutePurpose.REJECTED)
    return rejected, best_v, expansions, reason


def straight_route(st: PathState, length_m: float) -> Route:
    """Straight on along the heading for ``length_m`` (while a first plan is under way)."""
    end = (st.x_m + length_m * math.cos(st.theta_rad), st.y_m + length_m * math.sin(st.theta_rad))
    return Route(np.array([[st.x_m, st.y_m], end]), np.zeros(1), RoutePurpose.STRAIGHT)


def loiter_route(st: PathState, side: float, radius_m: float, n: int = 36,
                 ahead_m: float = 0.0) -> Route:
    """Closed circle tangent to the pose, to starboard (side +1) or port (-1); with
    ``ahead_m`` > 0 tangent to the heading that far ahead, reached by a straight lead-in."""
    c, s = math.cos(st.theta_rad), math.sin(st.theta_rad)
    x0, y0 = st.x_m + ahead_m * c, st.y_m + ahead_m * s
    cx = x0 + radius_m * math.cos(st.theta_rad + side * 0.5 * math.pi)
    cy = y0 + radius_m * math.sin(st.theta_rad + side * 0.5 * math.pi)
    a0 = math.atan2(y0 - cy, x0 - cx)
    t = a0 + side * 2.0 * math.pi * np.arange(n + 1) / n
    pts = np.column_stack([cx + radius_m * np.cos(t), cy + radius_m * np.sin(t)])
    pts[-1] = pts[0]
    kaps = np.full(n, side / radius_m)
    if ahead_m <= 0.0:
        return Route(pts, kaps, RoutePurpose.LOITER, cyclic=True)
    # lead-in: straight to the circle, then once round it (a leg sequence, not cyclic)
    return Route(np.vstack([[[st.x_m, st.y_m]], pts]), np.concatenate([[0.0], kaps]),
                 RoutePurpose.LOITER_AHEAD)


def plan_loiter(st: PathState, mines: FloatArray, *, clear_m: float, radius_m: float,
                spec: SearchSpec, bounds: tuple[float, float, float, float] | None = None
                ) -> tuple[Route | None, int]:
    """A clear loiter circle at the pose, else a route to where one is clear (turning back)."""
    for side in (1.0, -1.0) if st.kappa_per_m >= 0.0 else (-1.0, 1.0):
        r = loiter_route(st, side, radius_m)
        if len(mines) == 0 or path_clearance(r.points_xy_m, mines) >= clear_m:
            return r, 0
    nb = spec.heading_bins

    def clear_spot(x: float, y: float, b: int) -> bool:
        th = 2.0 * math.pi * b / nb
        for side in (1.0, -1.0):
            if point_clearance(x + radius_m * math.cos(th + side * 0.5 * math.pi),
                               y + radius_m * math.sin(th + side * 0.5 * math.pi),
                               mines) >= clear_m + radius_m:
                return True
        return False
    res = search_route(mines, RouteQuery((st.x_m, st.y_m), st.theta_rad, clear_m,
                                         goal_test=clear_spot, bounds=bounds,
                                         start_kappa_per_m=st.kappa_per_m), spec)
    if not res.found or len(res.points_xy_m) < 2:
        return None, res.expansions
    return Route(res.points_xy_m, res.curvatures_per_m, RoutePurpose.TO_LOITER,
                 dkds_per_m2=res.dkds_per_m2), res.expansions


def closest_safe_point(goal_xy: tuple[float, float], mines: FloatArray, clear_m: float,
                       step_m: float = 0.25) -> tuple[float, float]:
    """Nearest point to the goal at >= clear_m from every mine (rings of 72 bearings)."""
    g = np.asarray(goal_xy, dtype=np.float64)
    if len(mines) == 0 or float(min_clearance(g, mines)) >= clear_m:
        return float(g[0]), float(g[1])
    ang = 2.0 * math.pi * np.arange(72) / 72
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    r = step_m
    while True:
        pts = g + r * ring
        ok = min_clearance(pts, mines) >= clear_m
        if np.any(ok):
            p = pts[int(np.argmax(ok))]
            return float(p[0]), float(p[1])
        r += step_m
