"""Vehicle-contract conformance checks: what any plant or vehicle bridge must honour.

The *vehicle side* is whatever publishes ``/auv/odometry`` and subscribes
``/auv/actuator_command`` (docs/CONTRACT.md): the ``plant`` node, or ``vehicle_bridge`` in front
of a vehicle or of ``auv-vehicle-emulator``. It runs in its own processes; the checks drive it
from an in-process test node, :class:`Probe`, as the autopilot would, and raise
:class:`ConformanceError` (an ``AssertionError``) naming the rule that was broken, followed by
the vehicle side's output. docs/conformance.md states the rules for a vehicle integrator.

Entry points: :func:`run_lockstep_checks` (rules 1-4, vehicle started with ``lockstep:=true``)
and :func:`run_realtime_checks` (rules 1, 4 and 5, ``lockstep:=false``). The ``check_*`` functions
can be used one at a time. Frames: pose in ``map_ned`` (x north, y east, heading clockwise from
north), twist in ``base_link_frd`` (u forward, v starboard, r positive clockwise seen from above).
"""
from __future__ import annotations

import itertools
import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NoReturn

import rclpy
from auv_msgs.msg import ActuatorCommand
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from auv_common.frames import quaternion_to_heading, FRAME_BODY, FRAME_MAP
from auv_common.ros.qos import QOS_STREAM
from auv_common.topics import TOPICS
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns

__all__ = ['ConformanceError', 'VehicleEndpoint', 'Tolerances', 'Probe', 'OdomSample',
           'LockstepRecord', 'RealtimeRecord', 'run_lockstep_checks', 'run_realtime_checks',
           'CRUISE', 'TURN']

Command = tuple[float, float, float]  # propeller rpm, bow rudder rad, stern rudder rad
#: 435 rpm holds the initial 2 ft/s (0.6096 m/s) of the AUV II within 0.03 %, rudders 0.
CRUISE: Command = (435.0, 0.0, 0.0)
#: Bow +10 deg, stern -10 deg: a starboard (clockwise, r > 0) turn in the project's convention.
TURN: Command = (435.0, math.radians(10.0), math.radians(-10.0))
_WARN = int.from_bytes(DiagnosticStatus.WARN, 'little')


class ConformanceError(AssertionError):
    """A vehicle side broke a rule of the vehicle contract."""


@dataclass(frozen=True)
class VehicleEndpoint:
    """The running vehicle side under test, as the checks see it (times in wall seconds).

    Attributes:
        name: label used in failure messages.
        node_name: ROS node that owns the odometry publisher ('plant', 'vehicle_bridge').
        lockstep: the mode the vehicle side was started in.
        dt_s: control step (lockstep stamps are k * dt_s; real time: the odometry period).
        resend_timeout_s: lockstep: the longest re-send timeout on the vehicle side.
        watchdog_timeout_s: real time: command age after which the safe command must apply.
        watchdog_period_s: real time: upper bound of how often the vehicle side checks it.
        initial: expected first state (u, v, r, heading, x, y), SI, or None when unknown.
        logs: returns the vehicle side's output so far (appended to failure messages).
    """

    name: str
    node_name: str
    lockstep: bool
    dt_s: float = 0.1
    resend_timeout_s: float = 1.0
    watchdog_timeout_s: float = 0.5
    watchdog_period_s: float = 0.1
    initial: tuple[float, float, float, float, float, float] | None = None
    odometry_topic: str = TOPICS['odometry']
    command_topic: str = TOPICS['command']
    clock_topic: str = TOPICS['clock']
    diagnostics_topic: str = TOPICS['diagnostics']
    logs: Callable[[], str] = field(default=lambda: '', compare=False)

    @property
    def dt_ns(self) -> int:
        """The control step in integer ns."""
        return round(self.dt_s * 1e9)


