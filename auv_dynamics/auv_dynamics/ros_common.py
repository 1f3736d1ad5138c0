"""ROS glue shared by every node of the graph (not a pure core: imports rclpy and messages).

One place for the vehicle contract's topic names, QoS profiles, frames, stamp conversions
and the lockstep bookkeeping, so that every node (and a vehicle bridge) agrees on them.
See the README section "Vehicle contract".
"""
from __future__ import annotations

import contextlib

import math
import os
import signal
from collections import OrderedDict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Generic, NoReturn, TypeVar

import rclpy
from rclpy._rclpy_pybind11 import RCLError
import rclpy.context
import rclpy.logging

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.exceptions import (InvalidParameterValueException, ParameterException,
                              ParameterUninitializedException)
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.parameter import Parameter
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from auv_dynamics.errors import ParameterError
from auv_dynamics.frames import heading_to_quaternion, quaternion_to_heading
from auv_dynamics.param_schema import ParamSpec, from_flat, param_specs
from auv_dynamics.plant import VehicleState

__all__ = [
    'TOPICS', 'FRAME_MAP', 'FRAME_BODY', 'QOS_STREAM', 'QOS_LATCHED', 'QOS_CLOCK',
    'QOS_SENSOR', 'Frames', 'declare_frames', 'odometry_qos',
    'stamp_to_ns', 'ns_to_stamp', 'graph_stamp', 'seconds_to_ns', 'odometry_from_state',
    'state_from_odometry', 'declare', 'declare_specs', 'declare_dataclass', 'unknown_parameters',
    'make_executor', 'run_node', 'quiet_teardown', 'StampCache', 'is_finite', 'diagnostic',
]

# Default topic names (each node takes them as parameters named topic.<key>). The graph's
# topics are relative: with no namespace 'auv/odometry' resolves to /auv/odometry, under
# ``--ros-args -r __ns:=/auv2`` to /auv2/auv/odometry, so two vehicles share a domain.
# /clock and /diagnostics stay global (ROS convention; the mission runner moves /clock into
# the namespace of a namespaced lockstep graph, see docs/CONTRACT.md).
TOPICS = {
    'odometry': 'auv/odometry',
    'command': 'auv/actuator_command',
    'reference': 'auv/guidance/reference',
    'detections': 'auv/sonar/detections',
    'estimates': 'auv/mines/estimates',
    'status': 'auv/autopilot/status',
    'truth': 'sim/mines_truth',
    'diagnostics': '/diagnostics',
    'clock': '/clock',
}
FRAME_MAP = 'map_ned'
FRAME_BODY = 'base_link_frd'

# Commands, references, odometry, detections: reliable, volatile. The depth (100 = 10 s at
# 10 Hz) is the writer history a slow reader (the recorder, the mission runner) can still
# catch up from: in lockstep the graph does not wait for them.
QOS_STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
# Once-per-run data (simulation ground truth): late joiners (the recorder) still get it.
QOS_LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
QOS_CLOCK = QOS_STREAM
# Best-effort odometry input: matches reliable and best-effort publishers (vehicle drivers,
# SensorDataQoS). A reliable reader matches only reliable writers.
QOS_SENSOR = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                        reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)
_RELIABILITY = ('auto', 'reliable', 'best_effort')

_T = TypeVar('_T')


