"""In-process tests of the ``autopilot`` node: lockstep SAFE answers, real-time stale inputs,
the plant + autopilot loop through an invalid step, and fuzzed input messages.

Nodes are constructed in this process (fixture ``rclpy_context``: conftest has set
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and this session's ROS_DOMAIN_ID), each test on its own
topic names. Most tests call the subscription callbacks directly and capture what the node
publishes by replacing its publishers' ``publish``; the stale-input and loop tests go through
DDS because they need the nodes' timers and the lockstep message flow. Expected law outputs
come from :class:`~auv_autopilot.sliding_mode.SlidingModeController` called directly with the
same inputs (exact equality: the node must add no arithmetic of its own).
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.parameter import Parameter

from auv_autopilot.autopilot_node import AutopilotNode
from auv_autopilot.sliding_mode import SlidingModeController
from auv_common.frames import heading_through_quaternion, heading_to_quaternion
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from auv_dynamics.plant_node import PlantNode
from auv_common.ros.qos import QOS_STREAM
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns
from auv_dynamics.odometry import odometry_from_state
from auv_common.units import seconds_to_ns
from auv_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from auv_msgs.msg import GuidanceReference, SlidingModeStatus
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from test.support.fuzz_report import tried
from nav_msgs.msg import Odometry
from test.support.node_harness import (Graph, closing_factory, recording, rejected_fields,
                                       status_value, topic_overrides, unique_topics)

pytestmark = pytest.mark.usefixtures('rclpy_context')

DT_NS = seconds_to_ns(0.1)
U0 = 0.6096
SAFE_RPM = 50.0
SAFE = ActuatorCommand(SAFE_RPM, 0.0, 0.0)
LIMITS = ActuatorLimits()
ACTIVE, HOLD, SAFE_STATE = (SlidingModeStatus.STATE_ACTIVE, SlidingModeStatus.STATE_HOLD,
                            SlidingModeStatus.STATE_SAFE)
REF_FIELDS = ('heading_rad', 'x_m', 'y_m', 'heading_rate_rad_s', 'x_rate_m_s', 'y_rate_m_s',
              'heading_accel_rad_s2', 'x_accel_m_s2', 'y_accel_m_s2')
REF_INFO_FIELDS = ('speed_m_s', 'curvature_per_m', 'dkds_per_m2', 'dkds_path_per_m2',
                   'dkds_avoid_per_m2', 'arc_length_m', 'nearest_mine_range_m')


def topics() -> dict[str, str]:
    return unique_topics('odometry', 'reference', 'command', 'status', 'diagnostics', 'clock')


class Captured:
    """An autopilot node whose publishers are recorded (callbacks are called directly)."""

    def __init__(self, **params: Any) -> None:
        self.node = AutopilotNode(parameter_overrides=topic_overrides(
            {k: v for k, v in topics().items() if k != 'clock'}, {'safe.rpm': SAFE_RPM, **params}))
        self.commands: list[ActuatorCommandMsg] = []
        self.statuses: list[SlidingModeStatus] = []
        self.diagnostics: list[DiagnosticStatus] = []
        # record, then publish for real (serialization of every message is exercised too)
        for pub, record in ((self.node._cmd_pub, self.commands.append),
                            (self.node._status_pub, self.statuses.append),
                            (self.node._diag_pub, lambda m: self.diagnostics.extend(m.status))):
            pub.publish = recording(pub.publish, record)


@pytest.fixture
def make_autopilot() -> Iterator[Callable[..., Captured]]:
    with closing_factory(Captured, lambda c: c.node.destroy_node()) as make:
        yield make


def odometry(stamp_ns: int, *, x: float = 0.0, y: float = 0.1, psi: float = 0.02) -> Odometry:
    return odometry_from_state(VehicleState(0.0, U0, 0.0, 0.01, psi, x, y), stamp_ns)


def reference(stamp_ns: int, **fields: float) -> GuidanceReference:
    """A straight northward path at U0 (map_ned)."""
    m = GuidanceReference()
    m.header.stamp = ns_to_stamp(stamp_ns)
    m.header.frame_id = 'map_ned'
    t = stamp_ns * 1e-9
    m.x_m, m.x_rate_m_s, m.speed_m_s = U0 * t, U0, U0
    for k, v in fields.items():
        setattr(m, k, v)
    return m


def law(odom: Odometry, ref: GuidanceReference) -> ActuatorCommand:
    """The core's command for the node's inputs (heading read back through the quaternion)."""
    p, tw = odom.pose.pose.position, odom.twist.twist
    q = odom.pose.pose.orientation
    psi = 2.0 * math.atan2(q.z, q.w)
    x = np.array([tw.linear.x, tw.linear.y, tw.angular.z, psi, p.x, p.y])
    a = np.array([getattr(ref, f) for f in REF_FIELDS])
    ctrl = SlidingModeController(VehicleParams.from_thesis())
    return ctrl.compute(x, a[0:3], a[3:6], a[6:9]).command


def as_command(m: ActuatorCommandMsg) -> ActuatorCommand:
    return ActuatorCommand(m.propeller_rpm, m.bow_rudder_rad, m.stern_rudder_rad)


# --- lockstep -------------------------------------------------------------------------------
def test_lockstep_invalid_input_at_step_k_is_answered_safe(make_autopilot) -> None:
    c = make_autopilot()
    bad_odom = {2: ('pose.pose.position.x', 'nan'), 4: ('pose.pose.orientation', 'norm')}
    bad_ref = {3: 'heading_accel_rad_s2', 5: 'x_m'}
    for k in range(7):
        odom, ref = odometry(k * DT_NS, x=U0 * 0.1 * k), reference(k * DT_NS)
        if k == 2:
            odom.pose.pose.position.x = math.nan
        if k == 4:
            odom.pose.pose.orientation.w *= 1.01
        if k == 5:
            ref.x_m, odom.header.frame_id = math.inf, 'odom'
        if k == 3:
            ref.heading_accel_rad_s2 = -math.inf
        ref.curvature_per_m = math.nan  # informative field: never checked
        c.node._on_odometry(odom)
        c.node._on_reference(ref)
        assert len(c.commands) == k + 1, f'step {k} not answered'
        assert stamp_to_ns(c.commands[k].header.stamp) == k * DT_NS
        if k in bad_odom or k in bad_ref:
            assert c.statuses[k].state == SAFE_STATE
            assert as_command(c.commands[k]) == SAFE
        else:
            assert c.statuses[k].state == ACTIVE
            assert as_command(c.commands[k]) == law(odom, ref)
    assert rejected_fields(c.diagnostics) == [
        {'odometry.pose.pose.position.x'}, {'reference.heading_accel_rad_s2'},
        {'odometry.pose.pose.orientation'}, {'odometry.header.frame_id', 'reference.x_m'}]
    transitions = [(status_value(s, 'state'), s.level) for s in c.diagnostics if 'state' in
                   [kv.key for kv in s.values]]
    assert transitions == [('ACTIVE', DiagnosticStatus.OK), ('SAFE', DiagnosticStatus.WARN),
                           ('ACTIVE', DiagnosticStatus.OK)]  # steps 0-1, 2-5, 6
    # a repeated input stamp republishes the cached answer (SAFE too), nothing recomputed
    n_diag = len(c.diagnostics)
    c.node._on_odometry(odometry(2 * DT_NS, x=5.0))
    assert c.commands[-1] is c.commands[2] and c.statuses[-1] is c.statuses[2]
    assert len(c.diagnostics) == n_diag


def test_lockstep_bad_stamps_are_rejected_unanswered(make_autopilot) -> None:
    c = make_autopilot()
    for k in range(3):
        c.node._on_odometry(odometry(k * DT_NS))
        c.node._on_reference(reference(k * DT_NS))
    n = len(c.commands)
    for stamp in (2 * DT_NS - 1, 2 * DT_NS + seconds_to_ns(1.0) + 1, -DT_NS):
        c.node._on_reference(reference(stamp))
        c.node._on_odometry(odometry(stamp))
    assert len(c.commands) == n
    # each rejected and counted; one diagnostic per field within diagnostics.throttle_s
    assert rejected_fields(c.diagnostics) == [{'header.stamp'}] and c.node.rejected_count == 3
    # a gap of up to input.max_future_s is fine
    c.node._on_odometry(odometry(12 * DT_NS))
    c.node._on_reference(reference(12 * DT_NS))
    assert len(c.commands) == n + 1 and c.statuses[-1].state == ACTIVE


# --- real time --------------------------------------------------------------------------------
def test_realtime_invalid_inputs(make_autopilot) -> None:
    c = make_autopilot(lockstep=False, **{'stale.hold_after_s': 0.1, 'stale.safe_after_s': 5.0})
    c.node._on_odometry(odometry(1))
    assert c.statuses[-1].state == SAFE_STATE  # no reference yet
    c.node._on_reference(reference(2))
    c.node._on_odometry(odometry(3))
    assert c.statuses[-1].state == ACTIVE
    active = as_command(c.commands[-1])
    assert active == law(odometry(3), reference(2))
    assert stamp_to_ns(c.commands[-1].header.stamp) == 3  # the odometry stamp, copied
    time.sleep(0.15)  # the reference is now older than stale.hold_after_s
    c.node._on_reference(reference(4, y_rate_m_s=math.nan))  # rejected: not a refresh
    assert not c.commands[2:]
    c.node._on_odometry(odometry(5))
    assert c.statuses[-1].state == HOLD and as_command(c.commands[-1]) == active
    odom = odometry(6)
    odom.twist.twist.linear.x = math.inf
    c.node._on_odometry(odom)
    assert c.statuses[-1].state == SAFE_STATE and as_command(c.commands[-1]) == SAFE
    assert rejected_fields(c.diagnostics) == [{'reference.y_rate_m_s'},
                                              {'odometry.twist.twist.linear.x'}]
    c.node._on_reference(reference(7))
    c.node._on_odometry(odometry(8))
    assert c.statuses[-1].state == ACTIVE


def test_realtime_stale_reference_holds_then_safes_and_missing_odometry_safes() -> None:
    """Odometry and reference at 20 Hz, then: no reference (HOLD, SAFE), reference again
    (ACTIVE), no odometry (SAFE from the node's timer). Ages are lower-bounded exactly: the
    node measures them from its receipt of the input, which follows the test's publish."""
    hold_s, safe_s = 0.2, 0.5
    t = topics()
    node = AutopilotNode(parameter_overrides=[
        Parameter('lockstep', value=False), Parameter('safe.rpm', value=SAFE_RPM),
        Parameter('stale.hold_after_s', value=hold_s),
        Parameter('stale.safe_after_s', value=safe_s),
        Parameter('stale.check_period_s', value=0.05),
        *[Parameter(f'topic.{k}', value=v) for k, v in t.items() if k != 'clock']])
    g = Graph(node, period_s=0.005)
    out: list[tuple[float, SlidingModeStatus]] = []
    diags: list[DiagnosticStatus] = []
    odom_pub = g.tester.create_publisher(Odometry, t['odometry'], QOS_STREAM)
    ref_pub = g.tester.create_publisher(GuidanceReference, t['reference'], QOS_STREAM)
    g.tester.create_subscription(SlidingModeStatus, t['status'],
                                 lambda m: out.append((time.monotonic(), m)), QOS_STREAM)
    g.tester.create_subscription(DiagnosticArray, t['diagnostics'],
                                 lambda m: diags.extend(m.status), QOS_STREAM)
    last = {'odom': -math.inf, 'ref': -math.inf}
    odom_msg, ref_msg = odometry(0), reference(0)

    def run(duration_s: float, *, send_odom: bool, send_ref: bool) -> int:
        end = time.monotonic() + duration_s
        start = len(out)
        while time.monotonic() < end:
            if send_ref:
                ref_pub.publish(ref_msg)
                last['ref'] = time.monotonic()
            if send_odom:
                odom_pub.publish(odom_msg)
                last['odom'] = time.monotonic()
            g.spin_until(lambda: False, 0.05)
        return start

    try:
        assert g.spin_until(lambda: odom_pub.get_subscription_count() >= 1
                            and ref_pub.get_subscription_count() >= 1
                            and node.count_subscribers(t['status']) >= 1
                            and node.count_subscribers(t['diagnostics']) >= 1, 5.0)
        run(0.4, send_odom=True, send_ref=True)
        t_ref = last['ref']
        b = run(0.9, send_odom=True, send_ref=False)
        c = run(0.3, send_odom=True, send_ref=True)
        t_odom = last['odom']
        d = run(0.8, send_odom=False, send_ref=False)
    finally:
        g.close()
    expected_active = law(odom_msg, ref_msg)
    states = [s.state for _, s in out]
    # phase A: ACTIVE once both inputs flow, with the law's command
    a_active = [s for _, s in out[:b] if s.state == ACTIVE]
    assert len(a_active) >= 4
    assert all(tuple(s.command_saturated) == (expected_active.rpm, expected_active.bow_rudder_rad,
                                              expected_active.stern_rudder_rad)
               for s in a_active)
    # phase B: ACTIVE* HOLD+ SAFE+ in this order; HOLD repeats the law's last command
    seq = states[b:c]
    first_hold, first_safe = seq.index(HOLD), seq.index(SAFE_STATE)
    assert set(seq[:first_hold]) <= {ACTIVE} and set(seq[first_hold:first_safe]) == {HOLD}
    assert set(seq[first_safe:]) == {SAFE_STATE}
    assert out[b + first_hold][0] - t_ref > hold_s and out[b + first_safe][0] - t_ref > safe_s
    for _, s in out[b:c]:
        if s.state == HOLD:
            assert tuple(s.command_saturated) == tuple(a_active[-1].command_saturated)
        if s.state == SAFE_STATE:
            assert tuple(s.command_saturated) == (SAFE_RPM, 0.0, 0.0)
    # phase C: the reference is fresh again
    assert states[d - 1] == ACTIVE
    # phase D: no odometry: SAFE from the timer, stamped with the node clock
    safe_d = [(tr, s) for tr, s in out[d:] if s.state == SAFE_STATE]
    assert len(safe_d) >= 3 and set(states[d:]) <= {ACTIVE, SAFE_STATE}
    assert all(tr - t_odom > safe_s for tr, _ in safe_d)
    assert all(tuple(s.command_saturated) == (SAFE_RPM, 0.0, 0.0) for _, s in safe_d)
    stamps = [stamp_to_ns(s.header.stamp) for _, s in safe_d]
    assert stamps == sorted(stamps) and stamps[0] > 10**18  # wall-clock ns, not 0
    transitions = [(status_value(s, 'state'), s.level) for s in diags]
    for state, level in (('HOLD', DiagnosticStatus.WARN), ('SAFE', DiagnosticStatus.WARN),
                         ('ACTIVE', DiagnosticStatus.OK)):
        assert (state, level) in transitions
    assert any('no valid odometry' in s.message for s in diags)


def test_lockstep_loop_goes_on_through_an_invalid_reference() -> None:
    """Plant and autopilot in lockstep, the test node playing the path generator with a NaN
    reference at step K: command K is the safe one, the loop runs to the end, and the plant
    state equals an offline loop that applies the safe command at K."""
    steps, k_bad = 30, 10
    t = topics()
    plant = PlantNode(parameter_overrides=[
        Parameter('lockstep.min_subscribers', value=2), Parameter('duration_s', value=3.0),
        Parameter('initial.y_m', value=0.3), Parameter('watchdog.safe_rpm', value=SAFE_RPM),
        *[Parameter(f'topic.{k}', value=t[k]) for k in ('odometry', 'command', 'diagnostics',
                                                         'clock')]])
    autopilot = AutopilotNode(parameter_overrides=[
        Parameter('safe.rpm', value=SAFE_RPM),
        *[Parameter(f'topic.{k}', value=v) for k, v in t.items() if k != 'clock']])
    g = Graph(plant, autopilot, period_s=0.005)
    odoms: dict[int, Odometry] = {}
    statuses: dict[int, SlidingModeStatus] = {}
    ref_pub = g.tester.create_publisher(GuidanceReference, t['reference'], QOS_STREAM)

    def on_odom(m: Odometry) -> None:
        k = stamp_to_ns(m.header.stamp) // DT_NS
        odoms[k] = m
        if k < steps:
            ref_pub.publish(reference(k * DT_NS, heading_rad=math.nan) if k == k_bad
                            else reference(k * DT_NS))

    g.tester.create_subscription(Odometry, t['odometry'], on_odom, QOS_STREAM)
    g.tester.create_subscription(SlidingModeStatus, t['status'],
                                 lambda m: statuses.__setitem__(
                                     stamp_to_ns(m.header.stamp) // DT_NS, m), QOS_STREAM)
    try:
        assert g.spin_until(lambda: len(odoms) > steps and len(statuses) >= steps, 20.0), \
            f'lockstep stalled at {len(odoms)} odometry messages'
    finally:
        g.close()
    assert [statuses[k].state for k in range(steps)] == \
        [SAFE_STATE if k == k_bad else ACTIVE for k in range(steps)]
    assert tuple(statuses[k_bad].command_saturated) == (SAFE_RPM, 0.0, 0.0)
    ref_plant = Plant(VehicleParams.from_thesis(),
                      state0=VehicleState(0.0, U0, 0.0, 0.0, 0.0, 0.0, 0.3))
    ctrl = SlidingModeController(VehicleParams.from_thesis())
    for k in range(steps):
        s = ref_plant.state
        m = odoms[k]
        assert (m.pose.pose.position.x, m.pose.pose.position.y, m.twist.twist.linear.x) == \
            (s.x_m, s.y_m, s.u_m_s), f'step {k}: graph and offline loop differ'
        x = s.as_array()
        x[3] = heading_through_quaternion(s.psi_rad)
        r = reference(k * DT_NS)
        a = np.array([getattr(r, f) for f in REF_FIELDS])
        cmd = SAFE if k == k_bad else ctrl.compute(x, a[0:3], a[3:6], a[6:9]).command
        ref_plant.step(cmd, 0.1)


def test_invalid_parameters_are_refused() -> None:
    for name, value in (('stale.hold_after_s', 0.0), ('stale.safe_after_s', 0.1),
                        ('safe.rpm', -1.0), ('input.max_future_s', math.inf),
                        ('gains', 'nope')):
        with pytest.raises(ValueError, match=name.replace('.', r'\.')):
            AutopilotNode(parameter_overrides=[Parameter(name, value=value)])


# --- fuzz -------------------------------------------------------------------------------------
ANY = st.one_of(st.floats(), st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308,
                                              1e154, 5e-324, 0.0]))


# A message is clean (plausible values), dirty (any float, NaN and inf included) or huge
# (finite but absurd: the law may overflow).
MODES = st.sampled_from(['clean'] * 4 + ['dirty', 'dirty', 'huge'])
HUGE = st.sampled_from([1e308, -1e308, 1e200, -1e154, 1e154, 1e-300])
FRAMES = ['map_ned'] * 12


def field(draw: Any, mode: str, lo: float, hi: float) -> float:
    extra = {'clean': None, 'dirty': ANY, 'huge': HUGE}[mode]
    return draw(st.floats(lo, hi) if extra is None else st.one_of(st.floats(lo, hi), extra))


@st.composite
def odometries(draw: Any) -> Odometry:
    mode = draw(MODES)

    def f(lo: float, hi: float) -> float:
        return field(draw, mode, lo, hi)

    m = Odometry()
    m.header.frame_id = draw(st.sampled_from([*FRAMES, '', 'odom']))
    m.child_frame_id = 'base_link_frd'
    m.pose.pose.position.x, m.pose.pose.position.y = f(-200, 200), f(-200, 200)
    kind = draw(st.sampled_from(['unit'] * 4 + ['scaled', 'random']))
    qx, qy, qz, qw = heading_to_quaternion(draw(st.floats(-10, 10)))
    if kind == 'scaled':
        scale = draw(st.floats(0.998, 1.002))  # both sides of the 1e-3 tolerance
        qx, qy, qz, qw = qx * scale, qy * scale, qz * scale, qw * scale
    elif kind == 'random':
        qx, qy, qz, qw = (draw(ANY) for _ in range(4))
    q = m.pose.pose.orientation
    q.x, q.y, q.z, q.w = qx, qy, qz, qw
    tw = m.twist.twist
    tw.linear.x, tw.linear.y, tw.angular.z = f(-0.5, 2.0), f(-0.3, 0.3), f(-0.5, 0.5)
    return m


@st.composite
def references(draw: Any) -> GuidanceReference:
    mode = draw(MODES)
    m = GuidanceReference()
    m.header.frame_id = draw(st.sampled_from([*FRAMES, '', 'base_link_frd']))
    for name, (lo, hi) in zip(REF_FIELDS, [(-4, 4), (-200, 200), (-200, 200), (-1, 1),
                                          (-2, 2), (-2, 2), (-1, 1), (-1, 1), (-1, 1)],
                              strict=True):
        setattr(m, name, field(draw, mode, lo, hi))
    for name in REF_INFO_FIELDS:
        setattr(m, name, draw(ANY))  # informative fields: garbage must be ignored
    return m


def expected_problems(odom: Odometry, ref: GuidanceReference) -> set[str]:
    """The fields a diagnostic must name (independent of the node's helper)."""
    out = set()
    p, q, tw = odom.pose.pose.position, odom.pose.pose.orientation, odom.twist.twist
    values = {'pose.pose.position.x': p.x, 'pose.pose.position.y': p.y,
              'pose.pose.orientation.x': q.x, 'pose.pose.orientation.y': q.y,
              'pose.pose.orientation.z': q.z, 'pose.pose.orientation.w': q.w,
              'twist.twist.linear.x': tw.linear.x, 'twist.twist.linear.y': tw.linear.y,
              'twist.twist.angular.z': tw.angular.z}
    bounds = {'pose.pose.position.x': 1e6, 'pose.pose.position.y': 1e6,
              'twist.twist.linear.x': 100.0, 'twist.twist.linear.y': 100.0,
              'twist.twist.angular.z': 100.0}  # docs: |position| <= 1e6 m, speeds <= 100
    out |= {'odometry.' + k for k, v in values.items()
            if not math.isfinite(v) or abs(v) > bounds.get(k, math.inf)}
    if all(math.isfinite(v) for v in (q.x, q.y, q.z, q.w)):
        norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
        if not abs(norm - 1.0) <= 1e-3:
            out.add('odometry.pose.pose.orientation')
    for kind, m in (('odometry', odom), ('reference', ref)):
        if m is not None and m.header.frame_id != 'map_ned':
            out.add(f'{kind}.header.frame_id')
        if m is not None and m.header.stamp.nanosec >= 10**9:
            out.add(f'{kind}.header.stamp.nanosec')
    if ref is not None:
        ref_bounds = dict(zip(REF_FIELDS, (1e4, 1e6, 1e6, 100, 100, 100, 1e3, 1e3, 1e3),
                              strict=True))
        out |= {'reference.' + k for k in REF_FIELDS if not math.isfinite(getattr(ref, k))
                or abs(getattr(ref, k)) > ref_bounds[k]}
    return out


def check_outputs(c: Captured, n_cmd: int) -> None:
    """Every command and status published since ``n_cmd`` is finite and within the limits."""
    for m, s in zip(c.commands[n_cmd:], c.statuses[n_cmd:], strict=False):
        assert 0.0 <= m.propeller_rpm <= LIMITS.rpm_max
        assert abs(m.bow_rudder_rad) <= LIMITS.rudder_limit_rad
        assert abs(m.stern_rudder_rad) <= LIMITS.rudder_limit_rad
        assert all(math.isfinite(v) for v in [*s.sigma, *s.command_unsaturated,
                                              *s.command_saturated])
        assert tuple(s.command_saturated) == (m.propeller_rpm, m.bow_rudder_rad,
                                              m.stern_rudder_rad)


def check_answer(c: Captured, odom: Odometry, ref: GuidanceReference | None,
                 n_cmd: int, n_diag: int) -> None:
    """One new answer: SAFE + diagnostic naming exactly the bad fields, or the law's output."""
    assert len(c.commands) == n_cmd + 1
    state, cmd = c.statuses[-1].state, as_command(c.commands[-1])
    fields = rejected_fields(c.diagnostics[n_diag:])
    bad = expected_problems(odom, ref)
    if bad:
        assert state == SAFE_STATE and cmd == SAFE and fields == [bad]
    elif state == SAFE_STATE:  # finite but absurd inputs: the law overflowed
        assert cmd == SAFE and fields == [{'sliding_mode'}]
    else:
        assert not fields


STAMP_KINDS = st.sampled_from(['next'] * 5 + ['repeat', 'stale', 'gap', 'future', 'negative',
                                              'random'])
ORDERS = st.sampled_from(['odom_ref', 'ref_odom', 'odom', 'ref'])
RANDOM_STAMP = st.builds(Time, sec=st.integers(-2**31, 2**31 - 1),
                         nanosec=st.one_of(st.integers(0, 10**9 - 1),
                                           st.integers(0, 2**32 - 1)))  # may be unnormalized
FUZZ = settings(max_examples=450, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


def test_fuzz_lockstep(make_autopilot) -> None:
    # every rejection published: each diagnostic names its fields
    c = make_autopilot(**{'diagnostics.throttle_s': 0.0})
    max_future = seconds_to_ns(1.0)  # input.max_future_s default
    answers: list[tuple[int, Odometry, GuidanceReference]] = []
    answer = c.node._answer

    def recording_answer(stamp: int, odom: Odometry, ref: GuidanceReference) -> None:
        answers.append((stamp, odom, ref))
        answer(stamp, odom, ref)

    c.node._answer = recording_answer

    def feed(callback: Callable[[Any], None], msg: Any) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        cached, last = c.node._answers.get(stamp), c.node._last_answered
        n_cmd, n_diag, n_ans = len(c.commands), len(c.diagnostics), len(answers)
        callback(msg)
        check_outputs(c, n_cmd)
        if cached is not None:  # idempotent: the cached answer again, nothing new
            assert len(c.commands) == n_cmd + 1 and c.commands[-1] is cached[0]
            assert len(c.diagnostics) == n_diag and len(answers) == n_ans
        elif len(answers) > n_ans:
            _, odom, ref = answers[-1]
            check_answer(c, odom, ref, n_cmd, n_diag)
        else:
            assert len(c.commands) == n_cmd
            fields = rejected_fields(c.diagnostics[n_diag:])
            if fields:
                assert fields == [{'header.stamp'}]
                assert stamp < 0 or not 0 <= stamp - (last or 0) <= max_future
            else:  # waiting for the other input of this step
                assert c.node._odometry.get(stamp) is None \
                    or c.node._references.get(stamp) is None

    @FUZZ
    @given(odom=odometries(), ref=references(), kind=STAMP_KINDS, order=ORDERS,
           n=st.integers(1, 30), random=RANDOM_STAMP)
    def run(odom: Odometry, ref: GuidanceReference, kind: str, order: str, n: int,
            random: Time) -> None:
        last = c.node._last_answered or 0
        stamp = {'next': last + DT_NS, 'repeat': last, 'stale': last - n * DT_NS,
                 'gap': last + n * DT_NS, 'future': last + max_future + n,
                 'negative': -n}.get(kind)
        odom.header.stamp = ref.header.stamp = random if stamp is None else ns_to_stamp(stamp)
        for which in order.split('_'):
            if which == 'odom':
                feed(c.node._on_odometry, odom)
                tried('autopilot odometry (lockstep)')
            else:
                feed(c.node._on_reference, ref)
                tried('autopilot reference (lockstep)')

    run()
    states = [s.state for s in c.statuses]
    assert states.count(ACTIVE) > 50 and states.count(SAFE_STATE) > 50  # both paths covered


def test_fuzz_realtime(make_autopilot) -> None:
    hold_s, safe_s = 0.3, 1.0  # defaults; the ages below stay >= 0.1 s away from both
    # every rejection published: each diagnostic names its fields
    c = make_autopilot(lockstep=False, **{'diagnostics.throttle_s': 0.0})

    @FUZZ
    @given(odom=odometries(), ref=references(), send_ref=st.sampled_from([True] * 5 + [False]),
           age_s=st.sampled_from([0.0, 0.0, 0.6, 0.6, 2.0]), random=RANDOM_STAMP,
           fresh=st.sampled_from([True] * 5 + [False]))
    def run(odom: Odometry, ref: GuidanceReference, send_ref: bool, age_s: float,
            random: Time, fresh: bool) -> None:
        # fresh: stamped by the clock (valid); else a random stamp: with overwhelming
        # probability in the far future or older than the last accepted one (rejected)
        stamp = c.node.get_clock().now().to_msg() if fresh else random
        odom.header.stamp = ref.header.stamp = stamp
        c.node._invalid_safe_wall = -math.inf  # one call per example: no rate limit here
        stamp_field = set() if fresh else {'odometry.header.stamp'}
        if send_ref:
            n_cmd, n_diag = len(c.commands), len(c.diagnostics)
            c.node._on_reference(ref)
            assert len(c.commands) == n_cmd  # a reference alone never commands
            bad = expected_problems(odometry(0), ref) | (set() if fresh
                                                        else {'reference.header.stamp'})
            assert rejected_fields(c.diagnostics[n_diag:]) == ([bad] if bad else [])
            assert (c.node._last_ref is ref) == (not bad)
            tried('autopilot reference (real time)')
        # age the last accepted reference (the node measures ages on time.monotonic)
        if c.node._last_ref is not None:
            c.node._last_ref_wall = time.monotonic() - age_s
        last_ref, last_cmd = c.node._last_ref, c.node._last_cmd
        n_cmd, n_diag = len(c.commands), len(c.diagnostics)
        c.node._on_odometry(odom)
        check_outputs(c, n_cmd)
        state, cmd = c.statuses[-1].state, as_command(c.commands[-1])
        if fresh:  # a rejected stamp is never copied: the SAFE answer carries the clock
            assert stamp_to_ns(c.commands[-1].header.stamp) == stamp_to_ns(stamp)
        fields = rejected_fields(c.diagnostics[n_diag:])
        bad = expected_problems(odom, None) | stamp_field
        if bad:
            assert state == SAFE_STATE and cmd == SAFE and fields == [bad]
        elif last_ref is None or age_s > safe_s:
            assert state == SAFE_STATE and cmd == SAFE and not fields
        elif age_s > hold_s:
            assert state == HOLD and cmd == last_cmd and not fields
        else:
            check_answer(c, odom, last_ref, n_cmd, n_diag)
        tried('autopilot odometry (real time)')

    run()
    states = [s.state for s in c.statuses]
    assert min(states.count(ACTIVE), states.count(HOLD), states.count(SAFE_STATE)) > 20