@dataclass(frozen=True)
class Tolerances:
    """Stated tolerances of the checks (defaults: the simulated AUV II; reasons inline)."""

    # a yaw-only unit quaternion built from a double heading: rounding only
    quaternion: float = 1e-9
    # the simulated vehicle starts exactly at its configured state (values cross exactly)
    initial: float = 0.0
    # x after 50 CRUISE steps vs U0 * 5 s: the model is 0.6 mm (0.02 %) off; 1 % for a vehicle
    # whose equilibrium rpm for 2 ft/s differs a little
    straight_x_rel: float = 0.01
    # zero rudders give no side force in the symmetric model: y and heading stay 0 (rounding)
    straight_y_m: float = 1e-9
    straight_heading_rad: float = 1e-9
    # r after 2 s of TURN from straight: 0.066 rad/s in the model; half of it
    min_turn_rate_rad_s: float = 0.03
    # yaw-rate change on the step of a replaced invalid command during a turn: the safe command
    # (rudders 0) gives -0.006 rad/s in the model, full opposite rudder -0.024 and the held
    # TURN +0.001: the rate must not rise and must not drop by more than twice the safe value
    invalid_max_drop_rad_s: float = 0.012
    # real time: 10 Hz +- 1 Hz over the whole run (> 6 s; late timer callbacks on a loaded
    # 2-core machine shift the mean by ~2 %, periods missed under overload lower it)
    rate_hz: float = 1.0
    rate_window_s: float = 3.0  # CRUISE before the watchdog phase
    # real time: r after 1 s of TURN from CRUISE is 0.044 rad/s in the model; half of it
    min_realtime_turn_rate_rad_s: float = 0.02
    # scheduling delay allowed on top of timeout + one check period (loaded 2-core runner)
    watchdog_margin_s: float = 0.2
    # r ~1.2 s after the trip vs its peak: ~0.45 in the model (rpm 0, rudders 0)
    decay_ratio: float = 0.75
    # process start + discovery, and one lockstep round trip (ms normally), on a loaded machine
    startup_timeout_s: float = 30.0
    step_timeout_s: float = 10.0


@dataclass(frozen=True)
class OdomSample:
    """One received odometry: monotonic arrival time, stamp, frames and every pose/twist value
    (position xyz, orientation xyzw, linear xyz, angular xyz)."""

    t_rx_s: float
    stamp_ns: int
    frame_id: str
    child_frame_id: str
    values: tuple[float, ...]

    @property
    def x_m(self) -> float:
        return self.values[0]

    @property
    def y_m(self) -> float:
        return self.values[1]

    @property
    def u_m_s(self) -> float:
        return self.values[7]

    @property
    def r_rad_s(self) -> float:
        return self.values[12]

    @property
    def heading_rad(self) -> float:
        return quaternion_to_heading(*self.values[3:7])


@dataclass(frozen=True)
class DiagSample:
    """One received DiagnosticStatus (level as int)."""

    t_rx_s: float
    level: int
    name: str
    message: str


@dataclass(frozen=True)
class LockstepRecord:
    """Outcome of :func:`run_lockstep_checks`."""

    odometry: dict[int, tuple[float, ...]]  # stamp ns -> values of that step
    resend_interval_s: float                 # longest silence before a re-send (steps 0, 50)
    round_trip_ms: list[float]               # command k published -> odometry k+1 received
    invalid_outcomes: list[str]              # 'safe command applied' or 'ignored'
    diagnostics: list[str]                   # messages of the invalid-command diagnostics
    start_s: float                           # vehicle endpoints discovered -> odometry 0


@dataclass(frozen=True)
class RealtimeRecord:
    """Outcome of :func:`run_realtime_checks` (rates in Hz, times in s)."""

    rate_rx_hz: float
    rate_stamp_hz: float
    samples: int
    max_gap_s: float             # longest silence between two odometry
    watchdog_reaction_s: float   # last command published -> first odometry with r falling
    watchdog_diag_s: float       # last command published -> watchdog WARN received
    peak_r_rad_s: float
    final_r_rad_s: float
    invalid_diagnostic: str      # message of the NaN/inf diagnostic


