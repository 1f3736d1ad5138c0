"""Exceptions of the auv_autopilot pure core."""
from __future__ import annotations

__all__ = ['AutopilotError', 'GainError', 'AutopilotInputError']


class AutopilotError(ValueError):
    """Base class of every error raised by auv_autopilot."""


class GainError(AutopilotError):
    """A sliding-mode gain or controller option is out of its range."""


class AutopilotInputError(AutopilotError):
    """A state or reference given to the controller is not finite (or has the wrong shape)."""
