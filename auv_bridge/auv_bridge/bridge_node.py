"""ROS node ``vehicle_bridge``: the vehicle contract over the AUV1 UDP link (plant drop-in).

Publishes ``topic.odometry`` (and ``topic.clock`` in lockstep) from accepted STATE datagrams,
stamped with their t_ns; forwards ``topic.command`` as CMD datagrams after validation (a NaN,
inf or out-of-range command, or one in another frame than ``frame.base_link``, is never
sent: the safe command goes instead). Command stamps are checked against the vehicle's time
(the t_ns of the latest STATE): in lockstep a command must carry exactly that stamp; in real
time one stamped more than ``input.max_future_s`` ahead of it, more than
``watchdog.timeout_s`` behind it or before the last forwarded command is dropped and counted
(``future_stamps``, ``old_commands``, ``unexpected_stamps``): it never moves the expected
stamp. In real time a command watchdog sends the safe command while no valid ROS command came
for ``watchdog.timeout_s``. ``topic.diagnostics`` carries the link counters.

A receive thread blocks on the UDP socket and handles each datagram at once (verify, publish
odometry) under a lock shared with the executor's callbacks: no polling and no hand-off to the
executor, so a STATE becomes odometry in ~0.2 ms (docs/bridge.md). The socket is a
:class:`~auv_bridge.link.LinkSocket`: the vehicle's datagrams come first and a flood from other
sources costs a bounded amount of work (docs/reliability.md, "Link under flood").
"""
from __future__ import annotations

import math
import sys
import threading
import time
from collections import deque
from typing import Any

import rclpy
from auv_msgs.msg import ActuatorCommand as ActuatorCommandMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from auv_bridge.errors import BridgeError, ConfigError
from auv_bridge.link import LinkSocket
from auv_bridge.protocol import CommandMessage, MessageKind, StateMessage, parse_endpoint
from auv_bridge.security import Receiver, RejectReason, Sender, load_key
from auv_bridge.watchdog import CommandWatchdog
from auv_dynamics.params import ActuatorLimits
from auv_dynamics.plant import VehicleState
from auv_dynamics.plant_node_params import LockstepTiming
from auv_dynamics.ros_input import InputGuard, Problem, actuator_problems, command_problems
from auv_dynamics.ros_common import (QOS_CLOCK, QOS_STREAM, TOPICS, declare, declare_dataclass,
                                     declare_frames, graph_stamp, ns_to_stamp, odometry_from_state,
                                     quiet_teardown, seconds_to_ns, stamp_to_ns,
                                     unknown_parameters)

__all__ = ['VehicleBridge', 'main']

_OK, _WARN, _ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR

#: The bridge checks commands against the limits; the vehicle applies its own actuator lags.
_LAGS = frozenset({'rudder_time_constant_s', 'rpm_time_constant_s'})