class Probe:
    """In-process test node in its own rclpy context: records odometry, /clock, diagnostics
    and the commands it publishes (QOS_STREAM on every topic)."""

    def __init__(self, endpoint: VehicleEndpoint, *, name: str = 'conformance_probe') -> None:
        self.endpoint = endpoint
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.odometry: list[OdomSample] = []
        self.clock_ns: list[int] = []
        self.diagnostics: list[DiagSample] = []
        self.sent: list[tuple[float, int, Command]] = []  # (monotonic s, stamp ns, command)
        node, ep = self.node, endpoint
        self.subscription = node.create_subscription(Odometry, ep.odometry_topic,
                                                     self._on_odom, QOS_STREAM)
        node.create_subscription(Clock, ep.clock_topic,
                                 lambda m: self.clock_ns.append(stamp_to_ns(m.clock)),
                                 QOS_STREAM)
        node.create_subscription(DiagnosticArray, ep.diagnostics_topic, self._on_diag,
                                 QOS_STREAM)
        self.publisher = node.create_publisher(ActuatorCommand, ep.command_topic, QOS_STREAM)

    def _on_odom(self, m: Odometry) -> None:
        p, q, tw = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w, tw.linear.x, tw.linear.y, tw.linear.z,
                  tw.angular.x, tw.angular.y, tw.angular.z)
        self.odometry.append(OdomSample(time.monotonic(), stamp_to_ns(m.header.stamp),
                                        m.header.frame_id, m.child_frame_id, values))

    def _on_diag(self, m: DiagnosticArray) -> None:
        now = time.monotonic()
        for s in m.status:
            self.diagnostics.append(DiagSample(now, int.from_bytes(s.level, 'little'), s.name,
                                               s.message))

    def close(self) -> None:
        """Destroy the node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def spin_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Spin until ``done()`` or the timeout; returns ``done()``."""
        end = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() >= end:
                return False
            self.executor.spin_once(timeout_sec=0.002)
        return True

    def spin_for(self, duration_s: float) -> None:
        """Spin (record) for ``duration_s``."""
        self.spin_until(lambda: False, duration_s)

    def publish(self, stamp_ns: int, command: Command) -> float:
        """Publish one command stamped ``stamp_ns``; returns the monotonic publish time."""
        msg = ActuatorCommand()
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.header.frame_id = FRAME_BODY
        msg.propeller_rpm, msg.bow_rudder_rad, msg.stern_rudder_rad = command
        self.publisher.publish(msg)
        t = time.monotonic()
        self.sent.append((t, stamp_ns, command))
        return t

    def fail(self, rule: str, detail: str) -> NoReturn:
        """Raise ConformanceError with the vehicle side's output."""
        raise ConformanceError(f'{self.endpoint.name}: {rule}: {detail}\n--- vehicle side '
                               f'output (tail) ---\n{self.endpoint.logs()[-4000:]}')

    def require(self, ok: bool, rule: str, detail: str | Callable[[], str]) -> None:
        """``fail`` unless ``ok``."""
        if not ok:
            self.fail(rule, detail() if callable(detail) else detail)

    def max_stamp(self) -> int:
        """Newest odometry stamp received (-1 before any)."""
        return max((s.stamp_ns for s in self.odometry), default=-1)

    def first(self, stamp_ns: int) -> OdomSample:
        """The first odometry received with ``stamp_ns``."""
        return next(s for s in self.odometry if s.stamp_ns == stamp_ns)


# --- rule 1: topics, types, frames, QoS ----------------------------------------------------
#: rmw_fastrtps names an endpoint's node from the ros_discovery_info topic; here that name was
#: seen to stay unknown for > 30 s now and then, while the endpoint itself was discovered.
_UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'


def _of_vehicle(ep: VehicleEndpoint, infos: list) -> list:  # type: ignore[type-arg]
    """Endpoints of the vehicle node, or of a node whose name the graph has not learnt yet (the
    probe has its own context: no stale endpoints, and it neither publishes odometry or /clock
    nor subscribes the command)."""
    return [i for i in infos if i.node_name in (ep.node_name, _UNKNOWN_NODE)]


def check_message(probe: Probe, s: OdomSample, tol: Tolerances) -> None:
    """Frames map_ned / base_link_frd, every value finite, a unit yaw-only quaternion."""
    probe.require((s.frame_id, s.child_frame_id) == (FRAME_MAP, FRAME_BODY), '1 frames',
                  f'frame_id {s.frame_id!r}, child_frame_id {s.child_frame_id!r}')
    probe.require(all(math.isfinite(v) for v in s.values), '4 finite odometry',
                  f'stamp {s.stamp_ns}: {s.values}')
    qx, qy, qz, qw = s.values[3:7]
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    probe.require(abs(norm - 1.0) <= tol.quaternion and max(abs(qx), abs(qy)) <= tol.quaternion,
                  '1 unit yaw-only quaternion', f'q = {(qx, qy, qz, qw)}, |q| = {norm!r}')


