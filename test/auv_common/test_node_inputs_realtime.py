"""Issue 11 items 5 and 10, issue 12 item 3: every input check in real time (fault, then fix).

Before: the real-time plant applied commands with wrong frames, out-of-range values and past
or future stamps without a diagnostic, and applied a burst of commands stamped up to 2.8 s old
after a link outage; the autopilot computed from future and stale odometry; 1e300 passed;
2000 contacts were taken (and latched ALL_STOP downstream); invalid odometry triggered 1351
SAFE commands in 7 s. Only reliable odometry publishers were matched, and frames were fixed.
Callbacks are called directly (node state and publishers recorded); the QoS test goes
through DDS.
"""
from __future__ import annotations

import math
import time

import pytest
from nav_msgs.msg import Odometry
from test.support.node_harness import (
    Graph,
    recording,
    rejected_fields,
    status_value,
    topic_overrides,
    unique_topics,
)
from test.auv_autopilot.test_node_autopilot import (  # noqa: F401
    ACTIVE,
    SAFE,
    SAFE_STATE,
    as_command,
    make_autopilot,
    odometry,
    reference,
)
from test.auv_dynamics.test_node_plant import CRUISE, command_msg, make_plant  # noqa: F401

from auv_dynamics.plant import ActuatorCommand, VehicleState
from auv_dynamics.plant_node import PlantNode
from auv_common.ros.qos import QOS_SENSOR, QOS_STREAM
from auv_dynamics.odometry import odometry_from_state
from auv_common.message_rules import MAX_CONTACTS
from auv_msgs.msg import SonarDetection, SonarDetections
from auv_sonar_sim.localization_node import LocalizationNode
from auv_sonar_sim.sonar_node import SonarNode

pytestmark = pytest.mark.usefixtures('rclpy_context')

TURN = ActuatorCommand(rpm=300.0, bow_rudder_rad=0.3, stern_rudder_rad=-0.3)


def test_plant_realtime_rejects_frames_ranges_and_stamps(make_plant) -> None:  # noqa: F811
    # every rejection published (no throttle): each diagnostic names its message's field
    c = make_plant(lockstep=False, **{'watchdog.safe_rpm': 30.0, 'diagnostics.throttle_s': 0.0})
    safe = ActuatorCommand(30.0, 0.0, 0.0)

    def now() -> int:
        return c.node.get_clock().now().nanoseconds

    def send(cmd: ActuatorCommand, stamp: int, frame: str = 'base_link_frd') -> ActuatorCommand:
        msg = command_msg(cmd, stamp)
        msg.header.frame_id = frame
        c.node._on_command(msg)
        c.node._realtime_tick()
        return c.steps[-1][1]

    assert send(CRUISE, now()) == CRUISE
    assert send(CRUISE, now(), frame='odom') == safe
    assert send(ActuatorCommand(600.0, 0.0, 0.0), now()) == safe
    assert send(ActuatorCommand(-1.0, 0.0, 0.0), now()) == safe
    assert send(ActuatorCommand(300.0, 1.0, 0.0), now()) == safe
    assert send(CRUISE, now()) == CRUISE
    assert send(TURN, now() + 2 * 10**9) == CRUISE  # from the future: dropped
    assert send(TURN, now() - 2 * 10**9) == CRUISE  # too old: dropped
    t = now()
    assert send(CRUISE, t) == CRUISE
    assert send(TURN, t - 10**6) == CRUISE  # older than the last applied: dropped
    assert rejected_fields(c.diagnostics) == [
        {'header.frame_id'}, {'propeller_rpm'}, {'propeller_rpm'}, {'bow_rudder_rad'},
        {'header.stamp'}, {'header.stamp'}, {'header.stamp'}]
    assert all(math.isfinite(v) for v in c.node._plant.state.as_array())


