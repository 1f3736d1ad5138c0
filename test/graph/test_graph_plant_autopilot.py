"""Plant and autopilot as separate processes in lockstep equal the in-process cores.

The test node plays the path generator: it answers odometry k with reference k of a
prescribed-curvature path (thesis figure III-2). The plant and the autopilot run as their
installed `ros2 run` executables.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from auv_msgs.msg import ActuatorCommand, GuidanceReference
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from auv_autopilot.sliding_mode import SlidingModeController
from auv_common.frames import heading_through_quaternion
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import Plant, VehicleState
from auv_common.ros.qos import QOS_STREAM
from auv_common.topics import TOPICS
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns
from auv_common.units import ft
from auv_guidance.kinematics import PathState
from auv_guidance.profiles import CurvatureProfile, ProfileKind, generate_references
from test.support.ros2_run import ros2_run_path, ros_args, spin_until

STEPS = 150  # 15 s of the III-2 path: long enough for the rudders to work, short for CI
U0 = ft(2.0)


def _references():  # type: ignore[no-untyped-def]
    profile = CurvatureProfile(kind=ProfileKind.SINUSOID, amplitude_per_m=0.0375 / ft(1.0),
                               wavelength_m=ft(40.0))
    return generate_references(profile, start=PathState(0.0, 0.0, 0.0), speed_m_s=U0,
                               dt_s=0.1, duration_s=STEPS * 0.1)


def _offline(refs) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The same loop in one process, the heading read back through the odometry quaternion."""
    p = VehicleParams.from_thesis()
    plant = Plant(p, state0=VehicleState(0.0, U0, 0.0, 0.0, 0.0, ft(0.1), ft(0.1)))
    ctrl = SlidingModeController(p)
    states = []
    for ref in refs[:STEPS]:
        s = plant.state
        x = s.as_array()
        x[3] = heading_through_quaternion(s.psi_rad)
        states.append(s.as_array())
        out = ctrl.compute(x, ref.yd(), ref.yd_dot(), ref.yd_ddot())
        plant.step(out.command, 0.1)
    return np.array(states)


def _to_msg(ref, stamp_ns: int) -> GuidanceReference:  # type: ignore[no-untyped-def]
    m = GuidanceReference()
    m.header.stamp = ns_to_stamp(stamp_ns)
    m.header.frame_id = 'map_ned'
    for name in ('heading_rad', 'x_m', 'y_m', 'heading_rate_rad_s', 'x_rate_m_s', 'y_rate_m_s',
                 'heading_accel_rad_s2', 'x_accel_m_s2', 'y_accel_m_s2', 'speed_m_s',
                 'curvature_per_m', 'dkds_per_m2', 'arc_length_m'):
        setattr(m, name, float(getattr(ref, name)))
    return m


@pytest.mark.usefixtures('rclpy_context')
def test_lockstep_graph_equals_offline_core(procs) -> None:  # type: ignore[no-untyped-def]
    refs = _references()
    common = {'lockstep': True}
    procs.start('plant', [str(ros2_run_path('auv_dynamics', 'plant')), *ros_args({
        **common, 'initial.x_m': ft(0.1), 'initial.y_m': ft(0.1), 'initial.u_m_s': U0,
        'duration_s': STEPS * 0.1, 'lockstep.min_subscribers': 2})], deadline_s=60)
    procs.start('autopilot', [str(ros2_run_path('auv_autopilot', 'autopilot')),
                             *ros_args(common)], deadline_s=60)

    node = Node('test_path_generator')
    states: dict[int, np.ndarray] = {}
    commands: dict[int, ActuatorCommand] = {}
    ref_pub = node.create_publisher(GuidanceReference, TOPICS['reference'], QOS_STREAM)

    def on_odom(msg: Odometry) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        k = round(stamp / 1e8)
        q, tw, p = msg.pose.pose.orientation, msg.twist.twist, msg.pose.pose.position
        psi = 2.0 * math.atan2(q.z, q.w)
        states[k] = np.array([tw.linear.x, tw.linear.y, tw.angular.z,
                              (psi + math.pi) % (2 * math.pi) - math.pi, p.x, p.y])
        if k < STEPS:
            ref_pub.publish(_to_msg(refs[k], stamp))

    node.create_subscription(Odometry, TOPICS['odometry'], on_odom, QOS_STREAM)
    node.create_subscription(ActuatorCommand, TOPICS['command'],
                             lambda m: commands.__setitem__(round(stamp_to_ns(m.header.stamp)
                                                                  / 1e8), m), QOS_STREAM)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        ok = spin_until(ex, lambda: len(states) >= STEPS + 1, timeout_s=45)
        assert ok, (f'lockstep stalled after {len(states)} steps; plant log:\n'
                    f'{procs.procs[0].output()[-2000:]}\nautopilot log:\n'
                    f'{procs.procs[1].output()[-2000:]}')
    finally:
        ex.remove_node(node)
        node.destroy_node()
    graph = np.array([states[k] for k in range(STEPS)])
    offline = _offline(refs)
    # Same inputs, same float operations in the same order: bit-identical up to the heading,
    # which this test reads back from the quaternion with its own formula (1e-12 rad).
    np.testing.assert_array_equal(graph[:, [0, 1, 2, 4, 5]], offline[:, [0, 1, 2, 4, 5]])
    np.testing.assert_allclose(graph[:, 3], offline[:, 3], rtol=0, atol=1e-12)
    # and the vehicle really was steered: the rudders moved
    assert max(abs(c.bow_rudder_rad) for c in commands.values()) > math.radians(1.0)
