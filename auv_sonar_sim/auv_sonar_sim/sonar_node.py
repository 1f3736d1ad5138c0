"""ROS 2 node ``sonar``: the simulated sonar over a simulated minefield (plays the ocean).

Subscribes ``nav_msgs/Odometry`` (pose in ``map_ned``), scans the ground-truth minefield with the
pure :class:`auv_sonar_sim.sonar.Sonar` core once per odometry stamp and publishes
``auv_msgs/SonarDetections`` with the same stamp (frame ``base_link_frd``: range, bearing from
the bow, positive to starboard). Lockstep and real time behave the same (one scan per odometry
stamp); a repeated stamp republishes the cached scan and never rescans (the core is stateful:
closing-only memory, random generator). Bad input is rejected with a throttled warning and a
``diagnostic_msgs/DiagnosticArray`` (see docs/nodes_guidance_sonar.md).

This module also holds the small ROS helpers shared by the nodes of this package
(:class:`InputGuard`, :func:`odometry_problem`, :func:`declare_float_array`).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterException, ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_dynamics.ros_common import (FRAME_BODY, FRAME_MAP, QOS_STREAM, TOPICS, declare, run_node,
                                     ns_to_stamp, seconds_to_ns, stamp_to_ns,
                                     state_from_odometry)
from auv_msgs.msg import SonarDetection, SonarDetections
from auv_sonar_sim.minefield import Minefield, load_minefield
from auv_sonar_sim.sonar import Detection, Sonar, SonarParams

__all__ = ['SonarNode', 'InputGuard', 'odometry_problem', 'declare_float_array', 'main']

Problem = tuple[str, str]  # (field, what is wrong with it)

# SonarParams fields exposed as parameters sonar.<field>, with their descriptions.
_SONAR_FIELDS = {
    'range_max_m': 'sensor range R_sensor [m] (thesis 50 ft)',
    'fov_rad': 'field of view, centred on the bow [rad], (0, 2 pi]',
    'closing_only': 'report a mine only while its range decreases (SENSOR_M.M)',
    'range_noise_std_m': 'Gaussian range noise std [m]',
    'bearing_noise_std_rad': 'Gaussian bearing noise std [rad]',
    'detection_probability': 'probability of detecting a mine in view per scan [0, 1]',
    'false_alarm_rate_per_scan': 'Poisson mean of clutter contacts per scan',
    'seed': 'seed of the numpy random generator (integer >= 0)',
}


def declare_float_array(node: Node, name: str, description: str) -> list[float]:
    """Declare a double-array parameter whose default is empty; return its value.

    ``ros_common.declare`` cannot take ``[]`` (rclpy types it as a byte array, and a YAML
    double array then fails the type check), so the parameter is declared by type.
    """
    node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY,
                           ParameterDescriptor(description=description))
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:
        return []
    return [float(v) for v in value] if value is not None else []


def first_nonfinite(fields: Iterable[tuple[str, float]]) -> Problem | None:
    """The first (field, reason) whose value is NaN or inf, or None."""
    for name, value in fields:
        if not math.isfinite(value):
            return name, f'not finite ({value})'
    return None


def odometry_problem(msg: Odometry) -> Problem | None:
    """What is wrong with an odometry message (frame, NaN/inf, quaternion), or None."""
    if msg.header.frame_id != FRAME_MAP:
        return 'header.frame_id', f"'{msg.header.frame_id}', expected '{FRAME_MAP}'"
    p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    bad = first_nonfinite((
        ('pose.pose.position.x', p.x), ('pose.pose.position.y', p.y),
        ('pose.pose.orientation.x', q.x), ('pose.pose.orientation.y', q.y),
        ('pose.pose.orientation.z', q.z), ('pose.pose.orientation.w', q.w),
        ('twist.twist.linear.x', tw.linear.x), ('twist.twist.linear.y', tw.linear.y),
        ('twist.twist.angular.z', tw.angular.z)))
    if bad is not None:
        return bad
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > 1e-3:
        return 'pose.pose.orientation', f'quaternion norm {norm:.6g}, expected 1'
    return None


class InputGuard:
    """Stamp ordering checks and rejected-input reporting of one node.

    A stamp is *stale* when it is older than the last processed stamp and *in the future*
    when it is more than ``max_future_s`` ahead of a reference: the last processed stamp in
    lockstep (simulated time has no relation to the wall clock), the node's clock in real
    time. Every rejection is counted, logged with a throttled warning and published as a
    ``DiagnosticArray`` with one WARN status named ``'<node>: rejected input'``.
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

    def stamp_problem(self, stamp_ns: int, last_ns: int | None) -> Problem | None:
        """Why ``stamp_ns`` cannot be processed after ``last_ns`` (None: nothing yet)."""
        if stamp_ns < 0:
            return 'header.stamp', f'negative ({stamp_ns} ns)'
        if last_ns is not None and stamp_ns < last_ns:
            return 'header.stamp', (f'stale: {stamp_ns} ns is older than the last processed '
                                    f'stamp {last_ns} ns')
        ref = last_ns if self._lockstep else self._node.get_clock().now().nanoseconds
        if ref is not None and stamp_ns - ref > self._max_future_ns:
            what = 'last processed stamp' if self._lockstep else 'clock'
            return 'header.stamp', (f'in the future: {stamp_ns} ns is more than '
                                    f'{self._max_future_ns} ns after the {what} {ref} ns')
        return None

    def reject(self, topic: str, problem: Problem) -> None:
        """Count, log (throttled) and publish one rejected input message."""
        self.rejected += 1
        field, detail = problem
        self._node.get_logger().warning(f'rejected {topic}: {field}: {detail} '
                                        f'({self.rejected} rejected so far)',
                                        throttle_duration_sec=self._throttle_s)
        self._publish(DiagnosticStatus.WARN, 'rejected input', f'{field}: {detail}',
                      (('topic', topic), ('field', field), ('rejected_count', str(self.rejected))))

    def error(self, where: str, exc: BaseException) -> None:
        """Report an unexpected exception caught in a callback (level ERROR)."""
        self.errors += 1
        text = f'{where}: {type(exc).__name__}: {exc}'
        self._node.get_logger().error(text, throttle_duration_sec=self._throttle_s)
        self._publish(DiagnosticStatus.ERROR, 'internal error', text,
                      (('where', where), ('error_count', str(self.errors))))

    def _publish(self, level: bytes, name: str, message: str,
                 values: Iterable[tuple[str, str]]) -> None:
        node_name = self._node.get_name()
        arr = DiagnosticArray()
        arr.header.stamp = self._node.get_clock().now().to_msg()
        arr.status = [DiagnosticStatus(
            level=level, name=f'{node_name}: {name}', message=message, hardware_id=node_name,
            values=[KeyValue(key=k, value=v) for k, v in values])]
        self._pub.publish(arr)


