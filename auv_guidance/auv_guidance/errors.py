"""Exceptions of auv_guidance."""
from __future__ import annotations

__all__ = ['GuidanceError']


class GuidanceError(ValueError):
    """Invalid guidance parameter, track or input (names the field and the allowed range)."""
