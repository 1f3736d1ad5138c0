"""In-process tests of the ``plant`` node: command watchdog, non-finite commands, bad input.

The node is constructed in this process (fixture ``rclpy_context``: conftest has set
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and this session's ROS_DOMAIN_ID), each test on its own
topic names. Lockstep and fuzz tests call the subscription callback directly and capture what
the node publishes by replacing its publishers' ``publish``; the watchdog test goes through
DDS because it needs the node's wall timer. Expected states come from the pure
:class:`~auv_dynamics.plant.Plant` stepped with the same commands (exact equality: the node
must add no arithmetic of its own).
"""
from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.parameter import Parameter

from auv_dynamics.errors import ParameterError
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from auv_dynamics.plant_node import COMMAND_FIELDS, WATCHDOG_PERIOD_S, PlantNode
from auv_common.ros.qos import QOS_STREAM
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns
from auv_common.units import seconds_to_ns
from auv_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from test.support.fuzz_report import tried
from test.support.node_harness import (Graph, closing_factory, recording, rejected_fields,
                                       status_value, topic_overrides, unique_topics)

pytestmark = pytest.mark.usefixtures('rclpy_context')

DT_NS = seconds_to_ns(0.1)
U0 = 0.6096
LIMITS = ActuatorLimits()
CRUISE = ActuatorCommand(rpm=400.0, bow_rudder_rad=0.2, stern_rudder_rad=-0.2)
TRIPS = 4


def topics() -> dict[str, str]:
    return unique_topics('odometry', 'command', 'diagnostics', 'clock')


class Captured:
    """A plant node whose publishers and plant steps are recorded (no DDS needed)."""

    def __init__(self, **params: Any) -> None:
        self.node = PlantNode(parameter_overrides=topic_overrides(topics(), params))
        self.odometry: list[Any] = []
        self.diagnostics: list[DiagnosticStatus] = []
        self.steps: list[tuple[float, ActuatorCommand]] = []
        # record, then publish for real (serialization of every message is exercised too)
        self.node._odom_pub.publish = recording(self.node._odom_pub.publish,
                                                self.odometry.append)
        self.node._diag_pub.publish = recording(self.node._diag_pub.publish,
                                                lambda m: self.diagnostics.extend(m.status))
        step = self.node._plant.step

        def recording_step(cmd: ActuatorCommand, duration_s: float) -> VehicleState:
            self.steps.append((time.monotonic(), cmd))
            return step(cmd, duration_s)

        self.node._plant.step = recording_step

    def rejected_fields(self) -> list[set[str]]:
        return rejected_fields(self.diagnostics)


@pytest.fixture
def make_plant() -> Iterator[Any]:
    with closing_factory(Captured, lambda c: c.node.destroy_node()) as make:
        yield make


def command_msg(cmd: ActuatorCommand, stamp_ns: int) -> ActuatorCommandMsg:
    m = ActuatorCommandMsg()
    m.header.stamp = ns_to_stamp(stamp_ns)
    m.header.frame_id = 'base_link_frd'
    m.propeller_rpm, m.bow_rudder_rad, m.stern_rudder_rad = (
        float(cmd.rpm), float(cmd.bow_rudder_rad), float(cmd.stern_rudder_rad))
    return m


def offline_plant() -> Plant:
    return Plant(VehicleParams.from_thesis(), state0=VehicleState(0.0, U0, 0.0, 0.0, 0.0, 0.0,
                                                                  0.0))


def odom_values(msg: Any) -> tuple[float, ...]:
    p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    return (p.x, p.y, q.z, q.w, tw.linear.x, tw.linear.y, tw.angular.z)


