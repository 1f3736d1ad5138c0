"""Waypoint switching and speed of advance (thesis section IV-D)."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from auv_guidance.errors import GuidanceError
from auv_guidance.kinematics import PathState
from auv_guidance.path_generator import GuidanceMode, PathGenerator, PathGeneratorParams
from auv_guidance.waypoints import ReachedCriterion, Track, TrackFollower, Waypoint

U = 0.6096


def _run(track: Track, start: PathState, n: int = 6000) -> list:
    gen = PathGenerator(track, PathGeneratorParams(), start=start)
    outs = []
    for _ in range(n):
        out = gen.step(None)
        outs.append(out)
        if out.finished:
            break
    return outs


def test_reached_criteria() -> None:
    """Radius, or past the perpendicular through the waypoint (even far off the leg)."""
    tr = Track([Waypoint(0.0, 0.0), Waypoint(10.0, 0.0), Waypoint(10.0, 10.0)], speed_m_s=U,
               reached_radius_m=1.0)
    assert tr.is_reached(0, 9.5, 0.5)
    assert not tr.is_reached(0, 9.0, 3.0)
    assert tr.is_reached(0, 10.01, 8.0)  # passed the perpendicular, 8 m wide
    tr_r = Track(tr.waypoints, speed_m_s=U, reached_radius_m=1.0,
                 criterion=ReachedCriterion.RADIUS)
    assert not tr_r.is_reached(0, 10.01, 8.0)


def test_lawnmower_switching_and_finish() -> None:
    """Each waypoint is reached once, in order; the path ends FINISHED near the last one."""
    wps = [Waypoint(0.0, 0.0), Waypoint(40.0, 0.0), Waypoint(40.0, 15.0), Waypoint(0.0, 15.0),
           Waypoint(0.0, 30.0), Waypoint(40.0, 30.0)]
    tr = Track(wps, speed_m_s=U, reached_radius_m=1.0)
    outs = _run(tr, PathState(0.0, 0.0, 0.0))
    legs = [o.leg_index for o in outs]
    assert np.all(np.diff(legs) >= 0) and legs[-1] == tr.n_legs - 1
    reached = [o.waypoints_reached for o in outs]
    assert np.all(np.diff(reached) >= 0) and reached[-1] == 5
    assert outs[-1].finished and outs[-1].mode is GuidanceMode.FINISHED
    last = outs[-1].reference
    # reached = within 1 m or past the perpendicular after a 180 deg turn: within ~ 1/k + 1 m
    assert math.hypot(last.x_m - 40.0, last.y_m - 30.0) < 5.0
    assert last.speed_m_s == 0.0 and last.x_rate_m_s == 0.0  # finished: hold pose
    assert sum('reached' in o.message for o in outs) == 5


def test_schedule_met_and_speed_limits() -> None:
    """Feasible schedule met (tolerance below); speed in [min, max] and rate limited."""
    wps = [Waypoint(0.0, 0.0), Waypoint(30.0, 0.0, time_s=55.0),
           Waypoint(30.0, 30.0, time_s=135.0), Waypoint(0.0, 30.0)]
    tr = Track(wps, speed_m_s=U, reached_radius_m=1.0)
    outs = _run(tr, PathState(0.0, 0.0, 0.0))
    arrive = {}
    for prev, o in itertools.pairwise(outs):
        if o.waypoints_reached > prev.waypoints_reached:
            arrive[o.waypoints_reached] = o.reference.t_s
    # "reached" fires reached_radius_m before the waypoint (early by radius / speed), plus
    # 0.5 s for the turn's path length differing from the along-track distance
    assert arrive[1] == pytest.approx(55.0, abs=1.0 / (30.0 / 55.0) + 0.5)
    assert arrive[2] == pytest.approx(135.0, abs=1.0 / (30.0 / 80.0) + 0.5)
    print(f'schedule: waypoint 1 at {arrive[1]:.2f} s (55), waypoint 2 at {arrive[2]:.2f} s (135)')
    sp = np.array([o.reference.speed_m_s for o in outs if not o.finished])
    assert np.all(sp >= tr.speed_min_m_s - 1e-12) and np.all(sp <= tr.speed_max_m_s + 1e-12)
    assert np.max(np.abs(np.diff(sp))) <= tr.speed_rate_max_m_s2 * 0.1 + 1e-12
    # last leg unscheduled: nominal speed once settled
    assert sp[-1] == pytest.approx(U, abs=1e-9)


def test_infeasible_schedule_saturates_at_max() -> None:
    """Too early a schedule: speed goes to speed_max and the waypoint is reached late."""
    tr = Track([Waypoint(0.0, 0.0), Waypoint(50.0, 0.0, time_s=20.0)], speed_m_s=U,
               reached_radius_m=1.0)
    outs = _run(tr, PathState(0.0, 0.0, 0.0))
    sp = np.array([o.reference.speed_m_s for o in outs if not o.finished])
    assert sp.max() == pytest.approx(tr.speed_max_m_s, abs=1e-12)
    assert outs[-1].reference.t_s > 20.0


def test_follower_rate_limit_from_start_speed() -> None:
    """A given start speed ramps toward the desired one at speed_rate_max."""
    tr = Track([Waypoint(0.0, 0.0), Waypoint(500.0, 0.0)], speed_m_s=U, reached_radius_m=1.0)
    f = TrackFollower(tr, start_speed_m_s=tr.speed_min_m_s)
    st = f.update(0.0, 0.0, 0.0, 0.1)
    assert st.speed_m_s == pytest.approx(tr.speed_min_m_s + tr.speed_rate_max_m_s2 * 0.1)
    assert st.speed_rate_m_s2 == pytest.approx(tr.speed_rate_max_m_s2)


def test_track_validation() -> None:
    """Malformed tracks raise GuidanceError naming the field."""
    with pytest.raises(GuidanceError, match='waypoints'):
        Track([Waypoint(0.0, 0.0)], speed_m_s=U, reached_radius_m=1.0)
    with pytest.raises(GuidanceError, match='time_s'):
        Track([Waypoint(0.0, 0.0, 5.0), Waypoint(1.0, 0.0, 4.0)], speed_m_s=U,
              reached_radius_m=1.0)
    with pytest.raises(GuidanceError, match='reached_radius_m'):
        Track([Waypoint(0.0, 0.0), Waypoint(1.0, 0.0)], speed_m_s=U, reached_radius_m=0.0)
    with pytest.raises(GuidanceError, match='speed_max_m_s'):
        Track([Waypoint(0.0, 0.0), Waypoint(1.0, 0.0)], speed_m_s=5.0, reached_radius_m=1.0)
    with pytest.raises(GuidanceError, match='coincides'):
        Track([Waypoint(0.0, 0.0), Waypoint(0.0, 0.0)], speed_m_s=U, reached_radius_m=1.0)