def test_plant_burst_of_old_commands_after_an_outage_is_not_applied(make_plant) -> None:  # noqa: F811
    c = make_plant(lockstep=False, **{'watchdog.timeout_s': 0.3})
    safe = ActuatorCommand(0.0, 0.0, 0.0)
    clock = c.node.get_clock()
    stamps = []
    for _ in range(3):  # commands at 10 Hz, then an outage of 0.5 s
        stamps.append(clock.now().nanoseconds)
        c.node._on_command(command_msg(CRUISE, stamps[-1]))
        c.node._realtime_tick()
        time.sleep(0.1)
    time.sleep(0.4)
    c.node._realtime_tick()
    assert c.steps[-1][1] == safe
    assert c.node._watchdog_trips == 1
    for k in range(8):  # the queued burst arrives: stamped 0.5 .. 0.9 s ago (> timeout)
        c.node._on_command(command_msg(TURN, stamps[-1] - k * 10**8 + 10**8))
        c.node._realtime_tick()
    assert all(cmd == safe for _, cmd in c.steps[-8:])  # none of the burst applied
    assert c.node.rejected_count == 8  # each counted; diagnostics throttled per field
    assert rejected_fields(c.diagnostics)[-1:] == [{'header.stamp'}]
    c.node._on_command(command_msg(CRUISE, clock.now().nanoseconds))  # fresh: applied
    c.node._realtime_tick()
    assert c.steps[-1][1] == CRUISE


def test_autopilot_never_computes_from_future_stale_or_absurd_odometry(make_autopilot) -> None:  # noqa: F811
    c = make_autopilot(lockstep=False, **{'stale.safe_after_s': 5.0,
                                          'diagnostics.throttle_s': 0.0})  # every rejection
    clock = c.node.get_clock()
    c.node._on_reference(reference(clock.now().nanoseconds, x_m=0.0))
    t = clock.now().nanoseconds
    c.node._on_odometry(odometry(t))
    assert c.statuses[-1].state == ACTIVE
    cases = [odometry(t + 5 * 10**9), odometry(t - 10**6), odometry(clock.now().nanoseconds)]
    cases[2].pose.pose.position.x = 1e300
    for odom in cases:
        c.node._invalid_safe_wall = -math.inf
        c.node._on_odometry(odom)
        assert c.statuses[-1].state == SAFE_STATE
        assert as_command(c.commands[-1]) == SAFE
    assert rejected_fields(c.diagnostics)[-3:] == [
        {'odometry.header.stamp'}, {'odometry.header.stamp'}, {'odometry.pose.pose.position.x'}]
    c.node._on_odometry(odometry(clock.now().nanoseconds))
    assert c.statuses[-1].state == ACTIVE


def test_autopilot_answers_invalid_odometry_at_the_control_rate(make_autopilot) -> None:  # noqa: F811
    c = make_autopilot(lockstep=False)  # stale.check_period_s = 0.1 s
    clock = c.node.get_clock()
    t0, n = time.monotonic(), 0
    while time.monotonic() - t0 < 0.6:  # a flood: hundreds of invalid odometry in 0.6 s
        odom = odometry(clock.now().nanoseconds)
        odom.twist.twist.linear.x = math.nan
        c.node._on_odometry(odom)
        n += 1
    elapsed = time.monotonic() - t0
    assert n > 100
    assert c.node.rejected_count == n  # each one rejected and counted
    assert 1 <= len(c.commands) <= elapsed / 0.1 + 1
    assert all(as_command(m) == SAFE for m in c.commands)


def _localization(**params: object) -> tuple[LocalizationNode, list, list]:
    node = LocalizationNode(parameter_overrides=topic_overrides(
        unique_topics('odometry', 'detections', 'estimates', 'diagnostics'), params))
    out: list = []
    diags: list = []
    node._pub.publish = recording(node._pub.publish, out.append)
    node._guard._pub.publish = recording(node._guard._pub.publish,
                                         lambda m: diags.extend(m.status))
    return node, out, diags


def _scan(stamp_ns: int, n: int) -> SonarDetections:
    msg = SonarDetections()
    msg.header.stamp = odometry(stamp_ns).header.stamp
    msg.header.frame_id = 'base_link_frd'
    msg.range_max_m = 15.24
    msg.detections = [SonarDetection(range_m=5.0 + 0.001 * i, bearing_rad=0.1) for i in range(n)]
    return msg


