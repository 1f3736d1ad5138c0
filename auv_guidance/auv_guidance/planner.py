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
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from auv_dynamics.units import wrap_angle
from auv_guidance.kinematics import KinematicsMode, PathState, advance
from auv_guidance.route_search import SearchSpec, min_clearance, search_route
from auv_guidance.steering import Leg, along_track, signed_cross_track, steering_dkds_saturated

__all__ = ['FollowLimits', 'Route', 'approach_speed', 'closest_safe_point', 'integrate',
           'loiter_route', 'plan_loiter', 'plan_route', 'rollout', 'route_dkds', 'route_done',
           'straight_route']

FloatArray = NDArray[np.float64]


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
        if self.speed_nominal_m_s <= 0.0 or speed_m_s >= self.speed_nominal_m_s:
            return self.dkds_max_per_m2
        return self.dkds_max_per_m2 * self.speed_nominal_m_s / max(speed_m_s, 1e-6)


def approach_speed(speed: float, target: float, lim: FollowLimits) -> tuple[float, float]:
    """Speed moved toward the target at the rate limit; (new speed, rate)."""
    step = lim.speed_rate_m_s2 * lim.dt_s
    new = speed + min(max(target - speed, -step), step)
    return new, (new - speed) / lim.dt_s


@dataclass(frozen=True)
class Route:
    """Polyline route (K >= 2 points) with per-segment curvature; ``cyclic``: a loiter loop.

    ``purpose``: 'goal' (ends in the goal disc), 'safe_point' (ends at the closest safe point
    to a goal covered by a mine), 'to_loiter' (ends where a clear loiter circle starts),
    'straight' (straight on while a first plan is computed), 'loiter' (a closed circle),
    'loiter_ahead' (a best-effort hold: a straight lead-in and
    once round a circle, then that circle).
    """

    points_xy_m: FloatArray
    curvatures_per_m: FloatArray
    purpose: str
    cyclic: bool = False
    rollout_clearance_m: float = math.inf
    dkds_per_m2: FloatArray | None = None  # per segment: the clothoid ramp (None: arcs)

    @property
    def n_segments(self) -> int:
        """Number of polyline segments."""
        return len(self.points_xy_m) - 1

    def leg(self, i: int) -> Leg:
        """Segment i as a steering leg."""
        return self.segment(i)[0]

    def segment(self, i: int) -> tuple[Leg, float, float]:
        """Segment i: its leg, curvature and dkappa/ds ramp (built once per route: the
        follower and the rollouts ask for them on every step)."""
        segs: dict[int, tuple[Leg, float, float]] | None = self.__dict__.get('_segments')
        if segs is None:
            segs = {}
            object.__setattr__(self, '_segments', segs)
        seg = segs.get(i)
        if seg is None:
            a, b = self.points_xy_m[i], self.points_xy_m[i + 1]
            seg = segs[i] = (Leg(float(a[0]), float(a[1]), float(b[0]), float(b[1])),
                             float(self.curvatures_per_m[i]),
                             0.0 if self.dkds_per_m2 is None else float(self.dkds_per_m2[i]))
        return seg


def route_dkds(st: PathState, route: Route, seg: int, lim: FollowLimits) -> tuple[float, int]:
    """Path-keeping dkappa/ds along the route and the (advanced) segment index.

    At the path point's projection on the segment the route's tangent heading and curvature
    are those of its arc (the chord's heading turned by kappa (a - L/2), the curvature moved by
    the ramp); the steering law closes the errors to them and the ramp is fed forward, so a
    path started on the route follows its clothoids without the law's lag."""
    n = route.n_segments
    while True:
        leg, kap, ramp = route.segment(seg)
        a = along_track(st.x_m, st.y_m, leg)
        if a < leg.length_m:
            break
        if seg + 1 < n:
            seg += 1
        elif route.cyclic:
            seg = 0
        else:
            break
    off = min(max(a, 0.0), leg.length_m) - 0.5 * leg.length_m
    dkp = ramp + steering_dkds_saturated(
        kappa=st.kappa_per_m, kappa_track=kap + ramp * off,
        dtheta=wrap_angle(st.theta_rad - leg.heading_rad - kap * off),
        cross_track=signed_cross_track(st.x_m, st.y_m, leg), k=lim.k_per_m,
        kappa_max=lim.kappa_max_per_m, approach_angle_max_rad=lim.approach_angle_max_rad)
    return dkp, seg


def route_done(st: PathState, route: Route, seg: int) -> bool:
    """The path point has passed the end of a non-cyclic route."""
    if route.cyclic or seg + 1 < route.n_segments:
        return False
    leg = route.leg(seg)
    return along_track(st.x_m, st.y_m, leg) >= leg.length_m


def integrate(st: PathState, dkds: float, speed_m_s: float, lim: FollowLimits
              ) -> tuple[float, PathState]:
    """Clip dkappa/ds, apply the kappa clip's effective dkappa/ds, advance (as the generator)."""
    kmax, ds, dmax = lim.kappa_max_per_m, speed_m_s * lim.dt_s, lim.dkds_limit(speed_m_s)
    total = min(max(dkds, -dmax), dmax)
    k_next = st.kappa_per_m + total * ds
    if ds > 0.0 and abs(k_next) > kmax:
        total = (math.copysign(kmax, k_next) - st.kappa_per_m) / ds
    new = advance(st, speed_m_s=speed_m_s, dkds_per_m2=total, dt_s=lim.dt_s,
                  mode=lim.kinematics)
    if -kmax <= new.kappa_per_m <= kmax:  # the clip would keep it as it is
        return total, new
    return total, PathState(new.x_m, new.y_m, new.theta_rad,
                            min(max(new.kappa_per_m, -kmax), kmax), new.s_m, new.t_s)


