"""ALL_STOP hold of the reflexive avoidance modes: steerage way on a clear loiter circle.

The AUV II has no reverse thrust: a zero-speed pose hold lets the vehicle coast on along its
heading, into whatever lies ahead. When ALL_STOP latches, ``PathGenerator`` instead drives the
path with the planned mode's loiter machinery (``PlannerCore``, docs/planner.md): a loiter
circle clear of every known mine by R_avoid + ``plan_margin_m`` (``plan_loiter``: tangent to the
pose, else a route to where one is clear, turning back), else the manoeuvre of largest
clearance (the tightest circle to either side, or the hold carried on), at the slow speed, with
the IMPROVED reflexive term as the innermost layer. The hold is planned again when a new or
moved estimate lies near it, when a route to clear water has ended, and every
``plan_retry_s`` while it is only a best effort (until a clear circle is found). The mode stays
ALL_STOP until ``resume()``.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from auv_guidance.avoidance import AvoidanceParams
from auv_guidance.kinematics import PathState, Reference
from auv_guidance.planned_step import PlannerCore
from auv_guidance.planner import FollowLimits, approach_speed, plan_loiter, route_done
from auv_guidance.route_search import search_box

__all__ = ['AllStopHold']

FloatArray = NDArray[np.float64]


class AllStopHold:
    """Hold route and speed after an ALL_STOP latched (module docstring)."""

    def __init__(self, av: AvoidanceParams, lim: FollowLimits, *, slow_speed_m_s: float,
                 speed_m_s: float) -> None:
        self.core = PlannerCore(av, lim, slow_speed_m_s=slow_speed_m_s)
        self.core.speed = speed_m_s

    def plan(self, st: PathState, known: FloatArray) -> str:
        """Plan the hold from path state ``st``; the message says what it is."""
        core, av = self.core, self.core.av
        clear = av.avoid_range_m + av.plan_margin_m
        pad = av.avoid_range_m + 4.0 / core.lim.kappa_max_per_m
        core.plan_mines = known.copy()
        route, _ = plan_loiter(st, known, clear_m=clear, radius_m=core.loiter_radius_m,
                               spec=core.spec,
                               bounds=search_box(known, np.array([[st.x_m, st.y_m]]), pad))
        if route is None:  # nothing clear: the least bad (PlannerCore's own choice)
            route, _ = core.best_effort(st, known)
            msg = ('no clear loiter circle: holding on the manoeuvre of largest clearance '
                   f'({route.rollout_clearance_m:.2f} m, {route.purpose.value})')
        elif route.cyclic:
            route = replace(route, rollout_clearance_m=clear)
            msg = 'holding on a clear loiter circle'
        else:
            msg = 'moving to clear water to hold on a clear loiter circle (turning back)'
        core.set_route(route)
        return msg

    def step(self, st: PathState, known: FloatArray, ranges: FloatArray, bearings: FloatArray,
             closing: NDArray[np.bool_], previous: Reference | None
             ) -> tuple[Reference, PathState, int, str]:
        """One hold step: (reference, next path state, reflexive mines used, new plan note)."""
        core = self.core
        note = ''
        av = core.av
        unclear = core.route is not None and \
            core.route.rollout_clearance_m < av.avoid_range_m + av.plan_margin_m
        # estimates byte for byte those the hold was planned with: nothing new or moved
        same = known.shape == core.plan_mines.shape and \
            known.tobytes() == core.plan_mines.tobytes()
        if core.route is None or (not same and core.changed_near_route(known, st)) or \
                (unclear and st.t_s >= core.retry_t):  # best effort: look again for clear water
            core.retry_t = st.t_s + av.plan_retry_s
            note = self.plan(st, known)
        assert core.route is not None
        if route_done(st, core.route, core.seg):  # in clear water (or a best effort ended):
            note = self.plan(st, known)  # the loiter side that is clear, judged from here
        speed, rate = approach_speed(float(core.speed or 0.0), core.slow_speed_m_s, core.lim)
        core.speed = speed
        ref, new, n_reflexive = core.follow(st, ranges, bearings, closing, speed, rate, previous)
        return ref, new, n_reflexive, note
