"""Exceptions of auv_bringup (recording, bag reading, metrics, figures)."""
from __future__ import annotations

__all__ = ['BringupError', 'RecordError', 'BagError', 'ScenarioError', 'MissionError']


class BringupError(ValueError):
    """Base class of every error raised by auv_bringup."""


class RecordError(BringupError):
    """A MissionRecord field has the wrong shape, dtype or a value out of its range."""


class BagError(BringupError):
    """A bag is missing, unreadable, or holds no complete lockstep step."""


class ScenarioError(BringupError):
    """A scenario file is malformed; the message names the field and the allowed values."""


class MissionError(BringupError):
    """A mission run failed (a node died, the run stalled or missed its deadline)."""