def detections_to_msg(detections: Sequence[Detection], stamp_ns: int,
                      range_max_m: float) -> SonarDetections:
    """Core detections to ``auv_msgs/SonarDetections`` (frame ``base_link_frd``)."""
    msg = SonarDetections()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = FRAME_BODY
    msg.range_max_m = float(range_max_m)
    msg.detections = [SonarDetection(range_m=float(d.range_m), bearing_rad=float(d.bearing_rad))
                      for d in detections]
    return msg


class SonarNode(Node):
    """Simulated sonar: one scan of the simulated minefield per odometry stamp."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__('sonar', **kwargs)  # type: ignore[arg-type]
        topics = {key: str(declare(self, f'topic.{key}', TOPICS[key], f'{key} topic'))
                  for key in ('odometry', 'detections', 'diagnostics')}
        lockstep = bool(declare(self, 'lockstep', True,
                                'lockstep: inputs and outputs keyed by stamp (see CONTRACT.md)'))
        max_future_s = float(declare(self, 'input.max_future_s', 1.0,
                                     'reject stamps more than this ahead [s] (lockstep: of the '
                                     'last processed stamp; real time: of the clock)'))
        throttle_s = float(declare(self, 'diagnostics.warn_throttle_s', 2.0,
                                   'minimum period of rejected-input warnings in the log [s]'))
        self._minefield = self._load_minefield()
        defaults = SonarParams()
        values = {name: declare(self, f'sonar.{name}', getattr(defaults, name), text)
                  for name, text in _SONAR_FIELDS.items()}
        self._params = SonarParams(**values)  # type: ignore[arg-type]
        self._sonar = Sonar(self._minefield, self._params)
        self._guard = InputGuard(self, diagnostics_topic=topics['diagnostics'],
                                 lockstep=lockstep, max_future_s=max_future_s,
                                 warn_throttle_s=throttle_s)
        self._topics = topics
        self._last: tuple[int, SonarDetections] | None = None
        self._pub = self.create_publisher(SonarDetections, topics['detections'], QOS_STREAM)
        self._sub = self.create_subscription(Odometry, topics['odometry'], self._on_odometry,
                                             QOS_STREAM)
        self.get_logger().info(f'sonar: {len(self._minefield)} mines, range '
                               f'{self._params.range_max_m:.2f} m, lockstep={lockstep}')

    @property
    def minefield(self) -> Minefield:
        """The simulated (ground-truth) minefield."""
        return self._minefield

    @property
    def params(self) -> SonarParams:
        """The sonar model parameters."""
        return self._params

    @property
    def rejected_count(self) -> int:
        """Number of rejected input messages so far."""
        return self._guard.rejected

    def _load_minefield(self) -> Minefield:
        path = str(declare(self, 'minefield_file', '',
                           "minefield YAML (auv_sonar_sim.minefield layout); '' = mines.*"))
        xs = declare_float_array(self, 'mines.x_m', 'mine x (north) positions [m], map_ned')
        ys = declare_float_array(self, 'mines.y_m', 'mine y (east) positions [m], map_ned')
        if path:
            if xs or ys:
                self.get_logger().warning('minefield_file is set: mines.x_m/mines.y_m ignored')
            return load_minefield(path)
        if len(xs) != len(ys):
            raise ValueError(f'mines.x_m ({len(xs)}) and mines.y_m ({len(ys)}) must have the '
                             'same length')
        return Minefield.explicit([[x, y] for x, y in zip(xs, ys)])

    def _on_odometry(self, msg: Odometry) -> None:
        try:
            self._handle(msg)
        except Exception as exc:  # noqa: BLE001 - never raise out of a callback
            self._guard.error('odometry callback', exc)

    def _handle(self, msg: Odometry) -> None:
        topic = self._topics['odometry']
        problem = odometry_problem(msg)
        if problem is not None:
            self._guard.reject(topic, problem)
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if self._last is not None and stamp == self._last[0]:
            self._pub.publish(self._last[1])  # idempotent: same stamp, same scan
            return
        problem = self._guard.stamp_problem(stamp, None if self._last is None else self._last[0])
        if problem is not None:
            self._guard.reject(topic, problem)
            return
        state = state_from_odometry(msg)
        detections = self._sonar.scan(state.x_m, state.y_m, state.psi_rad)
        out = detections_to_msg(detections, stamp, self._params.range_max_m)
        bad = first_nonfinite(
            [(f'detections[{i}].range_m', d.range_m) for i, d in enumerate(out.detections)]
            + [(f'detections[{i}].bearing_rad', d.bearing_rad)
               for i, d in enumerate(out.detections)])
        if bad is not None:
            raise ArithmeticError(f'sonar core produced a non-finite output: {bad[0]}')
        self._last = (stamp, out)
        self._pub.publish(out)


def main(args: list[str] | None = None) -> int:
    """Run the sonar node until shutdown."""
    return run_node(SonarNode, 'sonar', args)


if __name__ == '__main__':
    raise SystemExit(main())
