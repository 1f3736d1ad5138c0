"""Issue 11 faults 1-3: one message with a bad stamp must not sink a mission (fault, then fix).

1. A command stamped 1000 s (and odometry stamped 1000 s) injected into a lockstep mission used
   to end the run early with exit 0 (31 of 121 steps with the injection at 3 s) (the runner
   took it as the last command): the mission now
   runs to its end and its trajectory equals the offline run, bit for bit.
2. A NaN command stamped in the future to the real-time bridge used to become the bridge's
   expected stamp, so every later honest command counted as ``unexpected_stamps``: it is now
   dropped (``future_stamps``) and the honest commands keep control.
3. One odometry message stamped 0.9 s ahead made sonar, localization and path_generator reject
   real input as stale for 0.9-3 s: it no longer does, and a message far in the future is
   dropped and counted with a diagnostic naming ``header.stamp``.
"""
from __future__ import annotations

import math
import threading
import time
import uuid
from pathlib import Path

import numpy as np
import rclpy
import yaml
from nav_msgs.msg import Odometry
from test.support.node_harness import Graph, status_value, topic_overrides, unique_topics
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from test.auv_bridge.test_bridge_node import (  # noqa: F401  (fixture)
    KEY, STEP_NS, Harness, harness)
from test.support.bridge import realtime_bridge

from auv_bridge.protocol import CommandMessage, StateMessage
from auv_bridge.security import Sender
from auv_bringup.bags.bag_io import read_mission
from auv_bringup.mission.runner import run_mission
from auv_bringup.engine.offline import mission_rows, run_offline
from auv_bringup.scenario.loader import scenario_from_dict
from auv_dynamics.plant import VehicleState
from auv_common.frames import FRAME_BODY
from auv_common.ros.qos import QOS_STREAM
from auv_common.topics import TOPICS
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns
from auv_dynamics.odometry import odometry_from_state
from auv_guidance.path_generator_node import PathGeneratorNode
from auv_msgs.msg import ActuatorCommand as CommandMsg
from auv_msgs.msg import GuidanceReference, MineEstimates, SonarDetections
from auv_sonar_sim.localization_node import LocalizationNode
from auv_sonar_sim.sonar_node import SonarNode
from test.support.paths import REPO

V2 = yaml.safe_load((REPO / 'scenarios' / 'V-2_single_mine.yaml').read_text())
FAR_NS = 1000 * 10**9


class Injector:
    """A node in its own context that waits for the reference of step ``at_ns`` on the default
    topics, then publishes a command and an odometry stamped 1000 s (valid values otherwise).
    It does not subscribe odometry: the plant counts odometry subscribers before step 0."""

    def __init__(self, at_ns: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(f'injector_{uuid.uuid4().hex[:6]}', context=self.context)
        self.cmd_pub = self.node.create_publisher(CommandMsg, TOPICS['command'], QOS_STREAM)
        self.odom_pub = self.node.create_publisher(Odometry, TOPICS['odometry'], QOS_STREAM)
        self.seen = -1
        self.node.create_subscription(GuidanceReference, TOPICS['reference'], self._on_ref,
                                      QOS_STREAM)
        self.at_ns, self.sent = at_ns, 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _on_ref(self, msg: GuidanceReference) -> None:
        self.seen = max(self.seen, stamp_to_ns(msg.header.stamp))

    def _run(self) -> None:
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self.node)
        while not self.stop.is_set():
            executor.spin_once(timeout_sec=0.01)
            if self.sent < 3 and self.seen < FAR_NS and self.seen >= self.at_ns:
                cmd = CommandMsg()
                cmd.header.stamp = ns_to_stamp(FAR_NS)
                cmd.header.frame_id = FRAME_BODY
                cmd.propeller_rpm, cmd.bow_rudder_rad = 300.0, 0.1
                self.cmd_pub.publish(cmd)
                self.odom_pub.publish(odometry_from_state(
                    VehicleState(0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0), FAR_NS))
                self.sent += 1
        executor.shutdown()

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def test_fault1_command_stamped_1000s_does_not_end_a_lockstep_mission(tmp_path: Path) -> None:
    sc = scenario_from_dict(dict(V2, duration_s=20.0))
    injector = Injector(at_ns=10**9)
    try:
        result = run_mission(sc, tmp_path / 'out', figures=False, quiet=True)
    finally:
        injector.close()
    assert injector.sent >= 1, 'the forged messages were never sent'
    graph = mission_rows(read_mission(result.bag), sc)
    offline = run_offline(sc)
    assert graph.n_steps == offline.n_steps == 201  # ran to its end, not cut at ~1 s
    for name in ('x_m', 'y_m', 'u_m_s', 'r_rad_s', 'rpm', 'bow_rudder_rad', 'stern_rudder_rad'):
        np.testing.assert_array_equal(getattr(graph, name), getattr(offline, name), err_msg=name)
    assert result.metrics['sim_time_s'] >= 20.0 - 1e-9


