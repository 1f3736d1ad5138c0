"""One set of actuator limits on both sides of the link (issue 22, item 1).

The bridge checks a command against its ``limits.*`` parameters and seals the CMD datagram
with the same limits; the emulator checks the datagram against its plant's limits. At limits
above the defaults (0.6 rad, 600 rpm) a 0.5 rad, 550 rpm command reaches the vehicle; at
limits below them (0.3 rad, 400 rpm) a command between the two is replaced by the safe
command. A send that is refused anyway is a named ERROR diagnostic (field, value, range).
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from test.support.bridge import (DeadlineProcess, bridge_args, emulator_args, free_udp_ports,
                                 make_key)
from auv_msgs.msg import ActuatorCommand as CommandMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter

from auv_bridge.bridge_node import VehicleBridge
from auv_bridge.bridge_params import CommandLimits
from auv_bridge.emulator import EmulatorConfig, VehicleEmulator
from auv_bridge.errors import WireRangeError
from auv_bridge.protocol import (WIRE_LIMITS, CommandMessage, StateMessage,
                                 WireLimits, parse_datagram)
from auv_bridge.security import Sender
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from auv_common.ros.qos import QOS_STREAM
from auv_common.topics import TOPICS
from auv_dynamics.odometry import odometry_from_state
from auv_common.ros.stamps import stamp_to_ns
from test.auv_bridge.test_bridge_node import (KEY, STEP_NS, Harness, harness,  # noqa: F401  (fixture)
                              odom_fields)

ABOVE = (0.6, 600.0)   # rudder limit [rad], rpm_max: both above the defaults (0.436, 500)
BELOW = (0.3, 400.0)   # both below


def test_wire_defaults_are_the_actuator_defaults() -> None:
    d = ActuatorLimits()
    assert (WIRE_LIMITS.rpm_max, WIRE_LIMITS.rudder_limit_rad) == (d.rpm_max, d.rudder_limit_rad)
    assert WireLimits.for_actuators(d) == WIRE_LIMITS
    assert CommandLimits().actuator_limits() == d and CommandLimits().wire_limits() == WIRE_LIMITS


@pytest.mark.parametrize(('limits', 'inside', 'outside'), [
    (ABOVE, (550.0, 0.5, -0.5), [(600.5, 0.0, 0.0, 'rpm'), (0.0, 0.6001, 0.0, 'bow_rudder_rad')]),
    (BELOW, (350.0, 0.25, -0.3), [(450.0, 0.0, 0.0, 'rpm'), (0.0, 0.0, -0.35,
                                                             'stern_rudder_rad')])],
    ids=['above', 'below'])
def test_sealing_uses_the_command_limits(limits: tuple[float, float],
                                         inside: tuple[float, float, float],
                                         outside: list[tuple[float, float, float, str]]) -> None:
    wire = CommandLimits(rudder_limit_rad=limits[0], rpm_max=limits[1]).wire_limits()
    tx = Sender(KEY, seq0=1, limits=wire)
    msg = parse_datagram(tx.seal(CommandMessage(0, 7, *inside)), wire)
    assert isinstance(msg, CommandMessage)
    assert (msg.rpm, msg.bow_rudder_rad, msg.stern_rudder_rad) == inside
    for *values, field in outside:
        with pytest.raises(WireRangeError) as err:
            tx.seal(CommandMessage(0, 7, *values))
        bound = limits[1] if field == 'rpm' else limits[0]
        assert (err.value.field, err.value.bound) == (field, bound)
        assert err.value.value == values[('rpm', 'bow_rudder_rad', 'stern_rudder_rad')
                                         .index(field)]
    assert tx.sent == 1  # a refused command consumes no sequence number


def test_emulator_accepts_commands_within_its_plant_limits() -> None:
    limits = ActuatorLimits(rudder_limit_rad=ABOVE[0], rpm_max=ABOVE[1])
    state0 = VehicleState(0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    emu = VehicleEmulator(Plant(VehicleParams.from_thesis(), limits=limits, state0=state0), KEY,
                          EmulatorConfig(), peer=('127.0.0.1', 1), seq0=1)
    ref = Plant(VehicleParams.from_thesis(), limits=limits, state0=state0)
    emu.start(0.0)
    tx = Sender(KEY, seq0=1, limits=WireLimits.for_actuators(limits))
    out = emu.on_datagram(tx.seal(CommandMessage(0, 0, 580.0, 0.55, -0.55)), ('127.0.0.1', 1),
                          0.0)
    ref.step(ActuatorCommand(580.0, 0.55, -0.55), 0.1)
    state = parse_datagram(out[0])
    assert isinstance(state, StateMessage) and emu.receiver.counters['malformed'] == 0
    assert (state.u_m_s, state.r_rad_s, state.x_m, state.y_m) == \
        (ref.state.u_m_s, ref.state.r_rad_s, ref.state.x_m, ref.state.y_m)


def commands(k: int) -> tuple[float, float, float]:
    """Up to 580 rpm and 0.55 rad, both signs: inside ABOVE, partly outside BELOW."""
    return 390.0 + (190.0 if k % 4 == 3 else 0.0), 0.55 * math.sin(0.4 * k), \
        -0.25 * math.cos(0.3 * k)


@pytest.mark.parametrize('limits', [ABOVE, BELOW], ids=['above', 'below'])
def test_lockstep_bridge_applies_the_scenario_limits(
        tmp_path: Path, harness: Harness, limits: tuple[float, float]) -> None:  # noqa: F811
    """Bridge and emulator processes started with the same limits: the odometry equals a
    Plant with those limits stepped with each command, or with the safe command where the
    command is outside the limits (nothing is lost to a refused send)."""
    rudder, rpm_max = limits
    key_file = make_key(tmp_path / 'key', KEY)
    emu_port, bridge_port = free_udp_ports(2)
    emu = DeadlineProcess(emulator_args(key_file, emu_port, bridge_port, '--initial',
                                        '1.0,0,0,0,0,0', '--limits.rudder_limit_rad',
                                        repr(rudder), '--limits.rpm_max', repr(rpm_max)),
                          tmp_path, 'emulator', deadline_s=60)
    bridge = DeadlineProcess(bridge_args(key_file, bridge_port, emu_port,
                                         f'limits.rudder_limit_rad:={rudder!r}',
                                         f'limits.rpm_max:={rpm_max!r}',
                                         'diagnostics.period_s:=0.2'),
                             tmp_path, 'bridge', deadline_s=60)
    n_steps = 30
    odoms: dict[int, Odometry] = {}
    pub = harness.node.create_publisher(CommandMsg, TOPICS['command'], QOS_STREAM)

    def on_odom(msg: Odometry) -> None:
        k = stamp_to_ns(msg.header.stamp) // STEP_NS
        odoms.setdefault(k, msg)
        if k < n_steps:
            out = CommandMsg()
            out.header.stamp = msg.header.stamp
            out.header.frame_id = 'base_link_frd'
            out.propeller_rpm, out.bow_rudder_rad, out.stern_rudder_rad = commands(k)
            pub.publish(out)

    harness.node.create_subscription(Odometry, TOPICS['odometry'], on_odom, QOS_STREAM)
    try:
        assert harness.spin_until(lambda: len(odoms) > n_steps, 40.0), \
            (f'{len(odoms)} odometry; bridge:\n{bridge.stderr()[-3000:]}\nemulator:\n'
             f'{emu.stderr()[-3000:]}')
        assert harness.spin_until(lambda: bool(harness.diagnostics) and int(
            harness.diagnostics[-1]['commands_sent']) >= n_steps, 10.0), bridge.stderr()
    finally:
        bridge.stop()
        emu.stop()
    actuator = ActuatorLimits(rudder_limit_rad=rudder, rpm_max=rpm_max)
    ref = Plant(VehicleParams.from_thesis(), limits=actuator,
                state0=VehicleState(0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    replaced = 0
    for k in range(n_steps + 1):
        expected = odometry_from_state(ref.state, k * STEP_NS)
        assert odom_fields(odoms[k]) == odom_fields(expected), k
        rpm, bow, stern = commands(k)
        inside = rpm <= rpm_max and abs(bow) <= rudder and abs(stern) <= rudder
        replaced += not inside
        ref.step(ActuatorCommand(rpm, bow, stern) if inside else ActuatorCommand(0.0, 0.0, 0.0),
                 0.1)
    # the commands do cross the default limits (0.436 rad, 500 rpm), and the low limits
    assert max(abs(commands(k)[1]) for k in range(n_steps)) > 0.5
    assert max(commands(k)[0] for k in range(n_steps)) > 550.0
    diag = harness.diagnostics[-1]
    assert diag['send_errors'] == '0'
    assert diag['invalid_commands'] == str(replaced)
    assert (replaced == 0) == (limits == ABOVE) and replaced < n_steps, replaced


@pytest.fixture
def bridge_node(tmp_path: Path, rclpy_context: None) -> Iterator[VehicleBridge]:
    bind, peer = free_udp_ports(2)
    params = {'key_file': str(make_key(tmp_path / 'key', KEY)),
              'link.bind': f'127.0.0.1:{bind}', 'link.peer': f'127.0.0.1:{peer}',
              'limits.rudder_limit_rad': ABOVE[0], 'limits.rpm_max': ABOVE[1]}
    node = VehicleBridge(parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    yield node
    node.destroy_node()


def test_the_node_seals_with_its_limits_and_names_a_refused_send(
        bridge_node: VehicleBridge, monkeypatch: pytest.MonkeyPatch) -> None:
    node = bridge_node
    assert node.params.limits == CommandLimits(rudder_limit_rad=0.6, rpm_max=600.0)
    published: list[DiagnosticArray] = []
    monkeypatch.setattr(node._pub_diag, 'publish', published.append)
    node._send(5 * STEP_NS, (550.0, 0.5, -0.5), safe=False)   # the 0.5 rad command
    assert (node.counters['commands_sent'], node.counters['send_errors']) == (1, 0)
    assert not published
    # a sender sealing with other limits than the checks (the bug): named, not silent
    monkeypatch.setattr(node, '_sender', Sender(KEY, limits=WIRE_LIMITS))
    node._send(6 * STEP_NS, (450.0, 0.5, 0.0), safe=False)
    assert node.counters['send_errors'] == 1
    status = published[-1].status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.ERROR
    assert status.name == 'vehicle_bridge: command not sent'
    assert 'bow_rudder_rad' in status.message
    bound = ActuatorLimits().rudder_limit_rad
    assert (values['field'], values['value'], values['allowed'], values['t_ns']) == \
        ('bow_rudder_rad', '0.5', f'[{-bound!r}, {bound!r}]', str(6 * STEP_NS))
    node.publish_diagnostics()  # and the link status says it too
    link = published[-1].status[0]
    assert link.name == 'vehicle_bridge: link' and link.level == DiagnosticStatus.ERROR
    assert link.message.startswith('command not sent: bow_rudder_rad')


@pytest.mark.parametrize(('param', 'value', 'reason'), [
    ('limits.rpm_max', -1.0, 'limits.rpm_max'),
    ('watchdog.safe_rpm', 650.0, 'watchdog.safe_rpm'),
    ('link.max_backstep_ns', -5, 'link.max_backstep_ns'),
    ('input.max_future_s', 0.0, 'input.max_future_s'),
    ('link.bind', 'localhost:1', 'link.bind')])
def test_a_bad_parameter_is_named(tmp_path: Path, param: str, value: Any, reason: str) -> None:
    """The node exits with code 2 and the parameter's name (the shared node runner)."""
    key = make_key(tmp_path / 'key', KEY)
    proc = DeadlineProcess(bridge_args(key, 0, 1, f'limits.rpm_max:={ABOVE[1]!r}',
                                       f'{param}:={value!r}'), tmp_path, 'bad', deadline_s=30)
    assert proc.popen.wait(30) == 2
    proc.stop()
    assert reason in proc.stderr(), proc.stderr()

