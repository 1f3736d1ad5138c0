"""vehicle_bridge node as a process: lockstep against the emulator, real time against the test.

1. bridge + emulator processes, the test node answers each odometry k with a command k: the
   odometry equals an in-process Plant stepped with the same commands, bit for bit; NaN and
   out-of-range commands reach the vehicle as the safe command.
2. bridge in real time, the test plays the vehicle over UDP: forged, replayed and stale STATE
   datagrams never become odometry; the command watchdog sends the safe command.
"""
from __future__ import annotations

import math
import socket
import statistics
import time
from collections.abc import Callable, Iterator
from typing import Any
from pathlib import Path

import pytest

import rclpy
from auv_msgs.msg import ActuatorCommand as CommandMsg
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from auv_bridge.protocol import CommandMessage, MessageKind, StateMessage
from auv_bridge.security import Receiver, Sender
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from auv_common.ros.qos import QOS_STREAM
from auv_common.topics import TOPICS
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns
from auv_dynamics.odometry import odometry_from_state
from test.support.bridge import (DeadlineProcess, bridge_args, emulator_args, free_udp_ports,
                                 make_key, realtime_bridge)

KEY = b'fedcba9876543210fedcba9876543210'
STEP_NS = 10**8


class Harness:
    """A test node in its own context, spun by hand."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node('bridge_test', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.diagnostics: list[dict[str, str]] = []
        self.node.create_subscription(DiagnosticArray, TOPICS['diagnostics'], self._on_diag,
                                      QOS_STREAM)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == 'vehicle_bridge: link':
                values = {kv.key: kv.value for kv in status.values}
                values['level'] = str(int.from_bytes(status.level, 'little'))
                self.diagnostics.append(values)

    def spin_until(self, done: Callable[[], bool], timeout_s: float,
                   also: Callable[[], None] = lambda: None) -> bool:
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            self.executor.spin_once(timeout_sec=0.002)
            also()
            if done():
                return True
        return False

    def link(self, bridge_addr: tuple[str, int]) -> tuple[list[int], Any, Receiver]:
        """Odometry stamps received (filled while spinning), a command publisher, and a
        receiver of the bridge's CMD datagrams."""
        odoms: list[int] = []
        self.node.create_subscription(Odometry, TOPICS['odometry'],
                                      lambda m: odoms.append(stamp_to_ns(m.header.stamp)),
                                      QOS_STREAM)
        pub = self.node.create_publisher(CommandMsg, TOPICS['command'], QOS_STREAM)
        return odoms, pub, Receiver(KEY, expect=MessageKind.CMD, peer=bridge_addr)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def harness() -> Iterator[Harness]:
    h = Harness()
    yield h
    h.close()


def command_for(k: int) -> tuple[float, float, float]:
    if k == 5:
        return 400.0, math.nan, 0.0    # NaN: never sent, replaced by the safe command
    if k == 7:
        return 600.0, 0.0, 0.0         # above 500 rpm: replaced too
    return 300.0 + 5.0 * k, 0.2 * math.sin(0.3 * k), -0.1 * math.cos(0.2 * k)


def odom_fields(m: Odometry) -> tuple[float, ...]:
    p, q, t = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w, t.linear.x, t.linear.y, t.angular.z)


