"""Vehicle state <-> nav_msgs/Odometry (the plant's side of the odometry contract).

Pose in ``map_ned`` (x north, y east, z down; yaw psi about z-down, clockwise from north
seen from above). Twist in ``base_link_frd``: linear.x = U (surge), linear.y = V (sway),
angular.z = R (yaw rate), all relative to the water as in the thesis' model (III-1).
"""
from __future__ import annotations

import math

from nav_msgs.msg import Odometry

from auv_common.frames import Frames, heading_to_quaternion, quaternion_to_heading
from auv_common.message_rules import QUATERNION_TOL, is_finite
from auv_common.ros.stamps import ns_to_stamp, stamp_to_ns
from auv_dynamics.plant import VehicleState

__all__ = ['odometry_from_state', 'state_from_odometry']


def odometry_from_state(state: VehicleState, stamp_ns: int,
                        frames: Frames = Frames()) -> Odometry:
    """Vehicle state to nav_msgs/Odometry (see the module docstring)."""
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
    if abs(norm - 1.0) > QUATERNION_TOL:
        raise ValueError(f'odometry: orientation quaternion norm {norm:.4f}, expected 1')
    psi = quaternion_to_heading(q.x, q.y, q.z, q.w)
    return VehicleState(t_s=stamp_to_ns(msg.header.stamp) * 1e-9, u_m_s=tw.linear.x,
                        v_m_s=tw.linear.y, r_rad_s=tw.angular.z, psi_rad=psi,
                        x_m=p.x, y_m=p.y)
