"""ROS 2 node ``autopilot``: the MIMO sliding-mode law (III-24 .. III-29) on the graph.

Subscribes odometry and the guidance reference; publishes the actuator command and the
sliding-mode status.

- lockstep (default): answers step k only from odometry k and reference k (joined by stamp);
  a repeated input stamp re-publishes the cached answer. An invalid input at step k is
  answered with the safe command (state SAFE) so the loop goes on and the bag shows it.
- real time: answers each odometry with the latest reference. A reference older than
  ``stale.hold_after_s`` holds the last command (state HOLD); older than ``stale.safe_after_s``
  (or no odometry for that long) commands the safe output (state SAFE).
"""
from __future__ import annotations

import math
import time

import numpy as np
import rclpy
from auv_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from auv_msgs.msg import GuidanceReference, SlidingModeStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from auv_autopilot.errors import AutopilotInputError
from auv_autopilot.gains import APPENDIX_A_GAINS, TEXT_GAINS
from auv_autopilot.sliding_mode import SlidingModeController, SlidingModeOutput
from auv_dynamics.params import ActuatorLimits, VehicleParams
from auv_dynamics.plant import ActuatorCommand
from auv_dynamics.ros_common import (
    FRAME_BODY, QOS_STREAM, TOPICS, StampCache, declare, diagnostic, ns_to_stamp,
    stamp_to_ns, state_from_odometry)

__all__ = ['AutopilotNode', 'main', 'reference_arrays']

_GAIN_SETS = {'text': TEXT_GAINS, 'appendix_a': APPENDIX_A_GAINS}