def seconds_to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds (rounded: lockstep stamps are exact multiples of dt)."""
    return round(t_s * 1e9)


def stamp_to_ns(stamp: Time) -> int:
    """builtin_interfaces/Time to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds to builtin_interfaces/Time."""
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def is_finite(*values: float) -> bool:
    """True when every value is a finite float."""
    return all(math.isfinite(v) for v in values)


@dataclass(frozen=True)
class Frames:
    """Frame ids a node checks and writes (parameters ``frame.map``, ``frame.base_link``)."""

    map: str = FRAME_MAP
    base_link: str = FRAME_BODY


def declare_frames(node: Node) -> Frames:
    """Declare ``frame.map`` and ``frame.base_link``; raise ValueError on an empty name."""
    frames = Frames(
        map=str(declare(node, 'frame.map', FRAME_MAP,
                        'world frame id of poses (x north, y east, z down)')),
        base_link=str(declare(node, 'frame.base_link', FRAME_BODY,
                              'body frame id (x forward, y starboard, z down)')))
    for name, value in (('frame.map', frames.map), ('frame.base_link', frames.base_link)):
        if not value:
            raise ValueError(f'{name} must be a non-empty frame id')
    return frames


def odometry_qos(node: Node, lockstep: bool) -> QoSProfile:
    """Declare ``qos.odometry_reliability`` and return the odometry subscription's QoS.

    ``auto`` (default): reliable in lockstep (a lost step would stall the loop until the
    re-send), best effort in real time (matches reliable and best-effort publishers).
    """
    value = str(declare(node, 'qos.odometry_reliability', 'auto',
                        "odometry subscription: 'auto' (reliable in lockstep, best_effort in "
                        "real time), 'reliable' or 'best_effort'"))
    if value not in _RELIABILITY:
        raise ValueError(f'qos.odometry_reliability must be one of {list(_RELIABILITY)}, '
                         f'got {value!r}')
    if value == 'auto':
        value = 'reliable' if lockstep else 'best_effort'
    return QOS_STREAM if value == 'reliable' else QOS_SENSOR


def odometry_from_state(state: VehicleState, stamp_ns: int,
                        frames: Frames = Frames()) -> Odometry:
    """Vehicle state to nav_msgs/Odometry.

    Pose in ``map_ned`` (x north, y east, z down; yaw psi about z-down, clockwise from north
    seen from above). Twist in ``base_link_frd``: linear.x = U (surge), linear.y = V (sway),
    angular.z = R (yaw rate), all relative to the water as in the thesis' model (III-1).
    """
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frames.map
    msg.child_frame_id = frames.base_link
    msg.pose.pose.position.x = state.x_m
    msg.pose.pose.position.y = state.y_m
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = heading_to_quaternion(state.psi_rad)
    msg.twist.twist.linear.x = state.u_m_s
    msg.twist.twist.linear.y = state.v_m_s
    msg.twist.twist.angular.z = state.r_rad_s
    return msg


def state_from_odometry(msg: Odometry) -> VehicleState:
    """nav_msgs/Odometry (see :func:`odometry_from_state`) to a vehicle state.

    Raises:
        ValueError: a field is NaN/inf, or the quaternion is not a yaw-only unit quaternion.
    """
    p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    values = (p.x, p.y, q.x, q.y, q.z, q.w, tw.linear.x, tw.linear.y, tw.angular.z)
    if not is_finite(*values):
        raise ValueError('odometry: pose/twist contains NaN or inf')
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > 1e-3:
        raise ValueError(f'odometry: orientation quaternion norm {norm:.4f}, expected 1')
    psi = quaternion_to_heading(q.x, q.y, q.z, q.w)
    return VehicleState(t_s=stamp_to_ns(msg.header.stamp) * 1e-9, u_m_s=tw.linear.x,
                        v_m_s=tw.linear.y, r_rad_s=tw.angular.z, psi_rad=psi,
                        x_m=p.x, y_m=p.y)


def declare(node: Node, name: str, default: object, description: str) -> object:
    """Declare a read-only parameter with a descriptor and return its value.

    Every parameter of this project is read once, at start-up: read-only makes a later
    ``set_parameters`` fail with a reason instead of being silently ignored.
    """
    node.declare_parameter(name, default,
                           ParameterDescriptor(description=description, read_only=True))
    value = node.get_parameter(name).value
    return value if value is not None else default


_TYPES = {'bool': Parameter.Type.BOOL, 'int': Parameter.Type.INTEGER,
          'float': Parameter.Type.DOUBLE, 'str': Parameter.Type.STRING,
          'float_array': Parameter.Type.DOUBLE_ARRAY}


def _descriptor(spec: ParamSpec) -> ParameterDescriptor:
    d = ParameterDescriptor(description=spec.description(), read_only=True)
    bounds = spec.closed_range()
    if bounds is not None and spec.kind == 'float':
        d.floating_point_range = [FloatingPointRange(from_value=bounds[0], to_value=bounds[1],
                                                     step=0.0)]
    elif bounds is not None and spec.kind == 'int':
        big = 2**63 - 1
        lo = -big if math.isinf(bounds[0]) else int(bounds[0])
        hi = big if math.isinf(bounds[1]) else int(bounds[1])
        d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
    return d


def _refuse(spec: ParamSpec, value: Any) -> NoReturn:
    unit = f' ({spec.unit})' if spec.unit else ''
    raise ParameterError(f'parameter {spec.name} {spec.problem(value) or "invalid"}{unit}')


def declare_specs(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare each spec (read-only, description with unit and range, range descriptor);
    return ``{name: value}`` (None for an unset parameter without default, [] for an unset
    double array).

    Raises:
        ParameterError: a value is out of its range (names the parameter and the range).
    """
    out: dict[str, Any] = {}
    for spec in specs:
        desc = _descriptor(spec)
        empty = spec.default is None or (spec.kind == 'float_array' and not spec.default)
        try:
            node.declare_parameter(spec.name, _TYPES[spec.kind] if empty else spec.default,
                                   desc)
        except InvalidParameterValueException:
            override = node._parameter_overrides.get(spec.name)  # rclpy: no public accessor
            _refuse(spec, None if override is None else override.value)
        try:
            value = node.get_parameter(spec.name).value
        except ParameterUninitializedException:
            value = None
        if value is not None and spec.problem(value) is not None:
            _refuse(spec, value)  # NaN, inf at an infinite end, a bad enum value
        if spec.kind == 'float_array':
            value = [] if value is None else [float(v) for v in value]
        out[spec.name] = value
    return out


