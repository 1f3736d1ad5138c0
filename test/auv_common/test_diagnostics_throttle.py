"""Rejected-input diagnostics are throttled per field (``diagnostics.throttle_s``, 0.5 s).

A flood of bad messages must not become a flood of diagnostics: the ``sonar`` node (the
shared :class:`auv_common.ros.input_guard.InputGuard`) receives about 500 bad odometry messages
in about 1 s over DDS; it publishes a handful of diagnostics, the last one carrying the count
of every rejection that arrived, and the first rejection of another field at once. The same
reject path serves the plant and the autopilot (called directly here).
"""
from __future__ import annotations

import math
import time

import pytest
from rclpy.parameter import Parameter

from auv_dynamics.plant import VehicleState
from auv_dynamics.odometry import odometry_from_state
from auv_common.units import seconds_to_ns
from auv_sonar_sim.sonar_node import SonarNode
from nav_msgs.msg import Odometry
from test.support.node_harness import rejected_fields, status_value
from test.auv_autopilot.test_node_autopilot import (  # noqa: F401 (fixture)
    make_autopilot, odometry)
from test.auv_sonar_sim.test_node_sonar import make_harness  # noqa: F401 (fixture)

pytestmark = pytest.mark.usefixtures('rclpy_context')

N_FLOOD = 500


def bad_odometry(k: int) -> Odometry:
    state = VehicleState(t_s=0.1 * k, u_m_s=1.0, v_m_s=0.0, r_rad_s=0.0, psi_rad=0.0,
                         x_m=0.0, y_m=0.0)
    msg = odometry_from_state(state, seconds_to_ns(0.1 * k))
    msg.pose.pose.position.x = math.nan
    return msg


def test_flood_of_bad_odometry_gives_few_diagnostics_with_the_count(make_harness) -> None:  # noqa: F811
    h = make_harness()
    t0 = time.monotonic()
    for k in range(N_FLOOD):  # about 1 s: 2 ms apart, the node spinning in between
        h.pubs['odometry'].publish(bad_odometry(k))
        h.executor.spin_once(timeout_sec=0.0)
        while time.monotonic() < t0 + (k + 1) * 0.002:
            h.executor.spin_once(timeout_sec=0.001)
    flood_s = time.monotonic() - t0

    def reports() -> list:
        return [d for d in h.diagnostics if d.name == 'sonar: rejected input']

    # the suppressed rejections are reported by the timer within two throttle periods
    h.spin_until(lambda: bool(reports()) and status_value(reports()[-1], 'rejected_count')
                 == str(h.node.rejected_count), 3.0)
    h.spin_for(0.6)  # nothing more comes: every rejection was reported
    rejected = h.node.rejected_count
    assert rejected >= N_FLOOD // 2  # most arrived (the stream QoS may drop a few)
    assert not h.outputs
    got = reports()
    print(f'{rejected} rejected in {flood_s:.2f} s -> {len(got)} diagnostics')
    # 0.5 s throttle: at once, then at most one per period, then the timer's (a loaded
    # machine may stretch the flood beyond 1 s: one more per extra period)
    assert 2 <= len(got) <= max(5, math.ceil(flood_s / 0.5) + 2), \
        [status_value(d, 'rejected_count') for d in got]
    assert {status_value(d, 'field') for d in got} == {'pose.pose.position.x'}
    assert status_value(got[0], 'rejected_count') == '1'  # the first at once
    assert status_value(got[-1], 'rejected_count') == str(rejected)
    assert status_value(got[-1], 'field_count') == str(rejected)
    # another field is not held back by the throttled one: published at once
    other = bad_odometry(N_FLOOD)
    other.pose.pose.position.x = 0.0
    other.header.frame_id = 'odom'
    h.pubs['odometry'].publish(other)
    assert h.spin_until(lambda: rejected_fields(h.diagnostics)[-1:] == [{'header.frame_id'}])


def test_throttle_zero_publishes_every_rejection(make_harness) -> None:  # noqa: F811
    h = make_harness(**{'diagnostics.throttle_s': 0.0})
    for k in range(5):
        h.pubs['odometry'].publish(bad_odometry(k))
    assert h.spin_until(lambda: len(h.diagnostics) == 5)
    assert [status_value(d, 'rejected_count') for d in h.diagnostics] == \
        ['1', '2', '3', '4', '5']


def test_negative_throttle_is_refused() -> None:
    with pytest.raises(ValueError, match=r'diagnostics\.throttle_s must be >= 0'):
        SonarNode(parameter_overrides=[Parameter('diagnostics.throttle_s', value=-1.0)])


def test_autopilot_flood_counts_every_rejection(make_autopilot) -> None:  # noqa: F811
    c = make_autopilot(lockstep=False)
    clock = c.node.get_clock()
    for _ in range(N_FLOOD):  # direct calls: far faster than the 0.5 s throttle
        odom = odometry(clock.now().nanoseconds)
        odom.twist.twist.linear.x = math.nan
        c.node._on_odometry(odom)
    reports = [d for d in c.diagnostics if 'rejected input' in d.message]
    assert c.node.rejected_count == N_FLOOD
    assert 1 <= len(reports) <= 5  # the first at once; later ones at most every 0.5 s
    assert status_value(reports[0], 'field') == 'odometry.twist.twist.linear.x'