def check_graph(probe: Probe, tol: Tolerances) -> float:
    """Odometry published as nav_msgs/Odometry (reliable) and the command subscribed as
    auv_msgs/ActuatorCommand (reliable) by the vehicle node; in lockstep /clock published as
    rosgraph_msgs/Clock (reliable). Returns the monotonic time they were all discovered."""
    ep, node = probe.endpoint, probe.node

    def mine(infos: list) -> list:  # type: ignore[type-arg]
        return _of_vehicle(ep, infos)

    def found() -> bool:
        return bool(mine(node.get_publishers_info_by_topic(ep.odometry_topic))
                    and mine(node.get_subscriptions_info_by_topic(ep.command_topic))
                    and (not ep.lockstep
                         or mine(node.get_publishers_info_by_topic(ep.clock_topic))))

    def seen() -> str:
        pubs, subs = node.get_publishers_info_by_topic, node.get_subscriptions_info_by_topic
        return (f'node {ep.node_name!r} lacks an odometry/clock publisher or a command '
                f'subscription; seen: {ep.odometry_topic} publishers '
                f'{[i.node_name for i in pubs(ep.odometry_topic)]}, {ep.command_topic} '
                f'subscriptions {[i.node_name for i in subs(ep.command_topic)]}, '
                f'{ep.clock_topic} publishers {[i.node_name for i in pubs(ep.clock_topic)]}, '
                f'nodes {node.get_node_names()}, odometry received {len(probe.odometry)}')

    probe.require(probe.spin_until(found, tol.startup_timeout_s), '1 graph', seen)
    t_found = time.monotonic()
    for topic, kind, infos, type_ in (
            (ep.odometry_topic, 'publisher', node.get_publishers_info_by_topic,
             'nav_msgs/msg/Odometry'),
            (ep.command_topic, 'subscription', node.get_subscriptions_info_by_topic,
             'auv_msgs/msg/ActuatorCommand'),
            (ep.clock_topic, 'publisher', node.get_publishers_info_by_topic,
             'rosgraph_msgs/msg/Clock')):
        if topic == ep.clock_topic and not ep.lockstep:
            continue
        found_infos = mine(infos(topic))
        probe.require(len(found_infos) == 1 or kind == 'subscription', f'1 one {kind}',
                      f'{len(found_infos)} {kind}s of {ep.node_name} on {topic}')
        for info in found_infos:
            probe.require(info.topic_type == type_, f'1 type of {topic}',
                          f'{info.topic_type} instead of {type_}')
            probe.require(info.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
                          f'1 QoS of {topic}', f'{kind} reliability '
                          f'{info.qos_profile.reliability!r}, expected RELIABLE')
    return t_found


def check_no_clock(probe: Probe) -> None:
    """Real time: the vehicle node publishes no /clock (call once discovery has settled)."""
    ep = probe.endpoint
    pubs = _of_vehicle(ep, probe.node.get_publishers_info_by_topic(ep.clock_topic))
    probe.require(not pubs, '1 no /clock in real time',
                  f'{ep.node_name} publishes {ep.clock_topic} in real time')


def wait_first_odometry(probe: Probe, tol: Tolerances) -> OdomSample:
    """The first odometry (start + discovery within ``tol.startup_timeout_s``)."""
    probe.require(probe.spin_until(lambda: bool(probe.odometry), tol.startup_timeout_s),
                  '2 start', lambda: f'no odometry within {tol.startup_timeout_s} s; matched: '
                  f'{probe.subscription.get_publisher_count()} odometry publishers, '
                  f'{probe.publisher.get_subscription_count()} command subscriptions')
    return probe.odometry[0]


def check_start(probe: Probe, tol: Tolerances) -> OdomSample:
    """Step 0 stamped 0 (the initial state) comes once the probe's subscription matched."""
    first = wait_first_odometry(probe, tol)
    check_message(probe, first, tol)
    probe.require(first.stamp_ns == 0, '2 step 0', f'first odometry stamped {first.stamp_ns}')
    ep = probe.endpoint
    if ep.initial is not None:
        got = (first.u_m_s, first.values[8], first.r_rad_s, first.heading_rad, first.x_m,
               first.y_m)
        probe.require(all(abs(a - b) <= tol.initial
                          for a, b in zip(got, ep.initial, strict=False)),
                      '2 initial state', f'(u, v, r, heading, x, y) {got} != {ep.initial}')
    return first