def reference_arrays(msg: GuidanceReference) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Yd, Yd_dot, Yd_ddot) of a reference message; raises ValueError naming a bad field."""
    names = ('heading_rad', 'x_m', 'y_m', 'heading_rate_rad_s', 'x_rate_m_s', 'y_rate_m_s',
             'heading_accel_rad_s2', 'x_accel_m_s2', 'y_accel_m_s2')
    values = [float(getattr(msg, n)) for n in names]
    for n, v in zip(names, values):
        if not math.isfinite(v):
            raise ValueError(f'reference.{n} is not finite ({v})')
    a = np.array(values)
    return a[0:3], a[3:6], a[6:9]


class AutopilotNode(Node):
    """Sliding-mode autopilot node."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__('autopilot', **kwargs)  # type: ignore[arg-type]
        p = {name: declare(self, name, d, desc) for name, (d, desc) in {
            'lockstep': (True, 'answer step k from inputs stamped k (simulation)'),
            'gains': ('text', "'text' (III-30..32) or 'appendix_a'"),
            'gains.lambda': ([0.0] * 3, 'override lambda diagonal [s] (heading, x, y); '
                             'all zero = the gain set'),
            'gains.eta': ([0.0] * 3, 'override eta (rad/s, m/s, m/s); all zero = the gain set'),
            'gains.phi': ([0.0] * 3, 'override phi (rad, m, m); all zero = the gain set'),
            'min_speed_m_s': (0.1, 'below this surge speed the law degrades safely [m/s]'),
            'open_loop.enabled': (False, 'publish the fixed open_loop.* command (thesis V-1)'),
            'open_loop.rpm': (500.0, 'open-loop propeller rpm [rev/min]'),
            'open_loop.bow_rudder_rad': (0.0, 'open-loop bow rudder [rad]'),
            'open_loop.stern_rudder_rad': (0.0, 'open-loop stern rudder [rad]'),
            'limits.rudder_limit_rad': (math.radians(25.0), 'rudder limit [rad]'),
            'limits.rpm_max': (500.0, 'propeller rpm limit [rev/min]'),
            'safe.rpm': (0.0, 'rpm of the safe command [rev/min]'),
            'stale.hold_after_s': (0.3, 'real time: reference age that holds the command [s]'),
            'stale.safe_after_s': (1.0, 'real time: input age that safes the command [s]'),
            'topic.odometry': (TOPICS['odometry'], 'odometry topic (in)'),
            'topic.reference': (TOPICS['reference'], 'guidance reference topic (in)'),
            'topic.command': (TOPICS['command'], 'actuator command topic (out)'),
            'topic.status': (TOPICS['status'], 'sliding-mode status topic (out)'),
            'topic.diagnostics': (TOPICS['diagnostics'], 'diagnostics topic (out)'),
        }.items()}
        gains = _GAIN_SETS.get(str(p['gains']))
        if gains is None:
            raise ValueError(f"parameter gains must be one of {sorted(_GAIN_SETS)}, got "
                             f"{p['gains']!r}")
        overrides = {k: tuple(p[f'gains.{k}']) for k in ('lambda', 'eta', 'phi')
                     if any(p[f'gains.{k}'])}
        if overrides:
            gains = type(gains)(lambda_=overrides.get('lambda', gains.lambda_),
                                eta=overrides.get('eta', gains.eta),
                                phi=overrides.get('phi', gains.phi))
        self._limits = ActuatorLimits(rudder_limit_rad=p['limits.rudder_limit_rad'],
                                      rpm_max=p['limits.rpm_max'])
        self._controller = SlidingModeController(VehicleParams.from_thesis(), gains,
                                                 self._limits,
                                                 min_speed_m_s=p['min_speed_m_s'])
        self._safe = ActuatorCommand(rpm=p['safe.rpm'], bow_rudder_rad=0.0,
                                     stern_rudder_rad=0.0)
        self._open_loop = ActuatorCommand(
            rpm=p['open_loop.rpm'], bow_rudder_rad=p['open_loop.bow_rudder_rad'],
            stern_rudder_rad=p['open_loop.stern_rudder_rad']) if p['open_loop.enabled'] else None
        self._lockstep = bool(p['lockstep'])
        self._hold_after_s = float(p['stale.hold_after_s'])
        self._safe_after_s = float(p['stale.safe_after_s'])
        self._cmd_pub = self.create_publisher(ActuatorCommandMsg, p['topic.command'], QOS_STREAM)
        self._status_pub = self.create_publisher(SlidingModeStatus, p['topic.status'],
                                                 QOS_STREAM)
        self._diag_pub = self.create_publisher(DiagnosticArray, p['topic.diagnostics'],
                                               QOS_STREAM)
        self.create_subscription(Odometry, p['topic.odometry'], self._on_odometry, QOS_STREAM)
        self.create_subscription(GuidanceReference, p['topic.reference'], self._on_reference,
                                 QOS_STREAM)
        self._odometry: StampCache[Odometry] = StampCache()
        self._references: StampCache[GuidanceReference] = StampCache()
        self._answers: StampCache[tuple[ActuatorCommandMsg, SlidingModeStatus]] = StampCache()
        self._last_answered = -1
        self._rejected = 0
        self._last_cmd: ActuatorCommand = self._safe
        self._last_ref: GuidanceReference | None = None
        self._last_ref_wall = -math.inf
        self._last_odom_wall = time.monotonic()
        if not self._lockstep:
            self.create_timer(0.1, self._stale_check)

    # --- inputs ---------------------------------------------------------------------------
    def _on_odometry(self, msg: Odometry) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        if self._lockstep:
            self._odometry.put(stamp, msg)
            self._try_answer(stamp)
            return
        self._last_odom_wall = time.monotonic()
        age = time.monotonic() - self._last_ref_wall
        if self._last_ref is None or age > self._safe_after_s:
            self._publish(stamp, self._safe, None, SlidingModeStatus.STATE_SAFE)
        elif age > self._hold_after_s:
            self._publish(stamp, self._last_cmd, None, SlidingModeStatus.STATE_HOLD)
        else:
            self._answer(stamp, msg, self._last_ref)

    def _on_reference(self, msg: GuidanceReference) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        if self._lockstep:
            self._references.put(stamp, msg)
            self._try_answer(stamp)
            return
        try:
            reference_arrays(msg)
        except ValueError as err:
            self._reject(str(err))
            return
        self._last_ref, self._last_ref_wall = msg, time.monotonic()

    def _try_answer(self, stamp: int) -> None:
        cached = self._answers.get(stamp)
        if cached is not None:  # a re-sent input: repeat the answer, never recompute
            self._cmd_pub.publish(cached[0])
            self._status_pub.publish(cached[1])
            return
        odom, ref = self._odometry.get(stamp), self._references.get(stamp)
        if odom is None or ref is None:
            return
        if stamp < self._last_answered:
            self._reject(f'input stamp {stamp} ns is older than the last step answered')
            return
        self._last_answered = stamp
        self._answer(stamp, odom, ref)

    # --- law ------------------------------------------------------------------------------
    def _answer(self, stamp: int, odom: Odometry, ref: GuidanceReference) -> None:
        if self._open_loop is not None:
            self._publish(stamp, self._open_loop, None, SlidingModeStatus.STATE_ACTIVE)
            return
        try:
            state = state_from_odometry(odom)
            yd, yd_dot, yd_ddot = reference_arrays(ref)
            out = self._controller.compute(state.as_array(), yd, yd_dot, yd_ddot)
        except (ValueError, AutopilotInputError) as err:
            self._reject(f'{err}; commanding the safe output')
            self._publish(stamp, self._safe, None, SlidingModeStatus.STATE_SAFE)
            return
        self._last_cmd = out.command
        self._publish(stamp, out.command, out, SlidingModeStatus.STATE_ACTIVE)

    def _stale_check(self) -> None:
        if time.monotonic() - self._last_odom_wall > self._safe_after_s:
            self._publish(self.get_clock().now().nanoseconds, self._safe, None,
                          SlidingModeStatus.STATE_SAFE)

    # --- outputs --------------------------------------------------------------------------
    def _publish(self, stamp: int, cmd: ActuatorCommand, out: SlidingModeOutput | None,
                 state: int) -> None:
        msg = ActuatorCommandMsg()
        msg.header.stamp = ns_to_stamp(stamp)
        msg.header.frame_id = FRAME_BODY
        msg.propeller_rpm = float(cmd.rpm)
        msg.bow_rudder_rad = float(cmd.bow_rudder_rad)
        msg.stern_rudder_rad = float(cmd.stern_rudder_rad)
        status = SlidingModeStatus()
        status.header = msg.header
        status.command_saturated = [msg.propeller_rpm, msg.bow_rudder_rad, msg.stern_rudder_rad]
        status.state = state
        if out is not None:
            status.sigma = [float(v) for v in out.sigma]
            status.command_unsaturated = [float(v) for v in out.delta_unsaturated]
            status.saturated = [bool(v) for v in out.saturated]
            status.low_speed = bool(out.low_speed)
        if self._lockstep:
            self._answers.put(stamp, (msg, status))
        self._cmd_pub.publish(msg)
        self._status_pub.publish(status)

    def _reject(self, message: str) -> None:
        self._rejected += 1
        self.get_logger().warning(message, throttle_duration_sec=1.0)
        self._diag_pub.publish(diagnostic(self, DiagnosticStatus.WARN,
                                          'autopilot: rejected input: ' + message,
                                          {'rejected': self._rejected}))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run auv_autopilot autopilot``."""
    rclpy.init(args=args)
    node = AutopilotNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