# --- lockstep -------------------------------------------------------------------------------
def test_lockstep_nonfinite_command_is_replaced_by_safe_and_the_loop_goes_on(make_plant) -> None:
    c = make_plant(**{'lockstep.min_subscribers': 0, 'watchdog.safe_rpm': 60.0})
    safe = ActuatorCommand(60.0, 0.0, 0.0)
    c.node._lockstep_tick()  # starts: odometry 0
    assert [stamp_to_ns(m.header.stamp) for m in c.odometry] == [0]
    sent = [CRUISE, ActuatorCommand(math.nan, 0.1, 0.1), ActuatorCommand(300.0, math.inf, 0.0),
            ActuatorCommand(300.0, 0.1, -math.inf), CRUISE]
    for k, cmd in enumerate(sent):
        c.node._on_command(command_msg(cmd, k * DT_NS))
    # every step k answered, odometry k+1 published: the loop goes on
    assert [stamp_to_ns(m.header.stamp) for m in c.odometry] == [k * DT_NS for k in range(6)]
    assert [cmd for _, cmd in c.steps] == [CRUISE, safe, safe, safe, CRUISE]
    assert c.rejected_fields() == [{'propeller_rpm'}, {'bow_rudder_rad'}, {'stern_rudder_rad'}]
    assert all(s.level == DiagnosticStatus.WARN for s in c.diagnostics)
    ref = offline_plant()
    for k, cmd in enumerate([CRUISE, safe, safe, safe, CRUISE]):
        ref.step(cmd, 0.1)
        s = ref.state
        # same core, same commands, same order: bit-identical
        assert odom_values(c.odometry[k + 1])[0:2] == (s.x_m, s.y_m)
        assert odom_values(c.odometry[k + 1])[4:] == (s.u_m_s, s.v_m_s, s.r_rad_s)


def test_lockstep_command_stamps(make_plant) -> None:
    c = make_plant(**{'lockstep.min_subscribers': 0})
    c.node._lockstep_tick()
    c.node._on_command(command_msg(CRUISE, 0))
    c.node._on_command(command_msg(CRUISE, 0))  # repeated (answer to a re-send): ignored
    assert len(c.steps) == 1 and not c.diagnostics
    c.node._on_command(command_msg(CRUISE, 5 * DT_NS))  # ahead of step 1
    c.node._on_command(command_msg(CRUISE, -DT_NS))  # negative
    assert len(c.steps) == 1 and len(c.odometry) == 2
    # both rejected and counted; the second within diagnostics.throttle_s is not published
    assert c.rejected_fields() == [{'header.stamp'}] and c.node.rejected_count == 2
    c.node._on_command(command_msg(CRUISE, DT_NS))
    assert len(c.steps) == 2 and stamp_to_ns(c.odometry[-1].header.stamp) == 2 * DT_NS


def test_lockstep_stops_at_duration_and_publishes_clock(make_plant) -> None:
    c = make_plant(**{'lockstep.min_subscribers': 0, 'duration_s': 0.3})
    clock: list[Any] = []
    c.node._clock_pub.publish = recording(c.node._clock_pub.publish, clock.append)
    c.node._lockstep_tick()
    for k in range(5):
        c.node._on_command(command_msg(CRUISE, k * DT_NS))
    assert len(c.steps) == 3  # 0.3 s of 0.1 s steps; later commands are not integrated
    assert [stamp_to_ns(m.clock) for m in clock] == [0, DT_NS, 2 * DT_NS, 3 * DT_NS]
    assert [stamp_to_ns(m.header.stamp) for m in c.odometry] == [stamp_to_ns(m.clock)
                                                                 for m in clock]


# --- real time --------------------------------------------------------------------------------
def test_realtime_nonfinite_command_is_safed_immediately(make_plant) -> None:
    c = make_plant(lockstep=False, **{'watchdog.safe_rpm': 30.0})
    assert c.node._clock_pub is None  # /clock belongs to lockstep only
    def now() -> int:
        return c.node.get_clock().now().nanoseconds

    c.node._realtime_tick()  # no command yet: safe, no watchdog trip
    c.node._on_command(command_msg(CRUISE, now()))
    c.node._realtime_tick()
    c.node._on_command(command_msg(ActuatorCommand(math.nan, math.nan, 0.0), now()))
    c.node._realtime_tick()
    safe = ActuatorCommand(30.0, 0.0, 0.0)
    assert [cmd for _, cmd in c.steps] == [safe, CRUISE, safe]
    assert c.rejected_fields() == [{'propeller_rpm', 'bow_rudder_rad'}]
    assert c.node._watchdog_trips == 0