# --- rule 2: lockstep ----------------------------------------------------------------------
def step(probe: Probe, k: int, command: Command, tol: Tolerances) -> OdomSample:
    """Command k -> exactly one new step, odometry k+1; a re-sent odometry k is answered again
    with command k (as the graph's nodes do)."""
    ep = probe.endpoint
    t0 = probe.publish(k * ep.dt_ns, command)
    answered = sum(1 for s in probe.odometry if s.stamp_ns == k * ep.dt_ns)

    def done() -> bool:
        nonlocal answered
        resends = [s for s in probe.odometry if s.stamp_ns == k * ep.dt_ns]
        for _ in resends[answered:]:
            probe.publish(k * ep.dt_ns, command)
        answered = len(resends)
        return probe.max_stamp() > k * ep.dt_ns

    probe.require(probe.spin_until(done, tol.step_timeout_s), '2 command advances one step',
                  f'no odometry {(k + 1) * ep.dt_ns} within {tol.step_timeout_s} s of command '
                  f'{k * ep.dt_ns}')
    new = {s.stamp_ns for s in probe.odometry if s.t_rx_s > t0 and s.stamp_ns > k * ep.dt_ns}
    probe.require(new == {(k + 1) * ep.dt_ns}, '2 command advances one step',
                  f'command {k * ep.dt_ns} gave stamps {sorted(new)}')
    return probe.first((k + 1) * ep.dt_ns)


def check_no_advance(probe: Probe, k: int, rule: str, tol: Tolerances) -> None:
    """Spin at least one re-send timeout + 0.3 s and until odometry k came again: the vehicle
    must stay at step k (and keep re-sending it)."""
    ep, t0 = probe.endpoint, time.monotonic()

    def done() -> bool:
        return time.monotonic() >= t0 + ep.resend_timeout_s + 0.3 and any(
            s.stamp_ns == k * ep.dt_ns and s.t_rx_s > t0 for s in probe.odometry)

    resent = probe.spin_until(done, ep.resend_timeout_s + tol.step_timeout_s)
    probe.require(probe.max_stamp() == k * ep.dt_ns, rule,
                  f'advanced to {probe.max_stamp()} while at step {k * ep.dt_ns}')
    probe.require(resent, '2 re-send', f'odometry {k * ep.dt_ns} not re-sent')


def check_resend(probe: Probe, k: int, tol: Tolerances) -> float:
    """Without a command, odometry k is re-sent (same stamp and content); no advance.
    Returns the silence before the re-send (s)."""
    ep = probe.endpoint
    before = [s for s in probe.odometry if s.stamp_ns == k * ep.dt_ns]
    probe.require(probe.spin_until(lambda: sum(s.stamp_ns == k * ep.dt_ns
                                               for s in probe.odometry) > len(before),
                                   ep.resend_timeout_s + tol.step_timeout_s),
                  '2 re-send', f'odometry {k * ep.dt_ns} not re-sent')
    again = [s for s in probe.odometry if s.stamp_ns == k * ep.dt_ns][len(before)]
    probe.require(again.values == before[0].values, '2 re-send',
                  'the re-sent odometry differs from the first')
    probe.require(probe.max_stamp() == k * ep.dt_ns, '2 no advance without command',
                  f'advanced to {probe.max_stamp()}')
    return again.t_rx_s - before[-1].t_rx_s


def check_future_command(probe: Probe, k: int, tol: Tolerances) -> None:
    """A command stamped 3 steps ahead is ignored."""
    probe.publish((k + 3) * probe.endpoint.dt_ns, CRUISE)
    check_no_advance(probe, k, '2 future command ignored', tol)


def check_repeated_commands(probe: Probe, k: int, earlier: list[int], tol: Tolerances) -> None:
    """Commands for already answered steps (each in ``earlier``) do not advance again."""
    for j in earlier:
        probe.publish(j * probe.endpoint.dt_ns, CRUISE)
    check_no_advance(probe, k, '2 repeated command does not advance', tol)


def check_flood(probe: Probe, k: int, command: Command, tol: Tolerances, n: int = 200) -> None:
    """n commands for step k in a burst advance exactly one step."""
    for _ in range(n):
        probe.publish(k * probe.endpoint.dt_ns, command)
    step(probe, k, command, tol)  # its own publish is the (n+1)-th
    check_no_advance(probe, k + 1, f'4 flood of {n} commands advances one step', tol)


# --- rule 3: physics through the contract ----------------------------------------------------
def check_straight(probe: Probe, k0: int, k1: int, u0: float, tol: Tolerances) -> None:
    """CRUISE from (u0, heading 0): x advances u0 * t, y and heading stay 0."""
    a, b = probe.first(k0 * probe.endpoint.dt_ns), probe.first(k1 * probe.endpoint.dt_ns)
    t = (b.stamp_ns - a.stamp_ns) * 1e-9
    probe.require(abs((b.x_m - a.x_m) - u0 * t) <= tol.straight_x_rel * u0 * t,
                  '3 straight run', f'x advanced {b.x_m - a.x_m!r} m in {t} s, expected '
                  f'{u0 * t!r} +- {tol.straight_x_rel:.0%}')
    probe.require(abs(b.y_m - a.y_m) <= tol.straight_y_m
                  and abs(b.heading_rad) <= tol.straight_heading_rad, '3 straight run',
                  f'y {b.y_m!r} m, heading {b.heading_rad!r} rad after {t} s at zero rudder')


