"""Exceptions of auv_bridge (each a ValueError, so callers may catch bad input generically)."""
from __future__ import annotations

__all__ = ['BridgeError', 'ProtocolError', 'WireRangeError', 'SecurityError', 'KeyFileError',
           'ConfigError']


class BridgeError(ValueError):
    """Base class of every error raised by auv_bridge."""


class ProtocolError(BridgeError):
    """A datagram is malformed: length, encoding, grammar, field count, non-finite or range."""


class WireRangeError(ProtocolError):
    """A value is finite but outside its wire range: ``field``, ``value`` and the allowed
    range ``[-bound, bound]`` are attributes, so a sender can report which one."""

    def __init__(self, field: str, value: float, bound: float) -> None:
        super().__init__(f'{field} must be in [-{bound!r}, {bound!r}], got {value!r}')
        self.field = field
        self.value = value
        self.bound = bound


class SecurityError(BridgeError):
    """A well-formed datagram was refused: bad HMAC, replay, out of order, stale, wrong kind.

    ``reason`` is the :class:`auv_bridge.security.RejectReason` value (a string).
    """

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f'{reason}: {detail}')
        self.reason = reason


class KeyFileError(BridgeError):
    """The shared-key file is missing, unreadable, too permissive, empty or too short."""


class ConfigError(BridgeError):
    """An option of the emulator, the bridge or the watchdog is out of its range."""
