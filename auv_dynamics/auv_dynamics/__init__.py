"""AUV II horizontal-plane plant (surge, sway, yaw) of Cottle (1993), pure core and plant node.

The pure core (no ROS): :mod:`.params`, :mod:`.model`, :mod:`.integrator`, :mod:`.plant`
(units, frames, limits and the parameter schema are the contract's: :mod:`auv_common`).
Importing this package does not import rclpy.
"""
from __future__ import annotations

from auv_dynamics.errors import CommandError, DynamicsError, ParameterError, StateError
from auv_dynamics.integrator import IntegratorMode
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import Current, VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState, validate_command

__all__ = ['ActuatorCommand', 'ActuatorLimits', 'CommandError', 'Current', 'DynamicsError',
           'IntegratorMode', 'ParameterError', 'Plant', 'StateError', 'VehicleParams',
           'VehicleState', 'validate_command']