def check_turn(probe: Probe, k0: int, k1: int, tol: Tolerances) -> None:
    """TURN (bow +10, stern -10 deg): r > 0 and growing, heading increasing (clockwise)."""
    dt = probe.endpoint.dt_ns
    r = [probe.first(k * dt).r_rad_s for k in range(k0 + 1, k1 + 1)]
    probe.require(all(x > 0.0 for x in r) and all(b > a for a, b in itertools.pairwise(r)),
                  '3 turn to starboard', f'yaw rates {r}')
    probe.require(r[-1] >= tol.min_turn_rate_rad_s
                  and probe.first(k1 * dt).heading_rad > probe.first(k0 * dt).heading_rad,
                  '3 turn to starboard', f'r {r[-1]!r} rad/s < {tol.min_turn_rate_rad_s}')


# --- rule 4: safety --------------------------------------------------------------------------
def check_invalid_command(probe: Probe, k: int, bad: Command, fallback: Command,
                          tol: Tolerances) -> tuple[int, str, str]:
    """A NaN/inf command during a turn: the safe command applied (one step, the yaw rate does
    not rise nor drop more than ``tol.invalid_max_drop_rad_s``) or ignored (no advance; then
    ``fallback`` is sent for step k); a diagnostic >= WARN in both cases.

    Returns (the step reached, the outcome, the diagnostic message)."""
    ep = probe.endpoint
    before = probe.first(k * ep.dt_ns)
    t0 = probe.publish(k * ep.dt_ns, bad)
    advanced = probe.spin_until(lambda: probe.max_stamp() > k * ep.dt_ns,
                                ep.resend_timeout_s + 0.5)
    probe.require(probe.spin_until(lambda: any(d.t_rx_s > t0 and d.level >= _WARN
                                               for d in probe.diagnostics),
                                   tol.step_timeout_s),
                  '4 invalid command diagnosed', f'no diagnostic >= WARN after {bad}')
    diag = next(d for d in probe.diagnostics if d.t_rx_s > t0 and d.level >= _WARN)
    if not advanced:
        step(probe, k, fallback, tol)
        return k + 1, 'ignored', diag.message
    after = probe.first((k + 1) * ep.dt_ns)
    probe.require(probe.max_stamp() == (k + 1) * ep.dt_ns, '4 invalid command: one step',
                  f'advanced to {probe.max_stamp()}')
    check_message(probe, after, tol)
    dr = after.r_rad_s - before.r_rad_s
    probe.require(-tol.invalid_max_drop_rad_s <= dr <= 0.0, '4 invalid command: rudders 0',
                  f'{bad} at r = {before.r_rad_s!r} rad/s changed r by {dr!r} rad/s')
    return k + 1, 'safe command applied', diag.message


def check_lockstep_history(probe: Probe, tol: Tolerances) -> None:
    """Over the whole run: every message well formed; stamps 0, dt, 2 dt, ... without gaps and
    never going back; a re-sent step has identical content; step k+1 only after command k;
    /clock carries exactly the odometry stamps."""
    ep = probe.endpoint
    for s in probe.odometry:
        check_message(probe, s, tol)
    stamps = [s.stamp_ns for s in probe.odometry]
    probe.require(stamps == sorted(stamps), '2 stamps never go back', f'{stamps}')
    distinct = sorted(set(stamps))
    probe.require(distinct == [k * ep.dt_ns for k in range(len(distinct))], '2 stamps k*dt',
                  f'{distinct}')
    for s in probe.odometry:
        probe.require(s.values == probe.first(s.stamp_ns).values, '2 re-send identical',
                      f'odometry {s.stamp_ns} was sent with different content')
    for stamp in distinct[1:]:
        t_cmd = min((t for t, c, _ in probe.sent if c == stamp - ep.dt_ns), default=math.inf)
        probe.require(probe.first(stamp).t_rx_s > t_cmd, '2 step only after its command',
                      f'odometry {stamp} arrived before command {stamp - ep.dt_ns} was sent')
    probe.require(probe.spin_until(lambda: set(distinct) <= set(probe.clock_ns), 5.0),
                  '1 /clock in lockstep', lambda: f'missing clock stamps '
                  f'{sorted(set(distinct) - set(probe.clock_ns))[:5]}')
    probe.require(set(probe.clock_ns) <= set(distinct), '1 /clock = odometry stamps',
                  f'clock stamps without odometry {sorted(set(probe.clock_ns) - set(distinct))}')