class _Latency:
    """Last N latencies in microseconds: median, p99, max for the diagnostics."""

    def __init__(self, size: int = 2000) -> None:
        self._us: deque[float] = deque(maxlen=size)

    def add(self, dt_ns: int) -> None:
        self._us.append(dt_ns * 1e-3)

    def summary(self) -> dict[str, float]:
        if not self._us:
            return {}
        s = sorted(self._us)
        return {'median_us': s[len(s) // 2], 'p99_us': s[min(len(s) - 1, int(0.99 * len(s)))],
                'max_us': s[-1]}


class VehicleBridge(Node):
    """Vehicle contract (odometry out, actuator command in) over the authenticated UDP link."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('vehicle_bridge', **kwargs)
        self.lockstep = bool(declare(self, 'lockstep', True,
                                     'lockstep (CONTRACT.md) or real time'))
        # the plant's lockstep.* parameters: same names, defaults and ranges (one schema)
        timing: LockstepTiming = declare_dataclass(self, LockstepTiming, 'lockstep')
        self.start_delay_s = timing.start_delay_s
        self.min_subscribers = timing.min_subscribers
        self.resend_timeout_s = timing.resend_timeout_s
        topics = {key: str(declare(self, f'topic.{key}', TOPICS[key], f'{key} topic'))
                  for key in ('odometry', 'command', 'clock', 'diagnostics')}
        key_file = str(declare(self, 'key_file', '',
                               'shared key file (mode 0600, >= 16 bytes)'))
        allow_remote = bool(declare(self, 'link.allow_non_loopback', False,
                                    'allow non-127/8 endpoints'))
        bind = parse_endpoint(str(declare(self, 'link.bind', '127.0.0.1:47002',
                                          'local IPV4:PORT')),
                              allow_non_loopback=allow_remote)
        self.peer = parse_endpoint(str(declare(self, 'link.peer', '127.0.0.1:47001',
                                               'vehicle IPV4:PORT')),
                                   allow_non_loopback=allow_remote)
        allow_wr = bool(declare(self, 'link.allow_world_readable_key', False,
                                'accept an o+r key file'))
        backstep = int(declare(self, 'link.max_backstep_ns', 0,
                               'tolerated stamp step back [ns]'))
        self.state_timeout_s = float(declare(self, 'link.state_timeout_s', 1.0,
                                             'vehicle silent -> ERROR'))
        wd_timeout = float(declare(self, 'watchdog.timeout_s', 0.5,
                                   'no ROS command -> safe command [s]'))
        self.period_s = float(declare(self, 'watchdog.period_s', 0.05,
                                      'watchdog / housekeeping period'))
        limits: ActuatorLimits = declare_dataclass(self, ActuatorLimits, 'limits', skip=_LAGS)
        self.rpm_max, self.rudder_limit_rad = limits.rpm_max, limits.rudder_limit_rad
        self.allow_reverse = bool(declare(self, 'limits.allow_reverse', False, 'allow rpm < 0'))
        safe_rpm = float(declare(self, 'watchdog.safe_rpm', 0.0, 'rpm of the safe command'))
        diag_period_s = float(declare(self, 'diagnostics.period_s', 1.0,
                                      'diagnostics period [s]'))
        max_future_s = float(declare(self, 'input.max_future_s', 1.0,
                                     'real time: drop a command stamped this far ahead of the '
                                     'vehicle time [s]'))
        if not (math.isfinite(max_future_s) and max_future_s > 0.0):
            raise ConfigError(f'input.max_future_s must be finite and > 0, got {max_future_s!r}')
        self.max_future_ns = seconds_to_ns(max_future_s)
        self.max_age_ns = seconds_to_ns(wd_timeout) if math.isfinite(wd_timeout) else 0
        self.frames = declare_frames(self)
        self._limits = limits
        if actuator_problems((safe_rpm, 0.0, 0.0), rpm_max=self.rpm_max,
                             rudder_limit_rad=self.rudder_limit_rad,
                             allow_reverse=self.allow_reverse, rel_tol=0.0):
            raise ConfigError(f'watchdog.safe_rpm {safe_rpm!r} is outside the rpm limits')
        if not key_file:
            raise ConfigError('parameter key_file is required (a file, mode 0600)')
        key = load_key(key_file, allow_world_readable=allow_wr)
        self.safe = (safe_rpm, 0.0, 0.0)
        self._sender = Sender(key)
        self.receiver = Receiver(key, expect=MessageKind.STATE, peer=self.peer,
                                 max_backstep_ns=backstep)
        self.watchdog = CommandWatchdog(wd_timeout)
        self.counters = dict.fromkeys((
            'states', 'state_resends', 'odometry_published', 'odometry_resends', 'commands',
            'commands_sent', 'invalid_commands', 'safe_commands', 'duplicate_commands',
            'unexpected_stamps', 'future_stamps', 'old_commands', 'early_commands',
            'send_errors', 'watchdog_trips'), 0)
        self._latency_rx, self._latency_tx = _Latency(), _Latency()
        self._latest: StateMessage | None = None
        self._latest_odom: Odometry | None = None
        self._prev_t_ns: int | None = None
        self._published_t_ns: int | None = None
        self._last_pub_s = -math.inf
        self._last_state_s: float | None = None
        self._forwarded: tuple[int, float] | None = None
        self._last_cmd_t_ns = 0
        self._t_start = time.monotonic()
        self._started = not self.lockstep
        self._rejected_reported = 0
        self._invalid_reason = ''

        self._pub_odom = self.create_publisher(Odometry, topics['odometry'], QOS_STREAM)
        self._pub_clock = (self.create_publisher(Clock, topics['clock'], QOS_CLOCK)
                           if self.lockstep else None)
        self._guard = InputGuard(self, diagnostics_topic=topics['diagnostics'],
                                 lockstep=self.lockstep)
        self._pub_diag = self._guard.diagnostics_publisher  # one publisher on the topic
        self._command_topic = topics['command']
        self._invalid_published_s = -math.inf  # wall time of the last link report on one
        self.create_subscription(ActuatorCommandMsg, topics['command'], self._on_command,
                                 QOS_STREAM)
        self._lock = threading.RLock()  # receive thread vs executor callbacks
        self._link = LinkSocket(bind, self.peer)
        self._foreign_seen = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._receive_loop, name='udp_rx', daemon=True)
        self._thread.start()
        self.create_timer(self.period_s, self._on_timer)
        self.create_timer(diag_period_s, self.publish_diagnostics)
        self.get_logger().info(
            f'{"lockstep" if self.lockstep else "real time"}: bound {bind[0]}:{bind[1]}, '
            f'vehicle {self.peer[0]}:{self.peer[1]}')

    # ---- UDP side -------------------------------------------------------------------------
    def _receive_loop(self) -> None:
        while not self._stop.is_set():
            self._link.wait(0.1)
            if self._stop.is_set():
                return
            items = self._link.receive()
            t_rx_ns = time.monotonic_ns()
            foreign = self._link.counters['foreign']
            if not items and foreign == self._foreign_seen:
                continue
            with self._lock:
                self.receiver.count(RejectReason.WRONG_SOURCE, foreign - self._foreign_seen)
                self._foreign_seen = foreign
                for data, source in items:
                    try:
                        msg = self.receiver.accept(data, source)
                    except BridgeError as exc:
                        self.get_logger().warning(f'dropped datagram from {source}: {exc}',
                                                  throttle_duration_sec=5.0)
                        continue
                    assert isinstance(msg, StateMessage)
                    self._on_state(msg, t_rx_ns)

    def _on_state(self, msg: StateMessage, t_rx_ns: int) -> None:
        self.counters['states'] += 1
        self._last_state_s = time.monotonic()
        if self._latest is not None and msg.t_ns == self._latest.t_ns:
            self.counters['state_resends'] += 1
            self._forwarded = None  # the vehicle still waits: forward command k again
        else:
            self._prev_t_ns = None if self._latest is None else self._latest.t_ns
        self._latest = msg
        if self.lockstep:  # the step's time: diagnostics share the clock of the odometry
            self.graph_time_ns = msg.t_ns
        state = VehicleState(t_s=msg.t_ns * 1e-9, u_m_s=msg.u_m_s, v_m_s=msg.v_m_s,
                             r_rad_s=msg.r_rad_s, psi_rad=msg.psi_rad, x_m=msg.x_m, y_m=msg.y_m)
        self._latest_odom = odometry_from_state(state, msg.t_ns, self.frames)
        if self._started:
            self._publish_odometry()
            self._latency_rx.add(time.monotonic_ns() - t_rx_ns)

    def _publish_odometry(self) -> None:
        if self._latest is None or self._latest_odom is None:
            return
        if self._pub_clock is not None:
            self._pub_clock.publish(Clock(clock=ns_to_stamp(self._latest.t_ns)))
        self._pub_odom.publish(self._latest_odom)
        if self._published_t_ns == self._latest.t_ns:
            self.counters['odometry_resends'] += 1
        self._published_t_ns = self._latest.t_ns
        self._last_pub_s = time.monotonic()
        self.counters['odometry_published'] += 1

    def _send(self, t_ns: int, command: tuple[float, float, float], *, safe: bool) -> None:
        try:
            data = self._sender.seal(CommandMessage(0, t_ns, *command))
            self._link.send(data)
        except (BridgeError, OSError) as exc:
            self.counters['send_errors'] += 1
            self.get_logger().error(f'command not sent: {exc}')
            return
        self.counters['commands_sent'] += 1
        if safe:
            self.counters['safe_commands'] += 1

    # ---- ROS side -------------------------------------------------------------------------
    def _on_command(self, msg: ActuatorCommandMsg) -> None:
        with self._lock:
            self._on_command_locked(msg)

    def _on_command_locked(self, msg: ActuatorCommandMsg) -> None:
        t0 = time.monotonic_ns()
        self.counters['commands'] += 1
        stamp = stamp_to_ns(msg.header.stamp)
        command = (msg.propeller_rpm, msg.bow_rudder_rad, msg.stern_rudder_rad)
        if self.lockstep:
            latest = self._latest
            if latest is None:
                self.counters['early_commands'] += 1
                return
            if stamp == self._prev_t_ns:
                self.counters['duplicate_commands'] += 1
                self._publish_odometry()  # command k-1 again: its output is odometry k
                return
            if stamp != latest.t_ns:
                self.counters['unexpected_stamps'] += 1
                return
            now = time.monotonic()
            if (self._forwarded is not None and self._forwarded[0] == stamp
                    and now - self._forwarded[1] < self.resend_timeout_s):
                self.counters['duplicate_commands'] += 1
                return
            self._forwarded = (stamp, now)
        else:
            dropped = self._realtime_stamp_problem(stamp)
            if dropped:
                self.counters[dropped] += 1
                self.get_logger().warning(
                    f'command stamped {stamp} ns dropped ({dropped}); vehicle time '
                    f'{None if self._latest is None else self._latest.t_ns} ns',
                    throttle_duration_sec=2.0)
                return
        problems = command_problems(msg, self._limits, self.frames.base_link,
                                    allow_reverse=self.allow_reverse, rel_tol=0.0)
        if problems:
            self._reject_command(problems)
            command = self.safe
        elif not self.lockstep:
            self.watchdog.feed(time.monotonic())
        self._last_cmd_t_ns = stamp
        self._send(stamp, command, safe=bool(problems))
        self._latency_tx.add(time.monotonic_ns() - t0)

    def _realtime_stamp_problem(self, stamp: int) -> str:
        """'' if a real-time command stamp may be forwarded, else the counter to bump."""
        latest = self._latest
        if latest is None:
            return 'early_commands'  # no vehicle time yet to check the stamp against
        if stamp > latest.t_ns + self.max_future_ns:
            return 'future_stamps'
        if stamp < self._last_cmd_t_ns:
            return 'unexpected_stamps'
        if stamp < latest.t_ns - self.max_age_ns:
            return 'old_commands'
        return ''

    def _reject_command(self, problems: list[Problem]) -> None:
        """Count and report an invalid command (the shared reject path, throttled per field);
        the link status reports it at once unless it did within ``diagnostics.throttle_s``,
        else at its next period."""
        self.counters['invalid_commands'] += 1
        self._invalid_reason = '; '.join(f'{f}: {d}' for f, d in problems)
        self._guard.reject(self._command_topic, problems, 'replaced by the safe command')
        now = time.monotonic()
        if now - self._invalid_published_s >= self._guard.throttle_s:
            self._invalid_published_s = now
            self.publish_diagnostics()

    def _on_timer(self) -> None:
        with self._lock:
            self._on_timer_locked()

    def _on_timer_locked(self) -> None:
        now = time.monotonic()
        if not self.lockstep:
            tripped_before = self.watchdog.tripped
            if self.watchdog.expired(now):
                if not tripped_before:
                    self.counters['watchdog_trips'] = self.watchdog.trips
                    self.get_logger().warning(
                        f'watchdog: no valid command for {self.watchdog.last_reaction_s:.3f} s,'
                        ' sending the safe command')
                self._send(self._last_cmd_t_ns, self.safe, safe=True)
                if not tripped_before:
                    self.publish_diagnostics()
            return
        if not self._started:
            if (now - self._t_start >= self.start_delay_s
                    and self._pub_odom.get_subscription_count() >= self.min_subscribers):
                self._started = True
                self._publish_odometry()
            return
        latest = self._latest
        answered = self._forwarded is not None and latest is not None \
            and self._forwarded[0] == latest.t_ns
        if latest is not None and not answered and now - self._last_pub_s >= \
                self.resend_timeout_s:
            self._publish_odometry()

    def stats(self) -> dict[str, Any]:
        """Every counter and latency summary reported in the diagnostics."""
        out: dict[str, Any] = {**self.counters}
        out.update({f'rx_{k}': v for k, v in self.receiver.counters.items()})
        self._link.refresh_drops()
        out.update({f'link_{k}': v for k, v in self._link.counters.items()})
        out['link_foreign_sources'] = len(self._link.sources)
        out.update({f'state_to_odometry_{k}': v for k, v in self._latency_rx.summary().items()})
        out.update({f'command_to_datagram_{k}': v for k, v in self._latency_tx.summary().items()})
        out['watchdog_expired'] = (not self.lockstep) and self.watchdog.tripped
        out['watchdog_last_reaction_s'] = self.watchdog.last_reaction_s
        out['last_state_t_ns'] = None if self._latest is None else self._latest.t_ns
        return out

    def publish_diagnostics(self) -> None:
        """One DiagnosticStatus 'vehicle_bridge: link' with every counter."""
        with self._lock:
            self._publish_diagnostics_locked()

    def _publish_diagnostics_locked(self) -> None:
        now = time.monotonic()
        level, text = _OK, 'link ok'
        rejected = self.receiver.rejected
        if rejected > self._rejected_reported:
            level, text = _WARN, f'{rejected - self._rejected_reported} datagrams rejected'
        self._rejected_reported = rejected
        if not self.lockstep and self.watchdog.tripped:
            level, text = _WARN, 'command watchdog: sending the safe command'
        if self._invalid_reason:
            level, text = _ERROR, f'invalid command replaced: {self._invalid_reason}'
            self._invalid_reason = ''
        silent = now - (self._last_state_s if self._last_state_s is not None else self._t_start)
        if silent > self.state_timeout_s:
            level, text = _ERROR, f'no vehicle state for {silent:.1f} s'
        status = DiagnosticStatus(level=level, name='vehicle_bridge: link', message=text,
                                  hardware_id=f'{self.peer[0]}:{self.peer[1]}')
        status.values = [KeyValue(key=k, value=str(v)) for k, v in self.stats().items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = graph_stamp(self)
        self._pub_diag.publish(array)

    def destroy_node(self) -> None:
        """Stop the receive thread and close the socket, then destroy the node."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        self._link.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run auv_bridge vehicle_bridge`` (2: invalid configuration)."""
    rclpy.init(args=args)
    node: VehicleBridge | None = None
    try:
        node = VehicleBridge()
        unknown = unknown_parameters(node)
        if unknown:
            raise ConfigError(f'invalid configuration: unknown parameter(s) {unknown}')
        from auv_dynamics.graph_guard import attach_graph_guard
        attach_graph_guard(node)  # a second graph in the domain: docs/usage.md
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (OSError, ValueError, ParameterException) as exc:  # BridgeError is a ValueError
        print(f'vehicle_bridge: {exc}', file=sys.stderr, flush=True)
        return 2
    finally:
        quiet_teardown(node)
    return 0


if __name__ == '__main__':
    sys.exit(main())
