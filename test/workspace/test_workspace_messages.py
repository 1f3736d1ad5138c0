"""auv_msgs: a custom message crosses processes and round-trips through rclpy.serialization."""
from __future__ import annotations

import sys
import textwrap

import pytest
from auv_msgs.msg import (
    ActuatorCommand, GuidanceReference, MineEstimate, MineEstimates, SlidingModeStatus,
    SonarDetection, SonarDetections)
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message

from auv_common.ros.qos import QOS_STREAM
from test.support.ros2_run import spin_until


def _samples() -> list[object]:
    est = MineEstimates()
    est.mines = [MineEstimate(id=3, x_m=1.5, y_m=-2.25, covariance_m2=[0.1, 0.01, 0.01, 0.2],
                              detection_count=7)]
    det = SonarDetections(range_max_m=15.24)
    det.detections = [SonarDetection(range_m=10.0, bearing_rad=-0.5)]
    status = SlidingModeStatus(sigma=[0.1, -0.2, 0.3], saturated=[False, True, False],
                               state=SlidingModeStatus.STATE_HOLD)
    ref = GuidanceReference(heading_rad=0.7, x_m=1.0, curvature_per_m=0.16,
                            dkds_avoid_per_m2=-0.02, leg_index=2,
                            mode=GuidanceReference.MODE_AVOIDING)
    return [ActuatorCommand(propeller_rpm=412.5, bow_rudder_rad=0.25, stern_rudder_rad=-0.1),
            ref, det, est, status]


@pytest.mark.parametrize('msg', _samples(), ids=lambda m: type(m).__name__)
def test_serialization_round_trip(msg) -> None:  # type: ignore[no-untyped-def]
    data = serialize_message(msg)
    assert deserialize_message(data, type(msg)) == msg


@pytest.mark.usefixtures('rclpy_context')
def test_custom_message_between_processes(procs) -> None:  # type: ignore[no-untyped-def]
    script = textwrap.dedent("""
        import rclpy, time
        from rclpy.node import Node
        from auv_msgs.msg import ActuatorCommand
        from auv_common.ros.qos import QOS_STREAM
        rclpy.init()
        node = Node('talker')
        pub = node.create_publisher(ActuatorCommand, '/test/cmd', QOS_STREAM)
        end = time.monotonic() + 20
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        for i in range(5):
            pub.publish(ActuatorCommand(propeller_rpm=100.0 + i, bow_rudder_rad=0.01 * i))
        end = time.monotonic() + 2
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        node.destroy_node()
        rclpy.try_shutdown()
    """)
    node = Node('listener')
    got: list[ActuatorCommand] = []
    node.create_subscription(ActuatorCommand, '/test/cmd', got.append, QOS_STREAM)
    procs.start('talker', [sys.executable, '-c', script], deadline_s=30)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        assert spin_until(ex, lambda: len(got) >= 5, timeout_s=20), procs.procs[0].output()
    finally:
        ex.remove_node(node)
        node.destroy_node()
    assert [m.propeller_rpm for m in got] == [100.0, 101.0, 102.0, 103.0, 104.0]
    assert [m.bow_rudder_rad for m in got] == [0.0, 0.01, 0.02, 0.03, 0.04]