def run_lockstep_checks(probe: Probe, tol: Tolerances = Tolerances(), *,
                        u0_m_s: float = 0.6096) -> LockstepRecord:
    """Rules 1-4 in lockstep: ~80 steps, a few re-send timeouts of waiting."""
    ep = probe.endpoint
    t_found = check_graph(probe, tol)
    first = check_start(probe, tol)
    resend_s = check_resend(probe, 0, tol)
    check_future_command(probe, 0, tol)
    for k in range(5):
        step(probe, k, CRUISE, tol)
    check_repeated_commands(probe, 5, [4, 1], tol)
    check_flood(probe, 5, CRUISE, tol)
    for k in range(6, 50):
        step(probe, k, CRUISE, tol)
    check_straight(probe, 0, 50, u0_m_s, tol)
    resend_s = max(resend_s, check_resend(probe, 50, tol))
    for k in range(50, 70):
        step(probe, k, TURN, tol)
    check_turn(probe, 50, 70, tol)
    k, outcomes, diags = 70, [], []
    for bad in ((math.nan, TURN[1], TURN[2]), (CRUISE[0], math.inf, -math.inf)):
        k, outcome, message = check_invalid_command(probe, k, bad, TURN, tol)
        outcomes.append(outcome)
        diags.append(message)
    for _ in range(3):  # the loop goes on after invalid commands
        step(probe, k, TURN, tol)
        k += 1
    check_lockstep_history(probe, tol)
    round_trip = []
    for stamp in sorted({s.stamp_ns for s in probe.odometry})[1:]:
        t_cmd = max(t for t, c, _ in probe.sent if c == stamp - ep.dt_ns
                    and t < probe.first(stamp).t_rx_s)
        round_trip.append((probe.first(stamp).t_rx_s - t_cmd) * 1e3)
    return LockstepRecord({s.stamp_ns: s.values for s in reversed(probe.odometry)}, resend_s,
                          round_trip, outcomes, diags, max(0.0, first.t_rx_s - t_found))


# --- rule 5: real time -------------------------------------------------------------------
def _answer(probe: Probe, command: Command, stop: Callable[[int], bool]) -> int:
    """Answer every new odometry with ``command`` stamped as it, until ``stop(answers)``."""
    seen, answers = len(probe.odometry), 0

    def done() -> bool:
        nonlocal seen, answers
        for s in probe.odometry[seen:]:
            probe.publish(s.stamp_ns, command)
            answers += 1
        seen = len(probe.odometry)
        return stop(answers)

    t0, n0 = time.monotonic(), len(probe.odometry)
    probe.require(probe.spin_until(done, 20.0), '5 real time', lambda: (
        f'{answers} odometry answered with {command} in {time.monotonic() - t0:.1f} s '
        f'({len(probe.odometry) - n0} received, {len(probe.odometry)} in all); last '
        f'diagnostics {[d.message for d in probe.diagnostics[-3:]]}'))
    return answers


