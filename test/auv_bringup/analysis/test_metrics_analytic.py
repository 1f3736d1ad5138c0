"""compute_metrics on hand-made records with analytically known answers."""
from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from auv_bringup.analysis.metrics import (METRIC_KEYS, compute_metrics, match_mines,
                                 point_polyline_distance, write_metrics)
from auv_bringup.analysis.mission_record import MissionRecord

LIMIT = math.radians(25.0)
EXACT = 1e-12  # float64 arithmetic on O(100 m) quantities


def straight(n: int = 101, **fields: object) -> MissionRecord:
    """Desired path x = 0..(n-1) m north along y = 0 at 1 m/s, vehicle on it unless changed."""
    t = np.arange(n, dtype=float)
    arrays: dict[str, object] = dict(
        t_s=t, x_m=t.copy(), y_m=np.zeros(n), psi_rad=np.zeros(n), u_m_s=np.ones(n),
        v_m_s=np.zeros(n), r_rad_s=np.zeros(n), ref_heading_rad=np.zeros(n), ref_x_m=t,
        ref_y_m=np.zeros(n), ref_speed_m_s=np.ones(n), curvature_per_m=np.zeros(n),
        dkds_per_m2=np.zeros(n), dkds_path_per_m2=np.zeros(n), dkds_avoid_per_m2=np.zeros(n),
        arc_length_m=t, nearest_mine_range_m=np.full(n, np.inf), leg_index=np.zeros(n, int),
        waypoints_reached=np.zeros(n, int), mode=np.zeros(n, int), rpm=np.full(n, 300.0),
        bow_rudder_rad=np.zeros(n), stern_rudder_rad=np.zeros(n))
    meta = fields.pop('meta', None)
    arrays.update(fields)
    return MissionRecord.from_arrays(arrays, meta=meta)  # type: ignore[arg-type]


def test_constant_lateral_offset_is_the_cross_track_and_position_error():
    m = compute_metrics(straight(y_m=np.ones(101)))
    assert m['cross_track_error_max_m'] == pytest.approx(1.0, abs=EXACT)
    assert m['cross_track_error_rms_m'] == pytest.approx(1.0, abs=EXACT)
    assert m['position_error_max_m'] == pytest.approx(1.0, abs=EXACT)
    assert m['position_error_rms_m'] == pytest.approx(1.0, abs=EXACT)


def test_along_track_lag_is_position_error_but_not_cross_track():
    """The vehicle 2 m behind its desired point, on the path line."""
    n = 101
    m = compute_metrics(straight(x_m=np.arange(n) - 2.0))
    assert m['position_error_max_m'] == pytest.approx(2.0, abs=EXACT)
    # rows 0 and 1 lie before the path start (0, 0): distances 2 and 1, the rest 0
    assert m['cross_track_error_max_m'] == pytest.approx(2.0, abs=EXACT)
    assert m['cross_track_error_rms_m'] == pytest.approx(math.sqrt(5.0 / n), abs=EXACT)


def test_circle_tracking_errors_match_the_geometry():
    """Thesis Fig. III-5 case: desired circle R = 20 m, vehicle on R + 1 lagging by 0.1 rad."""
    r_path, lag, n = 20.0, 0.1, 2000
    theta = np.linspace(0.0, 2.0 * np.pi, n)
    th_v = theta - lag
    rec = straight(n, ref_x_m=r_path * np.sin(theta), ref_y_m=r_path * (1 - np.cos(theta)),
                   x_m=(r_path + 1) * np.sin(th_v), y_m=r_path - (r_path + 1) * np.cos(th_v),
                   ref_heading_rad=theta, psi_rad=th_v,
                   curvature_per_m=np.full(n, 1.0 / r_path))
    m = compute_metrics(rec)
    chord = math.sqrt(r_path**2 + (r_path + 1)**2 - 2 * r_path * (r_path + 1) * math.cos(lag))
    assert m['position_error_max_m'] == pytest.approx(chord, abs=1e-9)  # trig round-off
    # the polyline's chords sag inside the circle by R (1 - cos(dtheta / 2)) ~ 2e-5 m
    sag = r_path * (1 - math.cos(np.pi / (n - 1)))
    assert 1.0 - 1e-9 <= m['cross_track_error_rms_m'] <= 1.0 + sag + 1e-9
    assert m['heading_error_max_rad'] == pytest.approx(lag, abs=1e-12)
    assert m['path_curvature_max_per_m'] == pytest.approx(0.05, abs=EXACT)


def test_heading_error_is_wrapped():
    rec = straight(3, psi_rad=np.full(3, math.pi - 0.01), ref_heading_rad=np.full(3, -math.pi))
    assert compute_metrics(rec)['heading_error_max_rad'] == pytest.approx(0.01, abs=1e-12)


def test_mine_ranges_use_the_path_segments_and_the_avoid_range():
    """Mine at (50.5, 3): between two path samples, 3 m from the path, 2 m from the vehicle."""
    rec = straight(y_m=np.ones(101), truth_mines_xy_m=[[50.5, 3.0], [10.0, -7.0]],
                   meta={'avoid_range_m': 2.5})
    m = compute_metrics(rec)
    assert m['min_mine_range_path_m'] == pytest.approx(3.0, abs=EXACT)
    assert m['min_mine_range_vehicle_m'] == pytest.approx(2.0, abs=EXACT)
    assert m['avoid_range_m'] == 2.5
    assert m['avoid_range_violated'] is False
    assert m['avoid_range_violated_vehicle'] is True


