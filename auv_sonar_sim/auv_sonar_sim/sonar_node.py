"""ROS 2 node ``sonar``: the simulated sonar over a simulated minefield (plays the ocean).

Subscribes ``nav_msgs/Odometry`` (pose in ``map_ned``), scans the ground-truth minefield with the
pure :class:`auv_sonar_sim.sonar.Sonar` core once per odometry stamp and publishes
``auv_msgs/SonarDetections`` with the same stamp (frame ``base_link_frd``: range, bearing from
the bow, positive to starboard). Lockstep and real time behave the same (one scan per odometry
stamp); a repeated stamp republishes the cached scan and never rescans (the core is stateful:
closing-only memory, random generator). Bad input is rejected with a throttled warning and a
``diagnostic_msgs/DiagnosticArray`` (see docs/nodes_guidance_sonar.md); the checks and the
reporting are :mod:`auv_common.ros.input_guard`'s.
"""
from __future__ import annotations

from collections.abc import Sequence

from nav_msgs.msg import Odometry
from rclpy.node import Node

from auv_common.ros.typed import node_logger
from auv_common.frames import FRAME_BODY
from auv_common.ros.qos import QOS_STREAM, odometry_qos
from auv_common.topics import TOPICS
from auv_common.ros.params import (declare, declare_dataclass, declare_frames, declare_float_array,
                                   declare_input_parameters)
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns
from auv_common.ros.node import run_node
from auv_dynamics.odometry import state_from_odometry
from auv_common.ros.input_guard import InputGuard, odometry_problem
from auv_common.message_rules import first_nonfinite
from auv_msgs.msg import SonarDetection, SonarDetections
from auv_sonar_sim.minefield import Minefield, load_minefield
from auv_sonar_sim.sonar import Detection, Sonar, SonarParams

__all__ = ['SonarNode', 'detections_to_msg', 'main']

def detections_to_msg(detections: Sequence[Detection], stamp_ns: int,
                      range_max_m: float, frame_id: str = FRAME_BODY) -> SonarDetections:
    """Core detections to ``auv_msgs/SonarDetections`` (frame ``frame_id``, the body frame)."""
    msg = SonarDetections()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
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
        max_future_s, throttle_s = declare_input_parameters(self)
        self._frames = declare_frames(self)
        odom_qos = odometry_qos(self, lockstep)
        self._minefield = self._load_minefield()
        self._params: SonarParams = declare_dataclass(self, SonarParams, 'sonar')
        self._sonar = Sonar(self._minefield, self._params)
        self._guard = InputGuard(self, diagnostics_topic=topics['diagnostics'],
                                 lockstep=lockstep, max_future_s=max_future_s,
                                 warn_throttle_s=throttle_s)
        self._topics = topics
        self._last: tuple[int, SonarDetections] | None = None
        self._pub = self.create_publisher(SonarDetections, topics['detections'], QOS_STREAM)
        self._sub = self.create_subscription(Odometry, topics['odometry'], self._on_odometry,
                                             odom_qos)
        node_logger(self).info(f'sonar: {len(self._minefield)} mines, range '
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
                node_logger(self).warning('minefield_file is set: mines.x_m/mines.y_m ignored')
            return load_minefield(path)
        if len(xs) != len(ys):
            raise ValueError(f'mines.x_m ({len(xs)}) and mines.y_m ({len(ys)}) must have the '
                             'same length')
        return Minefield.explicit([[x, y] for x, y in zip(xs, ys, strict=False)])

    def _on_odometry(self, msg: Odometry) -> None:
        try:
            self._handle(msg)
        except Exception as exc:
            self._guard.error('odometry callback', exc)

    def _handle(self, msg: Odometry) -> None:
        topic = self._topics['odometry']
        if self._guard.rejects(topic, odometry_problem(msg, self._frames.map)):
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if self._last is not None and stamp == self._last[0]:
            self._pub.publish(self._last[1])  # idempotent: same stamp, same scan
            return
        last_ns = None if self._last is None else self._last[0]
        if self._guard.rejects(topic, self._guard.stamp_problem(stamp, last_ns)):
            return
        state = state_from_odometry(msg)
        detections = self._sonar.scan(state.x_m, state.y_m, state.psi_rad)
        out = detections_to_msg(detections, stamp, self._params.range_max_m,
                                self._frames.base_link)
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