def test_localization_caps_contacts_per_message() -> None:
    node, out, diags = _localization()
    try:
        node._on_odometry(odometry(0))
        node._on_detections(_scan(0, 2000))
        assert not out
        assert [status_value(s, 'field') for s in diags] == ['detections']
        node._on_detections(_scan(0, MAX_CONTACTS))  # at the cap: used
        assert len(out) == 1
        assert stamp_value(out[0]) == 0
        bad = _scan(10**8, 1)
        bad.detections[0].range_m = 1e300
        node._on_odometry(odometry(10**8))
        node._on_detections(bad)
        assert len(out) == 1
        assert status_value(diags[-1], 'field') == 'detections[0].range_m'
    finally:
        node.destroy_node()


def stamp_value(msg: object) -> int:
    stamp = msg.header.stamp  # type: ignore[attr-defined]
    return int(stamp.sec) * 10**9 + int(stamp.nanosec)


def test_best_effort_odometry_is_matched_and_used_in_real_time() -> None:
    topics = unique_topics('odometry', 'detections', 'diagnostics')
    rt = SonarNode(parameter_overrides=topic_overrides(topics, {
        'lockstep': False, 'mines.x_m': [5.0], 'mines.y_m': [0.0],
        'sonar.closing_only': False}))
    lockstep_topics = unique_topics('odometry', 'detections', 'diagnostics')
    ls = SonarNode(parameter_overrides=topic_overrides(lockstep_topics, {}))  # auto: reliable
    g = Graph(rt, ls)
    got: list = []
    g.tester.create_subscription(SonarDetections, topics['detections'], got.append, QOS_STREAM)
    pub = g.tester.create_publisher(Odometry, topics['odometry'], QOS_SENSOR)
    pub_ls = g.tester.create_publisher(Odometry, lockstep_topics['odometry'], QOS_SENSOR)
    try:
        assert g.spin_until(lambda: pub.get_subscription_count() == 1, 5.0)
        stamps = []
        for i in range(5):
            stamps.append(g.tester.get_clock().now().nanoseconds)
            pub.publish(odometry_from_state(VehicleState(0.0, 0.6, 0.0, 0.0, 0.0, 0.1 * i, 0.0),
                                            stamps[-1]))
            g.spin_for(0.05)
        assert g.spin_until(lambda: len(got) >= 4, 3.0)
        assert {stamp_value(m) for m in got} <= set(stamps)
        assert all(len(m.detections) == 1 for m in got)  # the data was used: the mine seen
        # a reliable (lockstep) reader does not match a best-effort writer
        g.spin_for(0.5)
        assert pub_ls.get_subscription_count() == 0
    finally:
        g.close()


def test_frame_parameters_are_checked_and_written() -> None:
    frames = {'frame.map': 'world_ned', 'frame.base_link': 'auv2_frd'}
    topics = unique_topics('odometry', 'detections', 'diagnostics')
    sonar = SonarNode(parameter_overrides=topic_overrides(topics, frames))
    plant = PlantNode(parameter_overrides=topic_overrides(
        unique_topics('odometry', 'command', 'diagnostics', 'clock'),
        {**frames, 'lockstep.min_subscribers': 0}))
    out: list = []
    diags: list = []
    sonar._pub.publish = recording(sonar._pub.publish, out.append)
    sonar._guard._pub.publish = recording(sonar._guard._pub.publish,
                                          lambda m: diags.extend(m.status))
    odom: list = []
    plant_diags: list = []
    plant._odom_pub.publish = recording(plant._odom_pub.publish, odom.append)
    plant._diag_pub.publish = recording(plant._diag_pub.publish,
                                        lambda m: plant_diags.extend(m.status))
    try:
        plant._lockstep_tick()
        assert (odom[0].header.frame_id, odom[0].child_frame_id) == ('world_ned', 'auv2_frd')
        default = odometry(0)  # map_ned: now the wrong frame
        sonar._on_odometry(default)
        assert not out
        assert status_value(diags[-1], 'field') == 'header.frame_id'
        sonar._on_odometry(odom[0])
        assert len(out) == 1
        assert out[0].header.frame_id == 'auv2_frd'
        cmd = command_msg(CRUISE, 0)  # base_link_frd: rejected by this plant, safe applied
        plant._on_command(cmd)
        assert [status_value(s, 'field') for s in plant_diags] == ['header.frame_id']
    finally:
        sonar.destroy_node()
        plant.destroy_node()
