"""Exceptions of auv_sonar_sim."""
from __future__ import annotations

__all__ = ['SonarSimError', 'MinefieldError']


class SonarSimError(ValueError):
    """Invalid sonar / localization parameter or input (names the field and allowed range)."""


class MinefieldError(SonarSimError):
    """Malformed minefield definition (names the offending field)."""
