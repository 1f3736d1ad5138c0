"""Exceptions of the contract and of the pure cores built on it."""
from __future__ import annotations

__all__ = ['AuvError', 'ParameterError']


class AuvError(ValueError):
    """Base class of the value errors of the pure cores (``auv_dynamics.DynamicsError``)."""


class ParameterError(AuvError):
    """A parameter (vehicle, actuator, current, node option) is out of its range."""