def rollout(st: PathState, route: Route, speed_m_s: float, target_m_s: float,
            lim: FollowLimits, max_steps: int, seg: int = 0) -> FloatArray:
    """Path points (M, 2) the generator will produce following ``route`` from segment
    ``seg``, its speed moving from ``speed_m_s`` toward ``target_m_s`` (as ``PlannerCore``)."""
    pts = [(st.x_m, st.y_m)]
    for _ in range(max_steps):
        dkp, seg = route_dkds(st, route, seg, lim)
        if route_done(st, route, seg):
            break
        speed_m_s, _ = approach_speed(speed_m_s, target_m_s, lim)
        _, st = integrate(st, dkp, speed_m_s, lim)
        pts.append((st.x_m, st.y_m))
    return np.array(pts)


def plan_route(st: PathState, mines: FloatArray, goal_xy: tuple[float, float],
               goal_radius_m: float, *, avoid_m: float, margins_m: tuple[float, ...],
               rollout_margin_m: float, spec: SearchSpec, speed_m_s: float,
               targets_m_s: tuple[float, ...], lim: FollowLimits, purpose: str = 'goal',
               bounds: tuple[float, float, float, float] | None = None,
               escape_slack_m: float = 0.0, hold_radius_m: float = 0.0
               ) -> tuple[Route | None, float, int, str]:
    """Search and verify a route to the goal disc (module docstring).

    Each route found is rolled out at each target speed in turn (nominal first, then slower:
    the speed lever); the first that keeps the clearance is taken.

    Returns:
        (route, its target speed, expansions used, reason when rejected). A route whose
        rollout keeps too little clearance comes back with purpose 'rejected' (the best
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
        res = search_route(mines, start_xy_m=(st.x_m, st.y_m), start_heading_rad=st.theta_rad,
                           clearance_m=avoid_m + margin,
                           spec=replace(spec, max_expansions=share),
                           goal_xy_m=goal_xy,
                           goal_radius_m=goal_radius_m, bounds=bounds,
                           escape_slack_m=escape_slack_m, start_kappa_per_m=st.kappa_per_m,
                           hold_radius_m=hold)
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
            clr = float(np.min(min_clearance(path, mines))) if len(mines) else math.inf
            route = replace(route, rollout_clearance_m=clr)
            if clr >= need:
                return route, v, expansions, ''
            if best is None or clr > best.rollout_clearance_m:
                best, best_v = route, v
            reason = f'rollout clearance {clr:.2f} m < {need:.2f} m'
    if best is not None and (best.rollout_clearance_m >= avoid_m + 0.1
                             or best.rollout_clearance_m >= c_now - 0.05):
        return best, best_v, expansions, ''
    return (None if best is None else replace(best, purpose='rejected')), best_v, expansions, \
        reason


def straight_route(st: PathState, length_m: float) -> Route:
    """Straight on along the heading for ``length_m`` (while a first plan is under way)."""
    end = (st.x_m + length_m * math.cos(st.theta_rad), st.y_m + length_m * math.sin(st.theta_rad))
    return Route(np.array([[st.x_m, st.y_m], end]), np.zeros(1), 'straight')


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
        return Route(pts, kaps, 'loiter', cyclic=True)
    # lead-in: straight to the circle, then once round it (a leg sequence, not cyclic)
    return Route(np.vstack([[[st.x_m, st.y_m]], pts]), np.concatenate([[0.0], kaps]),
                 'loiter_ahead')


def plan_loiter(st: PathState, mines: FloatArray, *, clear_m: float, radius_m: float,
                spec: SearchSpec, bounds: tuple[float, float, float, float] | None = None
                ) -> tuple[Route | None, int]:
    """A clear loiter circle at the pose, else a route to where one is clear (turning back)."""
    for side in (1.0, -1.0) if st.kappa_per_m >= 0.0 else (-1.0, 1.0):
        r = loiter_route(st, side, radius_m)
        if len(mines) == 0 or float(np.min(min_clearance(r.points_xy_m, mines))) >= clear_m:
            return r, 0
    nb = spec.heading_bins

    def clear_spot(x: float, y: float, b: int) -> bool:
        th = 2.0 * math.pi * b / nb
        for side in (1.0, -1.0):
            c = np.array([x + radius_m * math.cos(th + side * 0.5 * math.pi),
                          y + radius_m * math.sin(th + side * 0.5 * math.pi)])
            if float(min_clearance(c, mines)) >= clear_m + radius_m:
                return True
        return False
    res = search_route(mines, start_xy_m=(st.x_m, st.y_m), start_heading_rad=st.theta_rad,
                       clearance_m=clear_m, spec=spec, goal_test=clear_spot, bounds=bounds,
                       start_kappa_per_m=st.kappa_per_m)
    if not res.found or len(res.points_xy_m) < 2:
        return None, res.expansions
    return Route(res.points_xy_m, res.curvatures_per_m, 'to_loiter',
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
