"""ROS 2 node ``localization``: mine positions in ``map_ned`` from sonar contacts and odometry.

Joins ``auv_msgs/SonarDetections`` and ``nav_msgs/Odometry`` by stamp (either may arrive
first), updates the pure :class:`auv_sonar_sim.localization.MineLocalizer` once per stamp and
publishes every current estimate as ``auv_msgs/MineEstimates`` with that stamp (frame
``map_ned``, covariance row-major), also for scans without contacts: the path generator steps
on this message in lockstep. A repeated detections stamp republishes the cached estimates
(idempotent); a repeated odometry stamp alone publishes nothing (the sonar answers the same
repeated odometry with repeated detections, which triggers the republish). In real time a scan
whose odometry stamp never arrives is paired with the latest odometry at most
``realtime.max_pose_age_s`` away. See docs/nodes_guidance_sonar.md.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import cast

from nav_msgs.msg import Odometry
from rclpy.node import Node

from auv_dynamics.plant import VehicleState
from auv_common.frames import FRAME_BODY, FRAME_MAP
from auv_common.ros.qos import QOS_STREAM, odometry_qos
from auv_common.topics import TOPICS
from auv_common.ros.stamps import StampCache, ns_to_stamp, stamp_to_ns
from auv_common.ros.params import (declare, declare_dataclass, declare_frames,
                                   declare_input_parameters)
from auv_common.ros.node import run_node
from auv_common.units import seconds_to_ns
from auv_dynamics.odometry import state_from_odometry
from auv_common.message_rules import (MAX_CONTACTS, MAX_POSITION_M, Problem, first_nonfinite,
                                      first_unbounded)
from auv_common.ros.input_guard import InputGuard, odometry_problem
from auv_msgs.msg import MineEstimate as MineEstimateMsg
from auv_msgs.msg import MineEstimates, SonarDetections
from auv_sonar_sim.localization import LocalizationParams, MineEstimate, MineLocalizer
from auv_sonar_sim.sonar import Detection

__all__ = ['LocalizationNode', 'detections_from_msg', 'estimates_to_msg', 'main']


#: Bound of |bearing_rad| of a contact (bearings outside +-pi are used through cos/sin).
MAX_BEARING_RAD = 1000.0


def detections_problem(msg: SonarDetections, frame_id: str = FRAME_BODY) -> Problem | None:
    """What is wrong with a detections message (frame, size, range_max, NaN/inf/bounds,
    negative range), or None."""
    if msg.header.frame_id != frame_id:
        return 'header.frame_id', f"'{msg.header.frame_id}', expected '{frame_id}'"
    if len(msg.detections) > MAX_CONTACTS:
        return 'detections', f'{len(msg.detections)} contacts, more than the cap {MAX_CONTACTS}'
    if not (math.isfinite(msg.range_max_m) and 0.0 < msg.range_max_m <= MAX_POSITION_M):
        return 'range_max_m', f'must be finite and in (0, {MAX_POSITION_M}], got {msg.range_max_m}'
    for i, d in enumerate(msg.detections):
        bad = first_unbounded(((f'detections[{i}].range_m', d.range_m, MAX_POSITION_M),
                               (f'detections[{i}].bearing_rad', d.bearing_rad,
                                MAX_BEARING_RAD)))
        if bad is not None:
            return bad
        if d.range_m < 0.0:
            return f'detections[{i}].range_m', f'negative ({d.range_m})'
    return None


def detections_from_msg(msg: SonarDetections) -> list[Detection]:
    """``auv_msgs/SonarDetections`` to core detections (base_link_frd)."""
    return [Detection(float(d.range_m), float(d.bearing_rad)) for d in msg.detections]


def estimates_to_msg(estimates: Sequence[MineEstimate], stamp_ns: int,
                     frame_id: str = FRAME_MAP) -> MineEstimates:
    """Core estimates to ``auv_msgs/MineEstimates`` (``frame_id``: the map frame; covariance
    row-major)."""
    msg = MineEstimates()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.mines = [MineEstimateMsg(
        id=int(e.id), x_m=float(e.x_m), y_m=float(e.y_m),
        covariance_m2=[float(v) for v in e.covariance_m2.reshape(4)],
        detection_count=int(e.detection_count)) for e in estimates]
    return msg


class LocalizationNode(Node):
    """Mine localizer: one ``MineLocalizer.update`` per (odometry, detections) stamp."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__('localization', **kwargs)  # type: ignore[arg-type]
        self._topics = {key: str(declare(self, f'topic.{key}', TOPICS[key], f'{key} topic'))
                        for key in ('odometry', 'detections', 'estimates', 'diagnostics')}
        self._lockstep = bool(declare(self, 'lockstep', True,
                                      'lockstep: inputs joined by stamp (see CONTRACT.md)'))
        max_future_s, throttle_s = declare_input_parameters(self)
        self._frames = declare_frames(self)
        odom_qos = odometry_qos(self, self._lockstep)
        max_age_s = float(cast(float, declare(
            self, 'realtime.max_pose_age_s', 0.2,
            'real time only: pair a scan with the latest odometry at most this far from its '
            'stamp when no odometry has its stamp [s]')))
        if not (math.isfinite(max_age_s) and max_age_s >= 0.0):
            raise ValueError(f'realtime.max_pose_age_s must be >= 0 (s), got {max_age_s}')
        self._max_age_ns = seconds_to_ns(max_age_s)
        self._params: LocalizationParams = declare_dataclass(self, LocalizationParams,
                                                             'localization')
        self._localizer = MineLocalizer(self._params)
        self._guard = InputGuard(self, diagnostics_topic=self._topics['diagnostics'],
                                 lockstep=self._lockstep, max_future_s=max_future_s,
                                 warn_throttle_s=throttle_s)
        self._poses: StampCache[VehicleState] = StampCache()
        self._scans: StampCache[list[Detection]] = StampCache()
        self._last: tuple[int, MineEstimates] | None = None
        self._pub = self.create_publisher(MineEstimates, self._topics['estimates'], QOS_STREAM)
        self._subs = [
            self.create_subscription(Odometry, self._topics['odometry'], self._on_odometry,
                                     odom_qos),
            self.create_subscription(SonarDetections, self._topics['detections'],
                                     self._on_detections, QOS_STREAM),
        ]

    @property
    def params(self) -> LocalizationParams:
        """The localizer parameters."""
        return self._params

    @property
    def rejected_count(self) -> int:
        """Number of rejected input messages so far."""
        return self._guard.rejected

    @property
    def _last_ns(self) -> int | None:
        return None if self._last is None else self._last[0]

    def _on_odometry(self, msg: Odometry) -> None:
        try:
            topic = self._topics['odometry']
            problem = odometry_problem(msg, self._frames.map)
            stamp = stamp_to_ns(msg.header.stamp)
            if problem is None and stamp == self._last_ns:
                return  # repeated odometry: the repeated detections trigger the republish
            if self._guard.rejects(topic,
                                   problem or self._guard.stamp_problem(stamp, self._last_ns)):
                return
            self._poses.put(stamp, state_from_odometry(msg))
            self._try_step(stamp)
        except Exception as exc:
            self._guard.error('odometry callback', exc)

    def _on_detections(self, msg: SonarDetections) -> None:
        try:
            topic = self._topics['detections']
            if self._guard.rejects(topic, detections_problem(msg, self._frames.base_link)):
                return
            stamp = stamp_to_ns(msg.header.stamp)
            if self._last is not None and stamp == self._last[0]:
                self._pub.publish(self._last[1])  # idempotent: same stamp, same estimates
                return
            if self._guard.rejects(topic, self._guard.stamp_problem(stamp, self._last_ns)):
                return
            self._scans.put(stamp, detections_from_msg(msg))
            if not self._try_step(stamp) and not self._lockstep:
                self._try_latest_pose(stamp)
        except Exception as exc:
            self._guard.error('detections callback', exc)

    def _try_step(self, stamp: int) -> bool:
        pose, scan = self._poses.get(stamp), self._scans.get(stamp)
        last = self._last_ns
        if pose is None or scan is None or (last is not None and (
                stamp == last or (self._lockstep and stamp < last))):
            return False  # real time: the stamp checks of the callbacks decided the order
        self._step(stamp, pose, scan)
        return True

    def _try_latest_pose(self, stamp: int) -> None:
        latest = self._poses.latest()
        if latest is not None and abs(latest[0] - stamp) <= self._max_age_ns:
            scan = self._scans.get(stamp)
            if scan is not None:
                self._step(stamp, latest[1], scan)

    def _step(self, stamp: int, pose: VehicleState, scan: list[Detection]) -> None:
        estimates = self._localizer.update(scan, pose.x_m, pose.y_m, pose.psi_rad)
        out = estimates_to_msg(estimates, stamp, self._frames.map)
        for i, m in enumerate(out.mines):
            bad = first_nonfinite([(f'mines[{i}].x_m', m.x_m), (f'mines[{i}].y_m', m.y_m)]
                                  + [(f'mines[{i}].covariance_m2', v) for v in m.covariance_m2])
            if bad is not None:
                raise ArithmeticError(f'localizer produced a non-finite output: {bad[0]}')
        self._last = (stamp, out)
        self._pub.publish(out)


def main(args: list[str] | None = None) -> int:
    """Run the localization node until shutdown."""
    return run_node(LocalizationNode, 'localization', args)


if __name__ == '__main__':
    raise SystemExit(main())
