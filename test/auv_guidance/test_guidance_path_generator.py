"""PathGenerator: per-step composition, all-stop, start inside R_avoid, robustness."""
from __future__ import annotations

import math

import numpy as np
import pytest

from auv_guidance.errors import GuidanceError
from auv_guidance.kinematics import KinematicsMode, PathState
from auv_guidance.path_generator import GuidanceMode, PathGenerator, PathGeneratorParams
from auv_guidance.steering import SteeringMode
from auv_guidance.waypoints import Track, Waypoint

U = 0.6096
TRACK = Track([Waypoint(0.0, 0.0), Waypoint(200.0, 0.0)], speed_m_s=U, reached_radius_m=1.0)


def _finite(out) -> bool:  # type: ignore[no-untyped-def]
    r = out.reference
    return bool(np.all(np.isfinite(np.concatenate([r.yd(), r.yd_dot(), r.yd_ddot()])))
                and math.isfinite(r.dkds_per_m2) and math.isfinite(r.curvature_per_m))


def test_total_dkds_is_clipped_sum_of_terms() -> None:
    """Reference dk/ds = clip(delKp + delKa) as limited by kappa_max; terms carried (IV-22)."""
    p = PathGeneratorParams(steering=SteeringMode.LINEAR)  # drives kappa into its clip
    gen = PathGenerator(TRACK, p, start=PathState(0.0, 3.0, 2.0))  # 115 deg off
    mines = np.array([[20.0, 1.0]])
    seen_avoid = kappa_hit = False
    for _ in range(400):
        out = gen.step(mines)
        r = out.reference
        total = np.clip(r.dkds_path_per_m2 + r.dkds_avoid_per_m2, -p.dkds_max_per_m2,
                        p.dkds_max_per_m2)
        ds = r.speed_m_s * p.dt_s
        k_next = np.clip(r.curvature_per_m + total * ds, -p.kappa_max_per_m, p.kappa_max_per_m)
        # the kappa clip binds: the reference carries the dk/ds left in effect
        assert r.dkds_per_m2 == pytest.approx((k_next - r.curvature_per_m) / ds, abs=1e-12)
        assert abs(r.dkds_per_m2) <= p.dkds_max_per_m2 + 1e-15
        kappa_hit |= abs(k_next) == p.kappa_max_per_m
        seen_avoid |= out.mode is GuidanceMode.AVOIDING
        assert (out.mode is GuidanceMode.AVOIDING) == (out.mines_considered > 0)
    assert seen_avoid and kappa_hit


def test_all_stop_on_unavoidable_mine() -> None:
    """A mine dead ahead at 4 m (inside R_avoid): ALL_STOP latches and holds at steerage way.

    No reverse thrust: instead of a zero-speed pose hold (the vehicle would coast on into the
    mine) the path turns away on the manoeuvre of largest clearance (tightest circle; measured
    0.51 m at the closest, the curvature needs 3.05 m of travel to reach kappa_max) and then
    holds on a loiter circle clear of the mine by R_avoid + plan_margin.
    """
    p = PathGeneratorParams()
    av = p.avoidance
    gen = PathGenerator(TRACK, p, start=PathState(0.0, 0.0, 0.0))
    mines = np.array([[4.0, 0.0]])
    n = 1200
    outs = [gen.step(mines) for _ in range(n)]
    assert 'start inside R_avoid' in outs[0].message
    stops = [i for i, o in enumerate(outs) if o.mode is GuidanceMode.ALL_STOP]
    assert stops
    assert stops == list(range(stops[0], n))  # latched
    k = stops[0]
    assert outs[k - 1].nearest_mine_range_m > p.all_stop_range_m >= outs[k].nearest_mine_range_m
    assert 'no clear loiter circle' in outs[k].message  # the best effort first ...
    assert 'holding on a clear loiter circle' in outs[-1].message  # ... then clear water
    slow = max(TRACK.speed_min_m_s, 0.1 * U)
    for o in outs[k:]:
        assert _finite(o)
        assert o.message.startswith('ALL_STOP: mine 0 closing')
        assert o.reference.speed_m_s >= slow - 1e-12  # steerage way, never a coasting stop
        assert abs(o.reference.curvature_per_m) <= p.kappa_max_per_m + 1e-12
    ranges = np.array([o.nearest_mine_range_m for o in outs[k:]])
    assert ranges.min() >= 0.4  # the tightest turn from straight (measured 0.51 m)
    first_clear = int(np.argmax(ranges >= av.avoid_range_m + av.plan_margin_m))
    assert first_clear > 0
    # held on the clear circle (the path: no tracking error)
    assert ranges[first_clear:].min() >= av.avoid_range_m + av.plan_margin_m - 0.05
    gen.resume()  # on the clear circle: resumes tracking, the track leads back to the mine
    assert gen.step(mines).mode is not GuidanceMode.ALL_STOP


