"""ROS glue shared by every node of the graph (not a pure core: imports rclpy and messages).

One place for the vehicle contract's topic names, QoS profiles, frames, stamp conversions
and the lockstep bookkeeping, so that every node (and a vehicle bridge) agrees on them.
See the README section "Vehicle contract".
"""
from __future__ import annotations

import math
import os
from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

import rclpy
import rclpy.context
import rclpy.logging

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import ParameterDescriptor

from auv_dynamics.frames import heading_to_quaternion, quaternion_to_heading
from auv_dynamics.plant import VehicleState

__all__ = [
    'TOPICS', 'FRAME_MAP', 'FRAME_BODY', 'QOS_STREAM', 'QOS_LATCHED', 'QOS_CLOCK',
    'stamp_to_ns', 'ns_to_stamp', 'seconds_to_ns', 'odometry_from_state', 'state_from_odometry',
    'declare', 'make_executor', 'run_node', 'StampCache', 'is_finite', 'diagnostic',
    'graph_stamp',
]

# Default topic names (each node takes them as parameters named topic.<key>).
TOPICS = {
    'odometry': '/auv/odometry',
    'command': '/auv/actuator_command',
    'reference': '/auv/guidance/reference',
    'detections': '/auv/sonar/detections',
    'estimates': '/auv/mines/estimates',
    'status': '/auv/autopilot/status',
    'truth': '/sim/mines_truth',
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

_T = TypeVar('_T')


def seconds_to_ns(t_s: float) -> int:
    """Seconds to integer nanoseconds (rounded: lockstep stamps are exact multiples of dt)."""
    return int(round(t_s * 1e9))


def stamp_to_ns(stamp: Time) -> int:
    """builtin_interfaces/Time to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds to builtin_interfaces/Time."""
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def is_finite(*values: float) -> bool:
    """True when every value is a finite float."""
    return all(math.isfinite(v) for v in values)


def odometry_from_state(state: VehicleState, stamp_ns: int) -> Odometry:
    """Vehicle state to nav_msgs/Odometry.

    Pose in ``map_ned`` (x north, y east, z down; yaw psi about z-down, clockwise from north
    seen from above). Twist in ``base_link_frd``: linear.x = U (surge), linear.y = V (sway),
    angular.z = R (yaw rate), all relative to the water as in the thesis' model (III-1).
    """
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = FRAME_MAP
    msg.child_frame_id = FRAME_BODY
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
    """Declare a parameter with a descriptor and return its value."""
    node.declare_parameter(name, default, ParameterDescriptor(description=description))
    value = node.get_parameter(name).value
    return value if value is not None else default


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
    """``main()`` of every node: init, build, spin, destroy, shut down (STYLE.md skeleton).

    Returns 0 after a shutdown (Ctrl-C, SIGTERM via rclpy's handler) and 2 when the node
    cannot be built from its parameters (the error names the parameter).
    """
    rclpy.init(args=args)
    try:
        node = factory()
    except (ValueError, ParameterException) as exc:
        rclpy.logging.get_logger(name).fatal(f'invalid configuration: {exc}')
        rclpy.try_shutdown()
        return 2
    executor = make_executor()
    executor.add_node(node)
    try:
        # spin_once in a loop: EventsExecutor.spin() of these wheels ignores signals.
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
