"""Exceptions of the auv_dynamics pure core.

:class:`ParameterError` is the contract's (:mod:`auv_common.errors`), so that one class names
an out-of-range parameter everywhere; :data:`DynamicsError` is the contract's base class of
value errors, so that every error listed here is a DynamicsError.
"""
from __future__ import annotations

from auv_common.errors import AuvError, ParameterError

__all__ = ['DynamicsError', 'ParameterError', 'CommandError', 'StateError']

DynamicsError = AuvError


class CommandError(DynamicsError):
    """An actuator command or a state is not finite (NaN or inf)."""


class StateError(DynamicsError):
    """A vehicle state is not finite."""