def test_watchdog_safes_within_timeout_plus_one_period(make_plant, capsys) -> None:
    """Real time over DDS: commands at 20 Hz, then none; three trips of the default watchdog.

    Reaction = (wall time of the first plant step integrating the safe command) - (wall time
    the last command was published). The node trips on the first tick (period
    WATCHDOG_PERIOD_S) at which the command's age exceeds timeout_s, so
    timeout < reaction <= timeout + WATCHDOG_PERIOD_S + scheduling.
    """
    timeout_s, dt_s = 0.5, WATCHDOG_PERIOD_S  # the node's default timeout; its check period
    margin_s = 0.1  # scheduling: one executor thread serves both nodes on a loaded 2-core box
    c = make_plant(lockstep=False, **{'watchdog.safe_rpm': 60.0})
    safe = ActuatorCommand(60.0, 0.0, 0.0)
    g = Graph(c.node, period_s=0.005)  # destroys c.node again: harmless (the fixture too)
    spin_until = g.spin_until
    names = {k: c.node.get_parameter(f'topic.{k}').value for k in ('command', 'diagnostics')}
    pub = g.tester.create_publisher(ActuatorCommandMsg, names['command'], QOS_STREAM)
    diags: list[DiagnosticStatus] = []
    g.tester.create_subscription(DiagnosticArray, names['diagnostics'],
                                 lambda m: diags.extend(m.status), QOS_STREAM)

    reactions: list[float] = []
    try:
        assert spin_until(lambda: pub.get_subscription_count() >= 1
                          and c.node.count_subscribers(names['diagnostics']) >= 1, 5.0)
        for trip in range(TRIPS):
            # bursts of different lengths put the last command at different timer phases
            end = time.monotonic() + 0.3 + 0.025 * trip
            while time.monotonic() < end:
                pub.publish(command_msg(CRUISE, c.node.get_clock().now().nanoseconds))
                t_last = time.monotonic()
                spin_until(lambda: False, 0.05)
            n0 = len(c.steps)
            assert spin_until(lambda: any(cmd == safe for t, cmd in c.steps[n0:] if t > t_last),
                              timeout_s + 1.0), f'trip {trip}: the watchdog never tripped'
            held = [(t, cmd) for t, cmd in c.steps if t > t_last]
            i = next(i for i, (_, cmd) in enumerate(held) if cmd == safe)
            assert all(cmd == CRUISE for _, cmd in held[:i])  # held until the timeout
            reactions.append(held[i][0] - t_last)
        spin_until(lambda: len(diags) >= TRIPS, 1.0)
    finally:
        g.close()
    # commands were applied while they came (after the first one arrived)
    assert any(cmd == CRUISE for _, cmd in c.steps)
    watchdog = [s for s in diags if 'watchdog' in s.message]
    assert len(watchdog) == TRIPS and all(s.level == DiagnosticStatus.WARN for s in watchdog)
    assert [status_value(s, 'trips') for s in watchdog] == [str(i + 1) for i in range(TRIPS)]
    with capsys.disabled():
        print(f'\nplant watchdog reaction (timeout {timeout_s} s, check period {dt_s} s): '
              + ', '.join(f'{r:.3f}' for r in reactions) + f' s (max {max(reactions):.3f} s)')
    for r in reactions:
        assert timeout_s < r <= timeout_s + dt_s + margin_s


def test_invalid_parameters_are_refused() -> None:
    for name, value in (('watchdog.timeout_s', 0.0), ('dt_s', -0.1),
                        ('watchdog.safe_rpm', 600.0), ('lockstep.resend_timeout_s', math.nan)):
        with pytest.raises(ParameterError, match=name.replace('.', r'\.')):
            PlantNode(parameter_overrides=[Parameter(name, value=value)])


# --- fuzz -------------------------------------------------------------------------------------
FLOATS = st.one_of(st.floats(-600.0, 600.0), st.floats(),
                   st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324]))