def test_lockstep_bridge_equals_the_plant(tmp_path: Path, harness: Harness) -> None:
    key_file = make_key(tmp_path / 'key', KEY)
    emu_port, bridge_port, stranger_port = free_udp_ports(3)
    state0 = ('1.2', '0.01', '0.0', '-0.4', '3.0', '4.0')
    emu = DeadlineProcess(emulator_args(key_file, emu_port, bridge_port,
                                        '--initial', ','.join(state0)),
                          tmp_path, 'emulator', deadline_s=60)
    bridge = DeadlineProcess(bridge_args(key_file, bridge_port, emu_port,
                                         'diagnostics.period_s:=0.2'),
                             tmp_path, 'bridge', deadline_s=60)
    n_steps = 40
    odoms: dict[int, Odometry] = {}
    clocks: list[int] = []
    sent_at: dict[int, float] = {}
    round_trip_ms: list[float] = []
    node = harness.node
    pub = node.create_publisher(CommandMsg, TOPICS['command'], QOS_STREAM)

    def on_odom(msg: Odometry) -> None:
        k = stamp_to_ns(msg.header.stamp) // STEP_NS
        if k not in odoms:
            odoms[k] = msg
            if k - 1 in sent_at:
                round_trip_ms.append((time.perf_counter() - sent_at[k - 1]) * 1e3)
        if k < n_steps:   # answer (again) with the same command k: lockstep idempotence
            out = CommandMsg()
            out.header.stamp = msg.header.stamp
            out.header.frame_id = 'base_link_frd'
            out.propeller_rpm, out.bow_rudder_rad, out.stern_rudder_rad = command_for(k)
            sent_at.setdefault(k, time.perf_counter())
            pub.publish(out)

    node.create_subscription(Odometry, TOPICS['odometry'], on_odom, QOS_STREAM)
    node.create_subscription(Clock, TOPICS['clock'],
                             lambda m: clocks.append(stamp_to_ns(m.clock)), QOS_STREAM)
    try:
        assert harness.spin_until(lambda: len(odoms) > n_steps, 40.0), \
            (f'{len(odoms)} odometry; bridge exit {bridge.popen.poll()}:\n{bridge.stderr()}\n'
             f'emulator exit {emu.popen.poll()}:\n{emu.stderr()}')
        stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        stranger.bind(('127.0.0.1', stranger_port))
        stranger.sendto(Sender(KEY).seal(StateMessage(0, 99 * STEP_NS, *[0.0] * 6)),
                        ('127.0.0.1', bridge_port))
        stranger.close()
        assert harness.spin_until(lambda: bool(harness.diagnostics) and harness.diagnostics[-1]
                                  .get('rx_wrong_source') == '1', 10.0), bridge.stderr()
    finally:
        bridge.stop()
        emu.stop()
    ref = Plant(VehicleParams.from_thesis(), state0=VehicleState(0.0, *map(float, state0)))
    for k in range(n_steps + 1):
        expected = odometry_from_state(ref.state, k * STEP_NS)
        # same plant code, values crossing the link as repr floats: exact (tolerance 0)
        assert odom_fields(odoms[k]) == odom_fields(expected), k
        assert odoms[k].header.stamp == ns_to_stamp(k * STEP_NS)
        rpm, bow, stern = command_for(k)
        safe = k in (5, 7)
        ref.step(ActuatorCommand(0.0, 0.0, 0.0) if safe else ActuatorCommand(rpm, bow, stern),
                 0.1)
    assert sorted(set(clocks))[:n_steps + 1] == [k * STEP_NS for k in range(n_steps + 1)]
    diag = harness.diagnostics[-1]
    assert (diag['invalid_commands'], diag['safe_commands'], diag['rx_unauthenticated']) == \
        ('2', '2', '0')
    med, p99 = statistics.median(round_trip_ms), sorted(round_trip_ms)[-1]
    print(f'lockstep round trip ROS->bridge->UDP->emulator->UDP->bridge->ROS: median '
          f'{med:.3f} ms, max {p99:.3f} ms over {len(round_trip_ms)} steps; bridge '
          f'STATE->odometry median {diag.get("state_to_odometry_median_us")} us, '
          f'command->CMD median {diag.get("command_to_datagram_median_us")} us')


