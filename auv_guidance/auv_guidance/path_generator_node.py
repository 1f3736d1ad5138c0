"""ROS 2 node ``path_generator``: continuous-curvature reference path for the autopilot.

``mode: track`` steps the pure :class:`auv_guidance.path_generator.PathGenerator` (waypoint
track, steering IV-13, reflexive avoidance IV-24) with the estimated mines of
``auv_msgs/MineEstimates``; ``mode: profile`` steps a
:class:`auv_guidance.profiles.ProfileReferenceGenerator` (prescribed curvature, figures
III-1 .. III-6). Output: ``auv_msgs/GuidanceReference`` in ``map_ned``.

Lockstep: one core step per input stamp k (``step_on``: the estimates, or the odometry), the
reference is stamped k; a repeated stamp republishes the cached reference. Real time: a wall
timer of period ``dt_s`` steps the core with the latest estimates and stamps the clock. After
the final waypoint the core holds its pose (zero speed, rates and curvature) in mode FINISHED,
and the node keeps publishing that. See docs/nodes_guidance_sonar.md.
"""
from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import ParameterException, ParameterUninitializedException
from rclpy.executors import ExternalShutdownException
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_dynamics.ros_common import (FRAME_MAP, QOS_STREAM, TOPICS, declare, ns_to_stamp,
                                     seconds_to_ns, stamp_to_ns)
from auv_guidance.avoidance import AvoidanceMode, AvoidanceParams
from auv_guidance.kinematics import KinematicsMode, PathState, Reference
from auv_guidance.path_generator import (GuidanceMode, GuidanceOutput, PathGenerator,
                                         PathGeneratorParams)
from auv_guidance.profiles import CurvatureProfile, ProfileKind, ProfileReferenceGenerator
from auv_guidance.waypoints import ReachedCriterion, Track, Waypoint
from auv_msgs.msg import GuidanceReference, MineEstimates

__all__ = ['PathGeneratorNode', 'reference_to_msg', 'main']

Problem = tuple[str, str]  # (field, what is wrong with it)
FloatArray = np.ndarray

_THESIS_FT = 0.3048  # AVOID2.M track and speed are in feet


def _declare_float_array(node: Node, name: str, default: list[float] | None,
                         description: str) -> list[float]:
    """Declare a double-array parameter (``[]`` default declared by type); return its value."""
    if default:
        return [float(v) for v in declare(node, name, default, description)]  # type: ignore
    node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY,
                           ParameterDescriptor(description=description))
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:
        return []
    return [float(v) for v in value] if value is not None else []


def _first_nonfinite(fields: Iterable[tuple[str, float]]) -> Problem | None:
    for name, value in fields:
        if not math.isfinite(value):
            return name, f'not finite ({value})'
    return None


