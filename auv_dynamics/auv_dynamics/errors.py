"""Exceptions of the auv_dynamics pure core."""
from __future__ import annotations

__all__ = ['DynamicsError', 'ParameterError', 'CommandError', 'StateError']


class DynamicsError(ValueError):
    """Base class of every error raised by auv_dynamics."""


class ParameterError(DynamicsError):
    """A parameter (vehicle, actuator, current, integrator option) is out of its range."""


class CommandError(DynamicsError):
    """An actuator command or a state is not finite (NaN or inf)."""


class StateError(DynamicsError):
    """A vehicle state is not finite."""