STAMP_KINDS = st.sampled_from(['expected'] * 4 + ['previous', 'future', 'negative', 'random'])
RANDOM_STAMP = st.builds(Time, sec=st.integers(-2**31, 2**31 - 1),
                         nanosec=st.integers(0, 2**32 - 1))
FUZZ = settings(max_examples=400, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


def fuzz_command(values: tuple[float, float, float], stamp: Time) -> ActuatorCommandMsg:
    m = ActuatorCommandMsg()
    m.header.stamp = stamp
    m.header.frame_id = 'base_link_frd'
    m.propeller_rpm, m.bow_rudder_rad, m.stern_rudder_rad = values
    return m


def check_call(c: Captured, msg: ActuatorCommandMsg, safe: ActuatorCommand) -> None:
    """One callback's effects: non-finite fields named, integrated commands finite."""
    n_steps, n_diag, n_odom = len(c.steps), len(c.diagnostics), len(c.odometry)
    c.node._on_command(msg)
    if not c.node._lockstep:
        c.node._realtime_tick()
    bad = {f for f in COMMAND_FIELDS if not math.isfinite(getattr(msg, f))}
    fields = [set(status_value(s, 'field').split(',')) for s in c.diagnostics[n_diag:]]
    if bad:
        assert bad in fields
    for _, cmd in c.steps[n_steps:]:
        assert cmd == safe if bad else math.isfinite(cmd.rpm)
        assert all(math.isfinite(v) for v in (cmd.rpm, cmd.bow_rudder_rad, cmd.stern_rudder_rad))
    for m in c.odometry[n_odom:]:
        assert all(math.isfinite(v) for v in odom_values(m))
    s = c.node._plant.state
    assert all(math.isfinite(v) for v in s.as_array())
    assert abs(c.node._plant.commanded_actuators.bow_rudder_rad) <= LIMITS.rudder_limit_rad


def test_fuzz_commands_lockstep(make_plant) -> None:
    # every rejection published: each diagnostic names its fields
    c = make_plant(**{'lockstep.min_subscribers': 0,
                      'diagnostics.throttle_s': 0.0})
    c.node._lockstep_tick()
    safe = ActuatorCommand(0.0, 0.0, 0.0)

    @FUZZ
    @given(values=st.tuples(FLOATS, FLOATS, FLOATS), kind=STAMP_KINDS, random=RANDOM_STAMP,
           ahead=st.integers(1, 10**12))
    def run(values: tuple[float, float, float], kind: str, random: Time, ahead: int) -> None:
        expected = c.node._step * DT_NS
        stamp = {'expected': expected, 'previous': expected - DT_NS,
                 'future': expected + ahead, 'negative': -ahead}.get(kind)
        msg = fuzz_command(values, random if stamp is None else ns_to_stamp(stamp))
        n_steps, n_diag = len(c.steps), len(c.diagnostics)
        check_call(c, msg, safe)
        s = stamp_to_ns(msg.header.stamp)
        assert len(c.steps) - n_steps == (1 if s == expected else 0)
        if s > expected or s < 0:
            assert {'header.stamp'} in [set(status_value(d, 'field').split(','))
                                        for d in c.diagnostics[n_diag:]]
        tried('plant command (lockstep)')

    run()
    assert c.node._step > 100  # most examples were integrated, not only rejected


def test_fuzz_commands_realtime(make_plant) -> None:
    # every rejection published: each diagnostic names its fields
    c = make_plant(lockstep=False, **{'watchdog.safe_rpm': 10.0,
                                      'diagnostics.throttle_s': 0.0})
    safe = ActuatorCommand(10.0, 0.0, 0.0)

    @FUZZ
    @given(values=st.tuples(FLOATS, FLOATS, FLOATS), stamp=RANDOM_STAMP)
    def run(values: tuple[float, float, float], stamp: Time) -> None:
        n_steps = len(c.steps)
        check_call(c, fuzz_command(values, stamp), safe)
        assert len(c.steps) == n_steps + 1  # real time: every tick integrates
        tried('plant command (real time)')

    run()
