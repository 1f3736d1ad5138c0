"""metrics.json outcome, time to goal and path length ratio on the shipped planned scenarios
and on a thesis-mode run that ends FINISHED by the perpendicular test (docs/planner.md)."""
from __future__ import annotations

import math

import yaml

from auv_bringup.metrics import OUTCOMES, compute_metrics
from auv_bringup.offline import run_offline
from auv_bringup.scenario import load_scenario, scenario_from_dict
from test.support.paths import REPO



def test_planned_field_is_a_success_with_time_and_length() -> None:
    sc = load_scenario(REPO / 'scenarios' / 'planned_ten_random_mines.yaml')
    rec = run_offline(sc)
    m = compute_metrics(rec)
    assert m['outcome'] == 'success'
    assert m['min_mine_range_vehicle_m'] >= sc.path_params.avoidance.avoid_range_m
    goal = sc.track.waypoints[-1]  # type: ignore[union-attr]
    d = [math.hypot(x - goal.x_m, y - goal.y_m) for x, y in zip(rec.x_m, rec.y_m, strict=True)]
    first = next(i for i, v in enumerate(d) if v <= sc.goal_radius_m)
    assert m['time_to_goal_s'] == rec.t_s[first] - rec.t_s[0]
    # a detour: longer than the 43.1 m straight line, shorter than half again
    assert 1.0 < m['path_length_ratio'] < 1.5
    assert m['outcome'] in OUTCOMES


def test_blocked_ring_ends_blocked_and_clear() -> None:
    sc = load_scenario(REPO / 'scenarios' / 'planned_blocked_ring.yaml')
    m = compute_metrics(run_offline(sc))
    assert m['outcome'] == 'blocked'
    assert m['time_to_goal_s'] is None
    assert m['min_mine_range_vehicle_m'] >= sc.path_params.avoidance.avoid_range_m


def test_thesis_mode_finished_far_from_the_goal_is_goal_missed() -> None:
    # improved mode, a mine on the track end: the perpendicular test finishes the track while
    # avoidance holds the vehicle wide of the goal
    d = yaml.safe_load((REPO / 'scenarios' / 'V-2_single_mine.yaml').read_text())
    d['minefield'] = {'mines': [{'x': 15.24, 'y': 15.24, 'id': 0}]}
    d['goal_radius_m'] = 1.0
    d['duration_s'] = 120.0
    m = compute_metrics(run_offline(scenario_from_dict(d)))
    assert m['outcome'] == 'goal_missed'