def test_fault2_future_nan_command_does_not_disable_realtime_bridge(
        tmp_path: Path, harness: Harness) -> None:  # noqa: F811
    sock, bridge_addr, bridge = realtime_bridge(tmp_path, KEY, 'watchdog.timeout_s:=0.5',
                                                'diagnostics.period_s:=0.2')
    odoms, pub, cmd_rx = harness.link(bridge_addr)
    cmds: list[CommandMessage] = []
    tx = Sender(KEY)
    t_start, t_vehicle = time.monotonic(), [0]

    def vehicle() -> None:  # a STATE every 20 ms of the vehicle's clock (wall rate); CMDs
        t = 10 * STEP_NS + int((time.monotonic() - t_start) * 1e9)
        if t - t_vehicle[0] >= STEP_NS // 5:
            t_vehicle[0] = t
            sock.sendto(tx.seal(StateMessage(0, t, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0)), bridge_addr)
        while True:
            try:
                data, source = sock.recvfrom(4096)
            except BlockingIOError:
                return
            msg = cmd_rx.accept(data, source)
            assert isinstance(msg, CommandMessage)
            cmds.append(msg)

    def command(rpm: float, stamp_ns: int) -> None:
        out = CommandMsg()
        out.header.stamp = ns_to_stamp(stamp_ns)
        out.header.frame_id = FRAME_BODY
        out.propeller_rpm, out.bow_rudder_rad = rpm, 0.05
        pub.publish(out)

    try:
        assert harness.spin_until(lambda: bool(odoms) and pub.get_subscription_count() > 0,
                                  30.0, also=vehicle), bridge.stderr()[-2000:]
        command(math.nan, t_vehicle[0] + 100 * 10**9)  # the rogue command, 100 s ahead
        harness.spin_until(lambda: False, 0.2, also=vehicle)
        n0 = len(cmds)
        for _ in range(10):  # honest commands, stamped as the latest odometry
            command(300.0, odoms[-1])
            harness.spin_until(lambda: False, 0.05, also=vehicle)
        assert harness.spin_until(
            lambda: sum(c.rpm == 300.0 for c in cmds[n0:]) >= 10, 5.0, also=vehicle), \
            f'honest commands forwarded: {sum(c.rpm == 300.0 for c in cmds[n0:])}'
        assert harness.spin_until(lambda: bool(harness.diagnostics) and harness.diagnostics[-1]
                                  .get('future_stamps') == '1', 5.0, also=vehicle)
    finally:
        sock.close()
        bridge.stop()
    diag = harness.diagnostics[-1]
    assert diag['unexpected_stamps'] == '0'
    assert diag['invalid_commands'] == '0'
    assert all(math.isfinite(c.rpm) for c in cmds)


def _odometry(node: Node, stamp_ns: int, x_m: float) -> Odometry:
    del node
    return odometry_from_state(VehicleState(0.0, 0.6, 0.0, 0.0, 0.0, x_m, 0.0), stamp_ns)


def test_fault3_odometry_from_the_future_does_not_make_real_input_stale(rclpy_context) -> None:
    topics = unique_topics('odometry', 'detections', 'estimates', 'reference', 'diagnostics')
    rt = {'lockstep': False}
    sonar = SonarNode(parameter_overrides=topic_overrides(topics, {
        **rt, 'mines.x_m': [10.0], 'mines.y_m': [0.0], 'sonar.closing_only': False}))
    loc = LocalizationNode(parameter_overrides=topic_overrides(topics, rt))
    gen = PathGeneratorNode(parameter_overrides=topic_overrides(topics, rt))
    g = Graph(sonar, loc, gen)
    got: dict[str, list[int]] = {'detections': [], 'estimates': [], 'reference': []}
    for key, typ in (('detections', SonarDetections), ('estimates', MineEstimates),
                     ('reference', GuidanceReference)):
        g.tester.create_subscription(typ, topics[key], lambda m, k=key: got[k].append(
            stamp_to_ns(m.header.stamp)), QOS_STREAM)
    from diagnostic_msgs.msg import DiagnosticArray
    diags: list = []
    g.tester.create_subscription(DiagnosticArray, topics['diagnostics'],
                                 lambda m: diags.extend(m.status), QOS_STREAM)
    pub = g.tester.create_publisher(Odometry, topics['odometry'], QOS_STREAM)
    clock = g.tester.get_clock()
    try:
        assert g.spin_until(lambda: pub.get_subscription_count() >= 2
                            and g.tester.count_publishers(topics['estimates']) >= 1, 5.0)

        def honest(n: int) -> list[int]:
            stamps = []
            for i in range(n):
                stamps.append(clock.now().nanoseconds)
                pub.publish(_odometry(g.tester, stamps[-1], 0.06 * i))
                g.spin_for(0.05)
            return stamps

        honest(4)
        pub.publish(_odometry(g.tester, clock.now().nanoseconds + 900_000_000, 0.0))  # 0.9 s
        g.spin_for(0.05)
        pub.publish(_odometry(g.tester, clock.now().nanoseconds + 5 * 10**9, 0.0))  # 5 s
        g.spin_for(0.05)
        after = honest(6)
        g.spin_for(0.2)
    finally:
        g.close()
    # every honest odometry after the forged ones was scanned, localized and used
    assert set(after) <= set(got['detections']), 'sonar rejected real input'
    assert set(after) <= set(got['estimates']), 'localization rejected real input'
    stale = [s for s in diags if 'stale' in s.message]
    assert not stale, [s.message for s in stale]
    # the path generator took every estimate after the forged one (it rejected none) and
    # steps with the latest: the last honest one
    assert gen.rejected_count == 0
    assert gen._estimates_ns == after[-1]
    assert got['reference']
    assert max(got['reference']) > after[0]
    # the message 5 s ahead was dropped and counted, naming the field (sonar, localization)
    future = [s for s in diags if 'in the future' in s.message]
    assert [status_value(s, 'field') for s in future] == ['header.stamp'] * 2
    assert sonar.rejected_count == 1
    assert loc.rejected_count == 1
