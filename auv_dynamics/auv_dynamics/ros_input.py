"""Input checks and rejected-input diagnostics shared by the nodes (ROS glue, not a pure core).

Every node package depends on auv_dynamics, so the sonar, localization and path generator
nodes (and the autopilot's odometry check) take their common input handling from here:
double-array parameters with an empty default, NaN/inf and odometry checks that name the bad
message field, and :class:`InputGuard` (stamp ordering checks, counted and throttled
rejected-input warnings, ``diagnostic_msgs/DiagnosticArray`` reports). A problem is a pair
``(field, what is wrong with it)``; the field is the message field path, e.g.
``'pose.pose.position.x'``. Odometry pose is in ``map_ned``, twist in ``base_link_frd``.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Iterable
from functools import reduce

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_dynamics.ros_common import FRAME_MAP, QOS_STREAM, declare, graph_stamp, seconds_to_ns

__all__ = ['Problem', 'ODOMETRY_FIELDS', 'ODOMETRY_BOUNDS', 'MAX_CONTACTS', 'MAX_MINES',
           'MAX_POSITION_M', 'InputGuard', 'declare_float_array', 'declare_input_parameters',
           'first_nonfinite', 'first_unbounded', 'odometry_problem', 'odometry_problems']

Problem = tuple[str, str]  # (field, what is wrong with it)

#: The odometry fields :func:`auv_dynamics.ros_common.state_from_odometry` reads, in order.
ODOMETRY_FIELDS = ('pose.pose.position.x', 'pose.pose.position.y', 'pose.pose.orientation.x',
                   'pose.pose.orientation.y', 'pose.pose.orientation.z',
                   'pose.pose.orientation.w', 'twist.twist.linear.x', 'twist.twist.linear.y',
                   'twist.twist.angular.z')
_QUATERNION_TOL = 1e-3  # |norm - 1|, as auv_dynamics.ros_common.state_from_odometry

#: Largest plausible |coordinate| of a pose or mine [m] (1000 km): a finite 1e300 is refused.
MAX_POSITION_M = 1e6
#: Magnitude bounds of the odometry fields (the quaternion is bounded by its norm check):
#: positions MAX_POSITION_M, body speeds 100 m/s, yaw rate 100 rad/s.
ODOMETRY_BOUNDS = {'pose.pose.position.x': MAX_POSITION_M, 'pose.pose.position.y': MAX_POSITION_M,
                   'twist.twist.linear.x': 100.0, 'twist.twist.linear.y': 100.0,
                   'twist.twist.angular.z': 100.0}
#: Cap on the contacts of one SonarDetections message (a larger message is rejected whole).
MAX_CONTACTS = 256
#: Cap on the mines of one MineEstimates message.
MAX_MINES = 4096


def declare_float_array(node: Node, name: str, description: str, *,
                        default: list[float] | None = None) -> list[float]:
    """Declare a double-array parameter and return its value as floats.

    ``ros_common.declare`` cannot take ``[]`` (rclpy types it as a byte array, and a YAML
    double array then fails the type check), so without a non-empty ``default`` the
    parameter is declared by type and an unset value reads as ``[]``.
    """
    if default:
        return [float(v) for v in declare(node, name, default, description)]  # type: ignore[attr-defined]
    node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY,
                           ParameterDescriptor(description=description, read_only=True))
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:
        return []
    return [float(v) for v in value] if value is not None else []


def declare_input_parameters(node: Node) -> tuple[float, float]:
    """Declare ``input.max_future_s`` and ``diagnostics.warn_throttle_s``; return both [s].

    They are the ``max_future_s`` and ``warn_throttle_s`` of :class:`InputGuard`, which
    validates them.
    """
    max_future_s = float(declare(node, 'input.max_future_s', 1.0,
                                 'reject stamps more than this ahead [s] (lockstep: of the '
                                 'last processed stamp; real time: of the clock)'))
    throttle_s = float(declare(node, 'diagnostics.warn_throttle_s', 2.0,
                               'minimum period of rejected-input warnings in the log [s]'))
    return max_future_s, throttle_s


def first_nonfinite(fields: Iterable[tuple[str, float]]) -> Problem | None:
    """The first ``(field, reason)`` whose value is NaN or inf, or None."""
    for name, value in fields:
        if not math.isfinite(value):
            return name, f'not finite ({value})'
    return None


def first_unbounded(fields: Iterable[tuple[str, float, float]]) -> Problem | None:
    """The first ``(field, reason)`` whose value is NaN, inf or beyond ``|bound|``, or None."""
    for name, value, bound in fields:
        if not math.isfinite(value):
            return name, f'not finite ({value})'
        if abs(value) > bound:
            return name, f'|{value!r}| exceeds the bound {bound!r}'
    return None


def odometry_problems(msg: Odometry, frame_map: str = FRAME_MAP) -> list[Problem]:
    """Everything wrong with an odometry message, in order (empty: usable).

    Order: ``header.frame_id`` (must be ``frame_map``), each of :data:`ODOMETRY_FIELDS` that is
    NaN/inf or beyond its :data:`ODOMETRY_BOUNDS`, then ``pose.pose.orientation`` when the
    quaternion is finite but not of unit norm (|norm - 1| > 1e-3).
    """
    out: list[Problem] = []
    if msg.header.frame_id != frame_map:
        out.append(('header.frame_id', f"'{msg.header.frame_id}', expected '{frame_map}'"))
    for path in ODOMETRY_FIELDS:
        value = float(reduce(getattr, path.split('.'), msg))
        problem = first_unbounded([(path, value, ODOMETRY_BOUNDS.get(path, math.inf))])
        if problem is not None:
            out.append(problem)
    q = msg.pose.pose.orientation
    if all(math.isfinite(v) for v in (q.x, q.y, q.z, q.w)):
        norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
        if not abs(norm - 1.0) <= _QUATERNION_TOL:
            out.append(('pose.pose.orientation', f'quaternion norm {norm:.6g}, expected 1'))
    return out


def odometry_problem(msg: Odometry, frame_map: str = FRAME_MAP) -> Problem | None:
    """The first of :func:`odometry_problems` (frame, NaN/inf/bounds, unit quaternion)."""
    problems = odometry_problems(msg, frame_map)
    return problems[0] if problems else None


class InputGuard:
    """Stamp ordering checks and rejected-input reporting of one node.

    A stamp is *stale* when it is older than the last processed stamp and *in the future*
    when it is more than ``max_future_s`` ahead of the graph's time: the last processed stamp
    in lockstep (simulated time has no relation to the wall clock; before the first message,
    stamp 0, where every lockstep run starts), the node's clock in real time. In real time a
    processed stamp counts for the stale check as at most the clock at the moment it was
    accepted, so one message stamped ahead (within ``max_future_s``) cannot make the next
    honest input stale. Every rejection is counted, logged with a throttled warning and
    published as a ``DiagnosticArray`` with one WARN status named ``'<node>: rejected input'``.
    """

    def __init__(self, node: Node, *, diagnostics_topic: str, lockstep: bool,
                 max_future_s: float, warn_throttle_s: float) -> None:
        if not (math.isfinite(max_future_s) and max_future_s > 0.0):
            raise ValueError(f'input.max_future_s must be > 0 (s), got {max_future_s}')
        if not (math.isfinite(warn_throttle_s) and warn_throttle_s >= 0.0):
            raise ValueError(f'diagnostics.warn_throttle_s must be >= 0 (s), '
                             f'got {warn_throttle_s}')
        self._node = node
        self._pub = node.create_publisher(DiagnosticArray, diagnostics_topic, QOS_STREAM)
        self._lockstep = lockstep
        self._max_future_ns = seconds_to_ns(max_future_s)
        self._throttle_s = warn_throttle_s
        self.rejected = 0
        self.errors = 0
        self._accepted_at: OrderedDict[int, int] = OrderedDict()  # real time: stamp -> clock

    def stamp_problem(self, stamp_ns: int, last_ns: int | None) -> Problem | None:
        """Why ``stamp_ns`` cannot be processed after ``last_ns`` (None: nothing yet).

        None means the stamp is accepted (in real time the acceptance clock is remembered).
        """
        if stamp_ns < 0:
            return 'header.stamp', f'negative ({stamp_ns} ns)'
        now = None if self._lockstep else self._node.get_clock().now().nanoseconds
        last = last_ns
        if now is not None and last is not None:
            last = min(last, self._accepted_at.get(last, last))
        if last is not None and stamp_ns < last:
            return 'header.stamp', (f'stale: {stamp_ns} ns is older than the last processed '
                                    f'stamp {last} ns')
        ref = (last_ns or 0) if now is None else now
        if stamp_ns - ref > self._max_future_ns:
            what = 'last processed stamp' if now is None else 'clock'
            return 'header.stamp', (f'in the future: {stamp_ns} ns is more than '
                                    f'{self._max_future_ns} ns after the {what} {ref} ns')
        if now is not None:
            self._accepted_at[stamp_ns] = now
            while len(self._accepted_at) > 64:
                self._accepted_at.popitem(last=False)
        if self._lockstep:  # the step being processed: the graph time of its diagnostics
            self._node.graph_time_ns = max(stamp_ns, getattr(self._node, 'graph_time_ns', 0)
                                           or 0)
        return None

    def reject(self, topic: str, problem: Problem) -> None:
        """Count, log (throttled) and publish one rejected input message."""
        self.rejected += 1
        field, detail = problem
        self._node.get_logger().warning(f'rejected {topic}: {field}: {detail} '
                                        f'({self.rejected} rejected so far)',
                                        throttle_duration_sec=self._throttle_s)
        self.publish(DiagnosticStatus.WARN, 'rejected input', f'{field}: {detail}',
                     (('topic', topic), ('field', field), ('rejected_count', str(self.rejected))))

    def rejects(self, topic: str, problem: Problem | None) -> bool:
        """:meth:`reject` ``problem`` unless it is None; True when the input was rejected."""
        if problem is None:
            return False
        self.reject(topic, problem)
        return True

    def error(self, where: str, exc: BaseException) -> None:
        """Report an unexpected exception caught in a callback (level ERROR)."""
        self.errors += 1
        text = f'{where}: {type(exc).__name__}: {exc}'
        self._node.get_logger().error(text, throttle_duration_sec=self._throttle_s)
        self.publish(DiagnosticStatus.ERROR, 'internal error', text,
                     (('where', where), ('error_count', str(self.errors))))

    def publish(self, level: bytes, name: str, message: str,
                values: Iterable[tuple[str, str]]) -> None:
        """Publish one status named ``'<node>: <name>'`` on the diagnostics topic."""
        node_name = self._node.get_name()
        arr = DiagnosticArray()
        arr.header.stamp = graph_stamp(self._node)
        arr.status = [DiagnosticStatus(
            level=level, name=f'{node_name}: {name}', message=message, hardware_id=node_name,
            values=[KeyValue(key=k, value=v) for k, v in values])]
        self._pub.publish(arr)