def run_realtime_checks(probe: Probe, tol: Tolerances = Tolerances()) -> RealtimeRecord:
    """Rules 1, 4 and 5 in real time: 10 Hz odometry; after 3 s of CRUISE and 1 s of TURN the
    commands stop, and within timeout + one check period (+ one odometry period to see it) +
    margin the rudder effect is gone (r falls, then decays) and a WARN diagnostic naming the
    watchdog arrives; then NaN/inf commands neither raise the yaw rate nor give non-finite
    odometry, and are diagnosed."""
    ep = probe.endpoint
    check_graph(probe, tol)
    check_message(probe, wait_first_odometry(probe, tol), tol)
    t0 = time.monotonic()
    _answer(probe, CRUISE, lambda _: time.monotonic() >= t0 + tol.rate_window_s)
    check_no_clock(probe)  # after 3 s: a /clock publisher would have been discovered
    _answer(probe, TURN, lambda n: n >= 10)
    t_last = probe.sent[-1][0]
    wd, period = ep.watchdog_timeout_s, ep.watchdog_period_s
    probe.spin_for(wd + period + ep.dt_s + tol.watchdog_margin_s + 1.2)
    seq = [s for s in probe.odometry if s.t_rx_s <= t_last][-1:] + \
        [s for s in probe.odometry if s.t_rx_s > t_last]
    probe.require(seq[0].r_rad_s >= tol.min_realtime_turn_rate_rad_s, '5 command applied',
                  f'r {seq[0].r_rad_s!r} rad/s after 1 s of TURN')
    fall = next((b for a, b in itertools.pairwise(seq) if b.r_rad_s < a.r_rad_s), None)
    probe.require(fall is not None, '5 watchdog', 'the yaw rate never fell after the commands '
                  'stopped: the rudders are still applied')
    assert fall is not None
    reaction = fall.t_rx_s - t_last
    limit = wd + period + ep.dt_s + tol.watchdog_margin_s
    probe.require(wd < reaction <= limit, '5 watchdog reaction',
                  f'r fell {reaction:.3f} s after the last command, expected in ({wd}, {limit}]')
    after = seq[seq.index(fall):]
    probe.require(all(b.r_rad_s <= a.r_rad_s for a, b in itertools.pairwise(after))
                  and after[-1].r_rad_s <= tol.decay_ratio * max(s.r_rad_s for s in seq),
                  '5 yaw rate decays', f'r after the trip {[s.r_rad_s for s in after]}')
    warn = next((d for d in probe.diagnostics if d.t_rx_s > t_last and d.level >= _WARN
                 and 'watchdog' in d.message.lower()), None)
    probe.require(warn is not None, '5 watchdog diagnostic', 'no WARN diagnostic naming the '
                  f'watchdog; got {[(d.level, d.message) for d in probe.diagnostics][-5:]}')
    assert warn is not None
    diag_s = warn.t_rx_s - t_last
    probe.require(wd < diag_s <= wd + period + tol.watchdog_margin_s, '5 watchdog diagnostic',
                  f'{diag_s:.3f} s after the last command, expected in '
                  f'({wd}, {wd + period + tol.watchdog_margin_s}]')
    # rule 4 in real time: +-inf rudders would be a hard starboard turn if clipped to 25 deg
    t_bad = time.monotonic()
    for bad in ((CRUISE[0], math.inf, -math.inf), (math.nan, TURN[1], TURN[2])):
        _answer(probe, bad, lambda n: n >= 3)
    probe.spin_for(3 * ep.dt_s)
    bad_seq = [s for s in probe.odometry if s.t_rx_s <= t_bad][-1:] + \
        [s for s in probe.odometry if s.t_rx_s > t_bad]
    probe.require(all(b.r_rad_s <= a.r_rad_s for a, b in itertools.pairwise(bad_seq)),
                  '4 invalid command: rudders 0', f'r rose under NaN/inf commands: '
                  f'{[s.r_rad_s for s in bad_seq]}')
    invalid = next((d for d in probe.diagnostics if d.t_rx_s > t_bad and d.level >= _WARN
                    and 'watchdog' not in d.message.lower()), None)
    probe.require(invalid is not None, '4 invalid command diagnosed',
                  f'no diagnostic >= WARN; got {[d.message for d in probe.diagnostics][-5:]}')
    assert invalid is not None
    # whole run: well-formed, strictly increasing stamps, 10 Hz over >= 6 s
    for s in probe.odometry:
        check_message(probe, s, tol)
    stamps = [s.stamp_ns for s in probe.odometry]
    probe.require(all(b > a for a, b in itertools.pairwise(stamps)), '5 stamps increase',
                  'real-time odometry stamps are not strictly increasing')
    run = [s for s in probe.odometry if s.t_rx_s >= t0]
    rate_rx = (len(run) - 1) / (run[-1].t_rx_s - run[0].t_rx_s)
    rate_stamp = (len(run) - 1) / ((run[-1].stamp_ns - run[0].stamp_ns) * 1e-9)
    rate = 1.0 / ep.dt_s
    probe.require(abs(rate_rx - rate) <= tol.rate_hz and abs(rate_stamp - rate) <= tol.rate_hz,
                  '5 odometry at 10 Hz', f'{rate_rx:.2f} Hz received, {rate_stamp:.2f} Hz of '
                  f'stamps over {len(run)} odometry, expected {rate} +- {tol.rate_hz} Hz')
    gaps = [(b.t_rx_s - a.t_rx_s) for a, b in itertools.pairwise(run)]
    return RealtimeRecord(rate_rx, rate_stamp, len(run), max(gaps), reaction, diag_s,
                          max(s.r_rad_s for s in seq), after[-1].r_rad_s, invalid.message)


def median(values: list[float]) -> float:
    """Median (0 for no values): for the printed numbers."""
    return statistics.median(values) if values else 0.0
