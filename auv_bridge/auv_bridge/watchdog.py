"""Command watchdog (pure: no clock of its own, the caller passes monotonic time in seconds).

Used by the vehicle emulator and the vehicle bridge (the plant node checks the age of its last
command itself, at each integration tick): when no fresh command was fed for longer than
``timeout_s`` the caller must apply its safe command (rudders 0, rpm to a safe value). A caller
that checks every ``period_s`` reacts to a command loss within ``timeout_s + period_s`` of the
last command.
"""
from __future__ import annotations

import math

from auv_bridge.errors import ConfigError

__all__ = ['CommandWatchdog']


class CommandWatchdog:
    """Trips when ``expired(t)`` sees more than ``timeout_s`` since the last ``feed``.

    Before the first ``feed`` the watchdog is expired (no command yet: stay safe) but that
    does not count as a trip. ``trips`` counts the transitions fresh -> expired;
    ``last_reaction_s`` is the age of the last command at the moment a trip was observed.
    """

    def __init__(self, timeout_s: float) -> None:
        if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s)
                and timeout_s > 0.0):
            raise ConfigError(f'CommandWatchdog.timeout_s must be finite and > 0, got '
                              f'{timeout_s!r}')
        self.timeout_s = float(timeout_s)
        self.trips = 0
        self.last_reaction_s: float | None = None
        self._last_feed_s: float | None = None
        self._tripped = True

    @property
    def last_feed_s(self) -> float | None:
        """Time of the last fresh command, or None before the first one."""
        return self._last_feed_s

    @property
    def tripped(self) -> bool:
        """State seen by the last :meth:`expired` call (True before the first feed)."""
        return self._tripped

    def feed(self, t_s: float) -> None:
        """A fresh command arrived at ``t_s`` (time never moves back: the max is kept)."""
        if self._last_feed_s is None or t_s > self._last_feed_s:
            self._last_feed_s = float(t_s)
        self._tripped = False

    def age_s(self, t_s: float) -> float:
        """Seconds since the last fresh command (inf before the first one)."""
        return math.inf if self._last_feed_s is None else t_s - self._last_feed_s

    def expired(self, t_s: float) -> bool:
        """Whether the command is stale at ``t_s``; counts a trip on the fresh -> stale edge."""
        if self._last_feed_s is None:
            return True
        stale = t_s - self._last_feed_s > self.timeout_s
        if stale and not self._tripped:
            self.trips += 1
            self.last_reaction_s = t_s - self._last_feed_s
        self._tripped = stale
        return stale
