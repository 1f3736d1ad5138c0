"""TF, markers and paths derived from a mission's messages (rosbags typestore only, no ROS).

The recorder feeds every message it writes to :class:`VizDeriver`, which returns the derived
messages to write beside it (and to publish live where the types import):

- ``/tf_static``: ``map`` (ENU, REP-103) -> ``map_ned`` (x north, y east, z down), once;
- ``/tf``: ``map_ned`` -> ``base_link_frd`` from each odometry (its frames, pose and stamp);
- ``/viz/mines``: true mines (red spheres) and their R_avoid circles (``visualization_msgs/
  MarkerArray`` in ``map_ned``), from the truth topic;
- ``/viz/mine_estimates``: estimated mines (green spheres) and their 2-sigma covariance
  ellipses, when the estimates change (at most once per 5 s of stamp time, and the final
  ones at :meth:`VizDeriver.finish`);
- ``/viz/sonar_range``: the sonar-range circle in ``base_link_frd`` (frame-locked: it moves
  with the vehicle through TF), once;
- ``/viz/path``: ``nav_msgs/Path`` of the generated path (reference points 0.5 m apart),
  each time it has grown by a quarter (at least 10 points) and at :meth:`VizDeriver.finish`.

Every derived message is stamped with the stamp of the message it comes from.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from auv_common.frames import FRAME_BODY, FRAME_MAP

__all__ = ['FRAME_ENU', 'VIZ_TOPICS', 'VizDeriver', 'ellipse_points',
           'make_message']

FRAME_ENU = 'map'
#: Derived topic -> message type.
VIZ_TOPICS: dict[str, str] = {
    '/tf_static': 'tf2_msgs/msg/TFMessage', '/tf': 'tf2_msgs/msg/TFMessage',
    '/viz/mines': 'visualization_msgs/msg/MarkerArray',
    '/viz/mine_estimates': 'visualization_msgs/msg/MarkerArray',
    '/viz/sonar_range': 'visualization_msgs/msg/MarkerArray',
    '/viz/path': 'nav_msgs/msg/Path',
}
_SQRT_HALF = math.sqrt(0.5)
#: ENU -> NED: a half turn about (1, 1, 0)/sqrt(2) (x_ned = y_enu, y_ned = x_enu, z_ned = -z_enu).
ENU_TO_NED_QUATERNION = (_SQRT_HALF, _SQRT_HALF, 0.0, 0.0)  # x, y, z, w
_BASE_DEFAULTS = {'string': '', 'bool': False}
_NUMPY = {'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'int8': np.int8,
          'uint8': np.uint8, 'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32,
          'uint32': np.uint32, 'int64': np.int64, 'uint64': np.uint64, 'float32': np.float32,
          'float64': np.float64}


def _default(store: Any, node: tuple[Any, Any]) -> Any:
    kind, spec = int(node[0]), node[1]
    if kind == 1:  # BASE
        name = spec[0]
        return _BASE_DEFAULTS.get(name, 0.0 if name.startswith('float') else 0)
    if kind == 2:  # NAME
        return make_message(store, spec)
    sub, count = spec
    if int(sub[0]) == 1 and sub[1][0] in _NUMPY:
        return np.zeros(count if kind == 3 else 0, dtype=_NUMPY[sub[1][0]])
    return [_default(store, sub) for _ in range(count)] if kind == 3 else []


def make_message(store: Any, type_name: str, **fields: Any) -> Any:
    """A message object of ``type_name`` from ``store``; unset fields get zero defaults."""
    defs = store.fielddefs[type_name][1]
    values = {name: fields.pop(name) if name in fields else _default(store, node)
              for name, node in defs}
    if fields:
        raise ValueError(f'{type_name}: unknown fields {sorted(fields)}')
    return store.types[type_name](**values)


def ellipse_points(center: Sequence[float], cov: Sequence[float], *, k: float = 2.0,
                   n: int = 24) -> list[tuple[float, float]]:
    """Closed polygon of the k-sigma ellipse of the 2x2 covariance ``cov`` (row-major)."""
    c = np.array(cov, dtype=np.float64).reshape(2, 2)
    vals, vecs = np.linalg.eigh(0.5 * (c + c.T))
    radii = k * np.sqrt(np.clip(vals, 0.0, None))
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    pts = vecs @ (radii[:, None] * np.vstack([np.cos(a), np.sin(a)]))
    return [(float(center[0] + x), float(center[1] + y)) for x, y in pts.T]


def circle_points(center: Sequence[float], radius: float, n: int = 48
                  ) -> list[tuple[float, float]]:
    """Closed polygon of a circle."""
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    return [(float(center[0] + radius * math.cos(t)), float(center[1] + radius * math.sin(t)))
            for t in a]


class VizDeriver:
    """Derived TF / marker / path messages of a stream of recorded messages.

    Args:
        store: rosbags typestore knowing the contract types (``bag_io.auv_typestore()``).
        topic_keys: Recorded topic name -> contract key ('odometry', 'reference', ...).
        avoid_range_m: R_avoid for the circles around true mines (None: no circles).
        sensor_range_m: Sonar range (None: the detections' ``range_max_m``).
    """

    estimates_period_ns = 5_000_000_000

    def __init__(self, store: Any, topic_keys: dict[str, str], *,
                 avoid_range_m: float | None = None,
                 sensor_range_m: float | None = None) -> None:
        self.store = store
        self.keys = topic_keys
        self.avoid_range_m = avoid_range_m
        self.sensor_range_m = sensor_range_m
        self._static_done = False
        self._last_tf_ns: int | None = None
        self._sonar_done = False
        self._path: list[tuple[int, float, float, float]] = []
        self._path_written_len = 0
        self._path_dirty = False
        self._est_sig: tuple[Any, ...] | None = None
        self._est_ns: int | None = None
        self._est_held: tuple[int, Any] | None = None
        self._frame = FRAME_MAP

    # --- builders --------------------------------------------------------------------------
    def _m(self, type_name: str, **fields: Any) -> Any:
        return make_message(self.store, type_name, **fields)

    def _header(self, stamp_ns: int, frame: str) -> Any:
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        return self._m('std_msgs/msg/Header', frame_id=frame,
                       stamp=self._m('builtin_interfaces/msg/Time', sec=sec, nanosec=nsec))

    def _point(self, x: float, y: float, z: float = 0.0) -> Any:
        return self._m('geometry_msgs/msg/Point', x=float(x), y=float(y), z=float(z))

    def _quat(self, x: float, y: float, z: float, w: float) -> Any:
        return self._m('geometry_msgs/msg/Quaternion', x=x, y=y, z=z, w=w)

    def _color(self, r: float, g: float, b: float, a: float = 1.0) -> Any:
        return self._m('std_msgs/msg/ColorRGBA', r=r, g=g, b=b, a=a)

    def _marker(self, stamp_ns: int, frame: str, ns: str, mid: int, kind: int, *,
                color: Any, scale: float, pos: tuple[float, float] = (0.0, 0.0),
                points: Sequence[tuple[float, float]] = (), locked: bool = False) -> Any:
        pose = self._m('geometry_msgs/msg/Pose', position=self._point(*pos),
                       orientation=self._quat(0.0, 0.0, 0.0, 1.0))
        return self._m('visualization_msgs/msg/Marker', header=self._header(stamp_ns, frame),
                       ns=ns, id=mid, type=kind, action=0, pose=pose,
                       scale=self._m('geometry_msgs/msg/Vector3', x=scale, y=scale, z=scale),
                       color=color, frame_locked=locked,
                       points=[self._point(x, y) for x, y in points])

    def _markers(self, markers: list[Any]) -> Any:
        return self._m('visualization_msgs/msg/MarkerArray', markers=markers)

    def _transform(self, stamp_ns: int, parent: str, child: str, xyz: tuple[float, ...],
                   q: tuple[float, ...]) -> Any:
        tr = self._m('geometry_msgs/msg/Transform',
                     translation=self._m('geometry_msgs/msg/Vector3', x=xyz[0], y=xyz[1],
                                         z=xyz[2]),
                     rotation=self._quat(*q))
        ts = self._m('geometry_msgs/msg/TransformStamped',
                     header=self._header(stamp_ns, parent), child_frame_id=child, transform=tr)
        return self._m('tf2_msgs/msg/TFMessage', transforms=[ts])

    # --- derivation ------------------------------------------------------------------------
    def derive(self, topic: str, log_ns: int, msg: Any) -> list[tuple[str, int, Any]]:
        """Derived (topic, log time, message) of one recorded, deserialized message."""
        key = self.keys.get(topic)
        out: list[tuple[str, int, Any]] = []
        if not self._static_done:
            self._static_done = True
            out.append(('/tf_static', log_ns, self._transform(
                log_ns, FRAME_ENU, self._frame, (0.0, 0.0, 0.0), ENU_TO_NED_QUATERNION)))
        if key == 'odometry':
            out += self._odometry(log_ns, msg)
        elif key == 'reference':
            self._reference(log_ns, msg)
            out += self._path_due(log_ns)
        elif key == 'truth':
            out.append(('/viz/mines', log_ns, self._truth(log_ns, msg)))
        elif key == 'estimates':
            out += self._estimates(log_ns, msg)
        elif key == 'detections' and not self._sonar_done:
            rng = self.sensor_range_m or float(msg.range_max_m)
            if rng > 0.0 and math.isfinite(rng):
                self._sonar_done = True
                out.append(('/viz/sonar_range', log_ns, self._markers([self._marker(
                    log_ns, FRAME_BODY, 'sonar_range', 0, 4, color=self._color(0.2, 0.6, 1.0),
                    scale=0.1, points=circle_points((0.0, 0.0), rng), locked=True)])))
        return out

    def _odometry(self, log_ns: int, msg: Any) -> list[tuple[str, int, Any]]:
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        if stamp == self._last_tf_ns:
            return []  # a lockstep resend
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        if not all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w)):
            return []
        self._last_tf_ns = stamp
        return [('/tf', log_ns, self._transform(stamp, msg.header.frame_id or FRAME_MAP,
                                                msg.child_frame_id or FRAME_BODY,
                                                (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)))]

    def _reference(self, log_ns: int, msg: Any) -> None:
        x, y, h = float(msg.x_m), float(msg.y_m), float(msg.heading_rad)
        if not all(math.isfinite(v) for v in (x, y, h)):
            return
        if self._path and math.hypot(x - self._path[-1][1], y - self._path[-1][2]) < 0.5:
            return
        self._path.append((log_ns, x, y, h))
        self._path_dirty = True

    def _path_due(self, log_ns: int) -> list[tuple[str, int, Any]]:
        if not self._path_dirty or len(self._path) < max(self._path_written_len + 10,
                                                          1.25 * self._path_written_len):
            return []  # geometric growth: the bag holds O(points) path poses in all
        return [self.path_message(log_ns)]

    def path_message(self, log_ns: int) -> tuple[str, int, Any]:
        """The generated path so far as ``/viz/path`` (nav_msgs/Path in map_ned)."""
        self._path_written_len, self._path_dirty = len(self._path), False
        poses = []
        for t, x, y, h in self._path:
            pose = self._m('geometry_msgs/msg/Pose', position=self._point(x, y),
                           orientation=self._quat(0.0, 0.0, math.sin(0.5 * h),
                                                  math.cos(0.5 * h)))
            poses.append(self._m('geometry_msgs/msg/PoseStamped',
                                 header=self._header(t, self._frame), pose=pose))
        return '/viz/path', log_ns, self._m('nav_msgs/msg/Path',
                                            header=self._header(log_ns, self._frame),
                                            poses=poses)

    def _truth(self, log_ns: int, msg: Any) -> Any:
        markers = []
        for i, m in enumerate(msg.mines):
            markers.append(self._marker(log_ns, self._frame, 'mines_true', i, 2,
                                        color=self._color(1.0, 0.1, 0.1), scale=1.0,
                                        pos=(m.x_m, m.y_m)))
            if self.avoid_range_m:
                markers.append(self._marker(
                    log_ns, self._frame, 'r_avoid', i, 4, color=self._color(1.0, 0.4, 0.1, 0.8),
                    scale=0.08, points=circle_points((m.x_m, m.y_m), self.avoid_range_m)))
        return self._markers(markers)

    def _estimates(self, log_ns: int, msg: Any) -> list[tuple[str, int, Any]]:
        sig = tuple((m.id, round(m.x_m, 3), round(m.y_m, 3), m.detection_count)
                    for m in msg.mines)
        if sig == self._est_sig:
            return []
        if self._est_ns is not None and log_ns - self._est_ns < self.estimates_period_ns:
            self._est_held = (log_ns, msg)  # written when due, or by finish()
            return []
        self._est_sig, self._est_ns, self._est_held = sig, log_ns, None
        markers = [self._marker(log_ns, self._frame, 'mines_estimated', 0, 3,
                                color=self._color(0.0, 0.0, 0.0, 0.0), scale=0.0)]
        markers[0].action = 3  # DELETEALL of this namespace's earlier set
        for m in msg.mines:
            if not all(math.isfinite(v) for v in (m.x_m, m.y_m, *m.covariance_m2)):
                continue
            markers.append(self._marker(log_ns, self._frame, 'mines_estimated', int(m.id), 2,
                                        color=self._color(0.1, 0.8, 0.1), scale=0.6,
                                        pos=(m.x_m, m.y_m)))
            markers.append(self._marker(
                log_ns, self._frame, 'estimate_2sigma', int(m.id), 4,
                color=self._color(0.1, 0.8, 0.1, 0.8), scale=0.05,
                points=ellipse_points((m.x_m, m.y_m), m.covariance_m2)))
        return [('/viz/mine_estimates', log_ns, self._markers(markers))]

    def finish(self, log_ns: int) -> list[tuple[str, int, Any]]:
        """Messages due at the end of the recording (the final estimates, the complete path)."""
        out = [self.path_message(log_ns)] if self._path_dirty else []
        if self._est_held is not None:
            held_ns, msg = self._est_held
            self._est_ns = None
            out += self._estimates(held_ns, msg)
        return out