def test_without_mines_the_mine_metrics_are_null_and_json_has_no_nan(tmp_path):
    m = compute_metrics(straight(truth_mines_xy_m=np.zeros((0, 2))))
    assert m['min_mine_range_path_m'] is None and m['avoid_range_violated'] is None
    assert m['mines_total'] == 0 and m['mines_detected'] == 0
    assert m['localization_error_rms_m'] is None and m['wall_time_s'] is None
    assert compute_metrics(straight())['mines_total'] is None  # no ground truth at all
    path = write_metrics(tmp_path / 'm' / 'metrics.json', m)
    back = json.loads(path.read_text(), parse_constant=pytest.fail)
    assert tuple(back) == METRIC_KEYS and back == m


def test_saturation_fractions_from_the_limits():
    n = 100
    bow, stern, rpm = np.zeros(n), np.zeros(n), np.full(n, 300.0)
    bow[:10] = LIMIT  # rows 0..9
    stern[5:20] = -LIMIT  # rows 5..19: together 20 rows with a rudder at its limit
    rpm[50:70] = 500.0
    rpm[95:] = 0.0  # the lower RPM limit counts too
    rec = straight(n, bow_rudder_rad=bow, stern_rudder_rad=stern, rpm=rpm,
                   meta={'rudder_limit_rad': LIMIT, 'rpm_max': 500.0})
    m = compute_metrics(rec)
    assert m['rudder_saturation_fraction'] == pytest.approx(0.20, abs=EXACT)
    assert m['rpm_saturation_fraction'] == pytest.approx(0.25, abs=EXACT)


def test_saturation_fractions_fall_back_to_the_status_flags():
    sat = np.zeros((10, 3), bool)
    sat[:3, 1] = True
    sat[2:4, 2] = True
    sat[9, 0] = True
    m = compute_metrics(straight(10, saturated=sat))
    assert m['rudder_saturation_fraction'] == pytest.approx(0.4, abs=EXACT)
    assert m['rpm_saturation_fraction'] == pytest.approx(0.1, abs=EXACT)


def test_mines_detected_is_a_one_to_one_match_within_the_gate():
    truth = [[0.0, 0.0], [20.0, 0.0], [40.0, 0.0]]
    est = [[0.5, 0.0], [20.0, 1.0], [0.0, 1.5], [45.0, 0.0]]  # 3rd: second hit on mine 0
    rec = straight(truth_mines_xy_m=truth, mine_estimates_xy_m=est,
                   mine_estimate_counts=[5, 4, 1, 2])
    m = compute_metrics(rec, match_gate_m=2.0)
    assert (m['mines_total'], m['mines_detected']) == (3, 2)
    assert m['localization_error_max_m'] == pytest.approx(1.0, abs=EXACT)
    assert m['localization_error_rms_m'] == pytest.approx(math.sqrt((0.25 + 1.0) / 2), abs=EXACT)
    assert match_mines(truth, est, gate_m=2.0) == [(0, 0, 0.5), (1, 1, 1.0)]


def test_goal_waypoints_and_times():
    wps = [[0.0, 0.0], [102.0, 0.0]]
    reached = straight(meta={'waypoints_xy_m': wps, 'goal_radius_m': 3.0, 'wall_time_s': 4.0},
                       waypoints_reached=np.r_[np.zeros(60, int), np.ones(41, int)])
    m = compute_metrics(reached)
    assert m['goal_reached'] is True  # closest approach 2 m <= 3 m
    assert m['waypoints_reached'] == 1
    assert m['sim_time_s'] == 100.0 and m['wall_time_s'] == 4.0
    assert m['real_time_factor'] == pytest.approx(25.0, abs=EXACT)
    assert compute_metrics(reached, 50.0)['real_time_factor'] == pytest.approx(2.0, abs=EXACT)
    short = straight(meta={'waypoints_xy_m': [[0.0, 0.0], [104.0, 0.0]], 'goal_radius_m': 3.0})
    assert compute_metrics(short)['goal_reached'] is False  # closest approach 4 m
    by_mode = straight(mode=np.r_[np.zeros(100, int), [2]])  # no track: FINISHED mode
    assert compute_metrics(by_mode)['goal_reached'] is True


def test_point_polyline_distance_against_dense_sampling():
    rng = np.random.default_rng(7)
    poly = rng.uniform(-10, 10, size=(12, 2))
    pts = rng.uniform(-12, 12, size=(200, 2))
    dense = np.concatenate([np.linspace(a, b, 2001) for a, b in itertools.pairwise(poly)])
    brute = np.hypot(*(pts[:, None] - dense[None]).transpose(2, 0, 1)).min(axis=1)
    exact = point_polyline_distance(pts, poly)
    assert (exact <= brute + 1e-12).all()  # the exact nearest point is never farther
    # dense samples are <= (longest segment) / 2000 apart: at most half that farther
    spacing = np.hypot(*np.diff(poly, axis=0).T).max() / 2000
    assert np.max(brute - exact) <= 0.5 * spacing + 1e-12


def test_point_polyline_distance_pruned_equals_every_segment():
    """The block-pruned search gives the floats of the distance to every segment, bit for bit
    (long random-walk paths, points near and far, repeated vertices, large offsets)."""
    from auv_bringup.analysis.metrics import _segment_d2, _segments
    rng = np.random.default_rng(11)
    for trial in range(40):
        n = int(rng.integers(130, 1600))
        poly = np.cumsum(rng.normal(size=(n, 2)) * rng.choice([0.01, 0.3, 5.0]), axis=0)
        poly += rng.choice([0.0, 1e4])
        poly[rng.integers(0, n, 5)] = poly[rng.integers(0, n, 5)]  # jumps and repeats
        pts = poly[rng.integers(0, n, 300)] + rng.normal(size=(300, 2)) * rng.choice(
            [0.001, 1.0, 30.0])
        every = np.sqrt(_segment_d2(pts, *_segments(poly)).min(axis=1))
        assert np.array_equal(point_polyline_distance(pts, poly), every), trial