def test_realtime_bridge_rejects_bad_states_and_trips_its_watchdog(
        tmp_path: Path, harness: Harness) -> None:
    sock, bridge_addr, bridge = realtime_bridge(
        tmp_path, KEY, 'watchdog.timeout_s:=0.3', 'watchdog.period_s:=0.05',
        'diagnostics.period_s:=0.2')
    odoms, pub, cmd_rx = harness.link(bridge_addr)
    cmds: list[tuple[float, CommandMessage]] = []

    def read_udp() -> None:
        while True:
            try:
                data, source = sock.recvfrom(4096)
            except BlockingIOError:
                return
            msg = cmd_rx.accept(data, source)   # the bridge's datagrams authenticate
            assert isinstance(msg, CommandMessage)
            cmds.append((time.monotonic(), msg))

    tx = Sender(KEY)

    def why() -> str:
        return (f'bridge exit {bridge.popen.poll()}, {len(odoms)} odometry, {len(cmds)} CMD, '
                f'diagnostics {harness.diagnostics[-1:]}\n{bridge.stderr()[-3000:]}')

    s1 = StateMessage(0, 10 * STEP_NS, 1.0, 0.0, 0.0, 0.1, 1.0, 2.0)

    def keep_sending() -> None:
        sock.sendto(tx.seal(s1), bridge_addr)
        read_udp()

    try:
        # before any ROS command the bridge keeps the vehicle on the safe command
        assert harness.spin_until(lambda: odoms and cmds and pub.get_subscription_count() > 0,
                                  30.0, also=keep_sending), why()
        assert cmds and all((c.rpm, c.bow_rudder_rad, c.stern_rudder_rad) == (0.0, 0.0, 0.0)
                            for _, c in cmds)
        replay = tx.seal(s1)
        sock.sendto(replay, bridge_addr)
        for bad in (replay, Sender(b'z' * 32).seal(StateMessage(0, 20 * STEP_NS, *[1.0] * 6)),
                    tx.seal(StateMessage(0, 5 * STEP_NS, *[1.0] * 6))):
            sock.sendto(bad, bridge_addr)
        sock.sendto(tx.seal(StateMessage(0, 30 * STEP_NS, *[1.0] * 6)), bridge_addr)
        assert harness.spin_until(lambda: 30 * STEP_NS in odoms, 10.0, also=read_udp), why()
        assert list(dict.fromkeys(odoms)) == [10 * STEP_NS, 30 * STEP_NS]

        n_before = len(cmds)
        t_last = 0.0
        for i in range(12):             # ROS commands at ~20 Hz, one of them NaN
            out = CommandMsg()
            out.header.stamp = ns_to_stamp(30 * STEP_NS)
            out.header.frame_id = 'base_link_frd'
            out.propeller_rpm = math.nan if i == 4 else 300.0
            out.bow_rudder_rad = 0.05
            pub.publish(out)
            t_last = time.monotonic()
            harness.spin_until(lambda: False, 0.05, also=read_udp)
        assert harness.spin_until(
            lambda: any(t > t_last and c.rpm == 0.0 for t, c in cmds[n_before:]), 5.0,
            also=read_udp), why()
        during = [c for t, c in cmds[n_before:] if t <= t_last + 0.25]
        assert sum(c.rpm == 300.0 and c.bow_rudder_rad == 0.05 for c in during) == 11
        assert all(c.rpm in (0.0, 300.0) for c in during)  # the NaN one went as safe
        t_safe = next(t for t, c in cmds[n_before:] if t > t_last and c.rpm == 0.0)
        assert harness.spin_until(
            lambda: bool(harness.diagnostics)
            and harness.diagnostics[-1].get('watchdog_trips') == '1', 5.0, also=read_udp), why()
    finally:
        sock.close()
        bridge.stop()
    diag = harness.diagnostics[-1]
    assert {k: diag[k] for k in ('rx_replayed', 'rx_unauthenticated', 'rx_stale',
                                 'invalid_commands')} == {
        'rx_replayed': '1', 'rx_unauthenticated': '1', 'rx_stale': '1', 'invalid_commands': '1'}
    reaction = float(diag['watchdog_last_reaction_s'])
    seen = t_safe - t_last
    print(f'bridge watchdog reaction {reaction:.4f} s measured by the bridge, {seen:.4f} s '
          'from the last ROS command to the safe CMD datagram (timeout 0.3 s, period 0.05 s)')
    # timeout < reaction <= timeout + one period, plus 0.05 s for timer jitter of a loaded
    # 2-core machine (the bound itself is asserted exactly in test_bridge_watchdog.py)
    assert 0.3 < reaction <= 0.3 + 0.05 + 0.05


def test_bridge_refuses_bad_keys_and_non_loopback(tmp_path: Path) -> None:
    short = make_key(tmp_path / 'short', b'too short')
    good = make_key(tmp_path / 'key', KEY)
    cases = [(bridge_args(short, 0, 1), 'at least 16'),
             (bridge_args(tmp_path / 'none', 0, 1), 'No such file'),
             (bridge_args(good, 0, 1, 'link.peer:=192.0.2.1:9'), 'not loopback'),
             (bridge_args(good, 0, 1, 'watchdog.safe_rpm:=900.0'), 'safe_rpm')]
    for args, reason in cases:
        proc = DeadlineProcess(args, tmp_path, 'bridge_bad', deadline_s=30)
        assert proc.popen.wait(30) == 2
        proc.stop()
        assert reason in proc.stderr()