def test_start_inside_r_avoid_mine_behind_continues() -> None:
    """Inside R_avoid but opening (mine behind): reported, no all-stop, track continues."""
    gen = PathGenerator(TRACK, start=PathState(0.0, 0.0, 0.0))
    mines = np.array([[-4.0, 0.0]])
    outs = [gen.step(mines) for _ in range(200)]
    assert 'start inside R_avoid' in outs[0].message
    assert all(o.mode is GuidanceMode.TRACKING for o in outs)
    assert outs[-1].reference.x_m > 10.0


def test_non_finite_and_empty_mines() -> None:
    """NaN rows are ignored and reported; None, [] and (0, 2) mean no mines; no NaN out."""
    gen = PathGenerator(TRACK, start=PathState(0.0, 1.0, 0.0))
    out = gen.step(np.array([[np.nan, 1.0], [30.0, 0.5]]))
    assert '1 non-finite' in out.message and _finite(out)
    for m in (None, [], np.zeros((0, 2))):
        out = gen.step(m)
        assert out.nearest_mine_range_m == math.inf and _finite(out)
    with pytest.raises(GuidanceError, match='mines_xy'):
        gen.step(np.zeros((3, 3)))


def test_closing_memory_per_index() -> None:
    """A mine seen for the first time is not 'closing' (SENSOR_M.M i > 1); next step it is."""
    gen = PathGenerator(TRACK, start=PathState(0.0, 0.0, 0.0))
    m1 = np.array([[10.0, 2.0]])
    assert gen.step(m1).mines_considered == 0
    assert gen.step(m1).mines_considered == 1
    m2 = np.array([[10.0, 2.0], [12.0, -2.0]])  # new index 1: no memory yet
    assert gen.step(m2).mines_considered == 1
    assert gen.step(m2).mines_considered == 2


@pytest.mark.parametrize('mode', list(KinematicsMode))
def test_kinematics_modes_track(mode: KinematicsMode) -> None:
    """Both kinematics variants acquire the track (D -> 0) and stay finite."""
    gen = PathGenerator(TRACK, PathGeneratorParams(kinematics=mode),
                        start=PathState(0.0, 4.0, -0.5))
    outs = [gen.step(None) for _ in range(1500)]
    assert all(_finite(o) for o in outs)
    assert abs(outs[-1].cross_track_m) < 1e-3  # 90 m = 30/k of exponential decay


def test_params_validation() -> None:
    """Bad parameters raise GuidanceError naming the field."""
    with pytest.raises(GuidanceError, match='dt_s'):
        PathGeneratorParams(dt_s=0.0)
    with pytest.raises(GuidanceError, match='all_stop_range_m'):
        PathGeneratorParams(all_stop_range_m=100.0)


def test_stall_watchdog_all_stop() -> None:
    """No along-track progress for stall_timeout_s latches ALL_STOP with a clear message."""
    p = PathGeneratorParams(stall_timeout_s=5.0, stall_progress_m=5.0)
    gen = PathGenerator(TRACK, p, start=PathState(0.0, 0.0, math.pi))  # facing away
    outs = [gen.step(None) for _ in range(100)]
    stop = next(o for o in outs if o.mode is GuidanceMode.ALL_STOP)
    assert 'no progress' in stop.message
    assert 5.0 < stop.reference.t_s <= 5.0 + 2 * p.dt_s  # fires right after the timeout
