"""Continuous-curvature path generator with reflexive mine avoidance (Cottle 1993).

Pure cores (no ROS): ``kinematics``, ``steering``, ``avoidance``, ``waypoints``,
``path_generator``. Frame ``map_ned`` (x north, y east, heading clockwise from north), SI.
"""
from __future__ import annotations

from auv_guidance.avoidance import AvoidanceMode, AvoidanceParams, avoidance_dkds
from auv_guidance.errors import GuidanceError
from auv_guidance.kinematics import KinematicsMode, PathState, Reference
from auv_guidance.path_generator import (GuidanceMode, GuidanceOutput, PathGenerator,
                                         PathGeneratorParams)
from auv_guidance.steering import (Leg, SteeringMode, signed_cross_track, steering_dkds,
                                   steering_dkds_saturated)
from auv_guidance.waypoints import ReachedCriterion, Track, TrackFollower, Waypoint

__all__ = [
    'AvoidanceMode', 'AvoidanceParams', 'GuidanceError', 'GuidanceMode', 'GuidanceOutput',
    'KinematicsMode', 'Leg', 'PathGenerator', 'PathGeneratorParams', 'PathState',
    'ReachedCriterion', 'Reference', 'SteeringMode', 'Track', 'TrackFollower', 'Waypoint',
    'avoidance_dkds', 'signed_cross_track', 'steering_dkds', 'steering_dkds_saturated',
]