def _odometry_problem(msg: Odometry) -> Problem | None:
    """Same checks as auv_sonar_sim.sonar_node.odometry_problem (frame, NaN/inf, unit q)."""
    if msg.header.frame_id != FRAME_MAP:
        return 'header.frame_id', f"'{msg.header.frame_id}', expected '{FRAME_MAP}'"
    p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    bad = _first_nonfinite((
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


def _estimates_problem(msg: MineEstimates) -> Problem | None:
    if msg.header.frame_id != FRAME_MAP:
        return 'header.frame_id', f"'{msg.header.frame_id}', expected '{FRAME_MAP}'"
    for i, m in enumerate(msg.mines):
        cov = [float(v) for v in m.covariance_m2]
        bad = _first_nonfinite([(f'mines[{i}].x_m', m.x_m), (f'mines[{i}].y_m', m.y_m)]
                               + [(f'mines[{i}].covariance_m2', v) for v in cov])
        if bad is not None:
            return bad
        if cov[0] < 0.0 or cov[3] < 0.0:
            return f'mines[{i}].covariance_m2', f'negative variance ({cov[0]}, {cov[3]})'
    return None


class _Reporter:
    """Stamp checks and diagnostics (as auv_sonar_sim.sonar_node.InputGuard)."""

    def __init__(self, node: Node, topic: str, *, lockstep: bool, max_future_s: float,
                 warn_throttle_s: float) -> None:
        if not (math.isfinite(max_future_s) and max_future_s > 0.0):
            raise ValueError(f'input.max_future_s must be > 0 (s), got {max_future_s}')
        if not (math.isfinite(warn_throttle_s) and warn_throttle_s >= 0.0):
            raise ValueError(f'diagnostics.warn_throttle_s must be >= 0 (s), '
                             f'got {warn_throttle_s}')
        self._node, self._lockstep, self._throttle_s = node, lockstep, warn_throttle_s
        self._pub = node.create_publisher(DiagnosticArray, topic, QOS_STREAM)
        self._max_future_ns = seconds_to_ns(max_future_s)
        self.rejected = 0
        self.errors = 0

    def stamp_problem(self, stamp_ns: int, last_ns: int | None) -> Problem | None:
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
        self.rejected += 1
        field, detail = problem
        self._node.get_logger().warning(f'rejected {topic}: {field}: {detail} '
                                        f'({self.rejected} rejected so far)',
                                        throttle_duration_sec=self._throttle_s)
        self.publish(DiagnosticStatus.WARN, 'rejected input', f'{field}: {detail}',
                     (('topic', topic), ('field', field), ('rejected_count', str(self.rejected))))

    def error(self, where: str, exc: BaseException) -> None:
        self.errors += 1
        text = f'{where}: {type(exc).__name__}: {exc}'
        self._node.get_logger().error(text, throttle_duration_sec=self._throttle_s)
        self.publish(DiagnosticStatus.ERROR, 'internal error', text,
                     (('where', where), ('error_count', str(self.errors))))

    def publish(self, level: bytes, name: str, message: str,
                values: Iterable[tuple[str, str]]) -> None:
        node_name = self._node.get_name()
        arr = DiagnosticArray()
        arr.header.stamp = self._node.get_clock().now().to_msg()
        arr.status = [DiagnosticStatus(
            level=level, name=f'{node_name}: {name}', message=message, hardware_id=node_name,
            values=[KeyValue(key=k, value=v) for k, v in values])]
        self._pub.publish(arr)


_MODE = {GuidanceMode.TRACKING: GuidanceReference.MODE_TRACKING,
         GuidanceMode.AVOIDING: GuidanceReference.MODE_AVOIDING,
         GuidanceMode.FINISHED: GuidanceReference.MODE_FINISHED,
         GuidanceMode.ALL_STOP: GuidanceReference.MODE_ALL_STOP}


def reference_to_msg(ref: Reference, stamp_ns: int, *, mode: GuidanceMode, leg_index: int = 0,
                     waypoints_reached: int = 0,
                     nearest_mine_range_m: float = math.inf) -> GuidanceReference:
    """Core reference (``map_ned``) to ``auv_msgs/GuidanceReference`` stamped ``stamp_ns``."""
    msg = GuidanceReference()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = FRAME_MAP
    for name in ('heading_rad', 'x_m', 'y_m', 'heading_rate_rad_s', 'x_rate_m_s', 'y_rate_m_s',
                 'heading_accel_rad_s2', 'x_accel_m_s2', 'y_accel_m_s2', 'speed_m_s',
                 'curvature_per_m', 'dkds_per_m2', 'dkds_path_per_m2', 'dkds_avoid_per_m2',
                 'arc_length_m'):
        setattr(msg, name, float(getattr(ref, name)))
    msg.nearest_mine_range_m = float(nearest_mine_range_m)
    msg.leg_index = int(leg_index)
    msg.waypoints_reached = int(waypoints_reached)
    msg.mode = _MODE[mode]
    return msg


def _output_problem(msg: GuidanceReference) -> str | None:
    """Name of a NaN/inf output field (nearest_mine_range_m may be +inf), or None."""
    for name in ('heading_rad', 'x_m', 'y_m', 'heading_rate_rad_s', 'x_rate_m_s', 'y_rate_m_s',
                 'heading_accel_rad_s2', 'x_accel_m_s2', 'y_accel_m_s2', 'speed_m_s',
                 'curvature_per_m', 'dkds_per_m2', 'dkds_path_per_m2', 'dkds_avoid_per_m2',
                 'arc_length_m'):
        if not math.isfinite(getattr(msg, name)):
            return name
    return 'nearest_mine_range_m' if math.isnan(msg.nearest_mine_range_m) else None
