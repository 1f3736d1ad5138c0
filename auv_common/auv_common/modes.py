"""Guidance modes: the generator's enum, the wire codes and the one mapping between them.

:class:`GuidanceMode` is what the path generator does this step; :class:`ReferenceMode` is
its code in ``auv_msgs/GuidanceReference.mode`` (the message's ``MODE_*`` constants) and in
the mission record. :data:`MODE_CODES` is the one mapping.
"""
from __future__ import annotations

from enum import Enum, IntEnum

__all__ = ['GuidanceMode', 'ReferenceMode', 'MODE_CODES', 'mode_code']


class GuidanceMode(Enum):
    """What the generator is doing this step."""

    TRACKING = 'tracking'
    AVOIDING = 'avoiding'
    FINISHED = 'finished'
    ALL_STOP = 'all_stop'
    BLOCKED = 'blocked'  # planned mode: no safe route with what is known; holding clear


class ReferenceMode(IntEnum):
    """auv_msgs/GuidanceReference ``mode`` constants."""

    TRACKING = 0
    AVOIDING = 1
    FINISHED = 2
    ALL_STOP = 3
    BLOCKED = 4


#: The wire / record code of each guidance mode.
MODE_CODES: dict[GuidanceMode, ReferenceMode] = {
    GuidanceMode[m.name]: m for m in ReferenceMode}


def mode_code(mode: GuidanceMode) -> ReferenceMode:
    """The :class:`ReferenceMode` of ``mode``."""
    return MODE_CODES[mode]