def declare_dataclass(node: Node, default: Any, prefix: str = '', *,
                      skip: frozenset[str] | set[str] = frozenset(), **fixed: Any) -> Any:
    """Declare the parameters of dataclass ``default`` (a class or an instance giving the
    defaults; see :mod:`auv_dynamics.param_schema`) and build it from the declared values;
    ``fixed`` fields are given directly and not declared.

    Raises:
        ValueError: a value is out of range or the dataclass rejects it (names the field).
    """
    values = declare_specs(node, param_specs(default, prefix, skip=set(skip) | set(fixed)))
    cls = default if isinstance(default, type) else type(default)
    base = None if isinstance(default, type) else default
    return from_flat(cls, {k: v for k, v in values.items() if v is not None}, prefix,
                     base=base, **fixed)


def unknown_parameters(node: Node) -> list[str]:
    """Parameters given to ``node`` (a params file, ``-p``) that it did not declare."""
    given = set(node._parameter_overrides)  # rclpy has no public accessor
    return sorted(n for n in given if not node.has_parameter(n)
                  and not n.startswith('qos_overrides.'))


class StampCache(Generic[_T]):
    """Latest messages keyed by stamp (ns), bounded; lockstep nodes join inputs by stamp."""

    def __init__(self, size: int = 32) -> None:
        self._items: OrderedDict[int, _T] = OrderedDict()
        self._size = size

    def put(self, stamp_ns: int, item: _T) -> None:
        """Store ``item`` for ``stamp_ns``, dropping the oldest past the size."""
        self._items[stamp_ns] = item
        self._items.move_to_end(stamp_ns)
        while len(self._items) > self._size:
            self._items.popitem(last=False)

    def get(self, stamp_ns: int) -> _T | None:
        """The item for ``stamp_ns`` or None."""
        return self._items.get(stamp_ns)

    def latest(self) -> tuple[int, _T] | None:
        """The most recently stored (stamp, item) or None."""
        if not self._items:
            return None
        key = next(reversed(self._items))
        return key, self._items[key]



def graph_stamp(node: Node) -> Time:
    """The graph's time at ``node``: its lockstep step stamp, else its clock.

    A lockstep node (no timers, no use_sim_time) sets ``node.graph_time_ns`` to the stamp of
    the step it is in; other nodes use their clock (which follows /clock under use_sim_time).
    Diagnostics are stamped with it, so they share the clock of every other message.
    """
    ns = getattr(node, 'graph_time_ns', None)
    return ns_to_stamp(int(ns)) if ns is not None else node.get_clock().now().to_msg()


def diagnostic(node: Node, level: bytes, message: str,
               values: dict[str, object] | None = None) -> DiagnosticArray:
    """A one-status diagnostic_msgs/DiagnosticArray from ``node`` (levels: DiagnosticStatus.*),
    stamped with :func:`graph_stamp`."""
    status = DiagnosticStatus(level=level, name=node.get_name(), message=message,
                              hardware_id='auv')
    status.values = [KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()]
    msg = DiagnosticArray()
    msg.header.stamp = graph_stamp(node)
    msg.status = [status]
    return msg


def make_executor(context: rclpy.context.Context | None = None) -> Executor:
    """The executor node processes spin in: rclpy's ``EventsExecutor`` (about 1.4x the
    lockstep speed of the SingleThreadedExecutor here), or the SingleThreadedExecutor with
    ``AUV_EXECUTOR=single``. Every callback of this project takes one argument, as the
    EventsExecutor of Jazzy requires; its ``spin()`` does not return on a signal, so
    :func:`run_node` loops on ``spin_once``."""
    if os.environ.get('AUV_EXECUTOR', 'events') == 'single':
        return SingleThreadedExecutor(context=context)
    from rclpy.experimental.events_executor import EventsExecutor
    return EventsExecutor(context=context)


def run_node(factory: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """``main()`` of every node: init, build, spin, destroy, shut down (the Jazzy skeleton).

    Returns 0 after a shutdown (Ctrl-C, SIGTERM via rclpy's handler, the context shut down)
    and 2 when the node cannot be built from its parameters or was given a parameter it does
    not declare (the error names the parameter). A normal shutdown leaves no traceback in the
    log: a signal that arrives while the node is built or torn down ends the process quietly
    too.
    """
    rclpy.init(args=args)
    node: Node | None = None
    try:
        try:
            node = factory()
            unknown = unknown_parameters(node)
            if unknown:
                raise ValueError(f'unknown parameter(s) {unknown}')
            from auv_dynamics.graph_guard import attach_graph_guard  # imports this module
            attach_graph_guard(node)  # a second graph in the domain: docs/usage.md
        except (ValueError, ParameterException) as exc:
            rclpy.logging.get_logger(name).fatal(f'invalid configuration: {exc}')
            return 2
        executor = make_executor()
        executor.add_node(node)
        # spin_once in a loop: EventsExecutor.spin() of these wheels ignores signals.
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        quiet_teardown(node)
    return 0


def quiet_teardown(node: Node | None) -> None:
    """Destroy ``node`` and shut rclpy down, ignoring further SIGINT/SIGTERM meanwhile."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    try:
        if node is not None:
            node.destroy_node()
    except Exception as exc:  # shutting down: report, never a traceback
        rclpy.logging.get_logger('run_node').warning(f'destroy_node: {exc}')
    # the signal handler may shut the context down between try_shutdown's check and its call
    with contextlib.suppress(RCLError):
        rclpy.try_shutdown()
