"""Link security: shared key file, HMAC-SHA256 sealing, replay / order / staleness checks.

Model (details in docs/bridge.md): both ends hold the same secret key, read from a file (never
from the command line, a parameter value or a bag). Each datagram carries
``HMAC-SHA256(key, signed part)`` (:func:`auv_bridge.protocol.signed_part`) and a sequence
number that the sender increases by one per datagram. A :class:`Receiver` accepts a datagram
only if it comes from the configured peer, parses strictly, authenticates
(``hmac.compare_digest``), has the expected kind, a sequence number above the last accepted one
and a stamp not older than the last accepted one; it counts every rejection by reason.
Nothing is encrypted: the link is authenticated, not confidential.
"""
from __future__ import annotations

import argparse
import hashlib
import hmac
import os
import secrets
import stat
import time
import warnings
from collections import deque
from dataclasses import replace
from enum import Enum
from pathlib import Path

from auv_bridge.errors import ConfigError, KeyFileError, ProtocolError, SecurityError
from auv_bridge.protocol import (INT_MAX, WIRE_LIMITS, Message, MessageKind, WireLimits,
                                 encode_body, format_datagram, parse_datagram, signed_part)

__all__ = ['MIN_KEY_BYTES', 'KeyFileWarning', 'load_key', 'write_key_file', 'mac_hex',
           'RejectReason', 'Sender', 'Receiver', 'keygen_main']

MIN_KEY_BYTES = 16
MAX_KEY_FILE_BYTES = 4096
_MAX_COUNTED_GAP = 10_000


class KeyFileWarning(UserWarning):
    """The key file is readable or writable by its group (allowed, but say so)."""


def load_key(path: str | os.PathLike[str], *, allow_world_readable: bool = False) -> bytes:
    """Read the shared key: the file's bytes without trailing CR/LF.

    Raises:
        KeyFileError: missing or not a regular file, larger than 4096 bytes, accessible by
            others (mode o+r or o+w) unless ``allow_world_readable``, empty, or shorter than
            :data:`MIN_KEY_BYTES` (16) bytes.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise KeyFileError(f'key file {str(p)!r}: {exc.strerror}') from exc
    if not stat.S_ISREG(st.st_mode):
        raise KeyFileError(f'key file {str(p)!r} is not a regular file')
    if st.st_size > MAX_KEY_FILE_BYTES:
        raise KeyFileError(f'key file {str(p)!r} has {st.st_size} bytes, at most '
                           f'{MAX_KEY_FILE_BYTES} allowed')
    mode = stat.S_IMODE(st.st_mode)
    if mode & (stat.S_IROTH | stat.S_IWOTH):
        text = f'key file {str(p)!r} has mode {mode:04o}: others may read or write it'
        if not allow_world_readable:
            raise KeyFileError(text + f' (run: chmod 600 {str(p)!r})')
        warnings.warn(text, KeyFileWarning, stacklevel=2)
    elif mode & (stat.S_IRGRP | stat.S_IWGRP):
        warnings.warn(f'key file {str(p)!r} has mode {mode:04o}: its group may read it '
                      '(chmod 600 recommended)', KeyFileWarning, stacklevel=2)
    try:
        key = p.read_bytes().rstrip(b'\r\n')
    except OSError as exc:
        raise KeyFileError(f'key file {str(p)!r}: {exc.strerror}') from exc
    if not key:
        raise KeyFileError(f'key file {str(p)!r} is empty')
    if len(key) < MIN_KEY_BYTES:
        raise KeyFileError(f'key in {str(p)!r} has {len(key)} bytes, at least '
                           f'{MIN_KEY_BYTES} required (use bridge_keygen)')
    return key


def write_key_file(path: str | os.PathLike[str], *, nbytes: int = 32) -> Path:
    """Create ``path`` (mode 0600, must not exist) holding ``nbytes`` random bytes as hex."""
    if not 16 <= nbytes <= 1024:
        raise ConfigError(f'nbytes must be in 16..1024, got {nbytes!r}')
    p = Path(path)
    fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, 'w', encoding='ascii') as f:
        f.write(secrets.token_hex(nbytes) + '\n')
    return p


def mac_hex(key: bytes, body: bytes) -> str:
    """HMAC-SHA256 of ``body`` under ``key``, lowercase hex."""
    return hmac.new(key, body, hashlib.sha256).hexdigest()


class RejectReason(Enum):
    """Why a :class:`Receiver` dropped a datagram (the counter names)."""

    MALFORMED = 'malformed'
    WRONG_SOURCE = 'wrong_source'
    UNAUTHENTICATED = 'unauthenticated'
    WRONG_KIND = 'wrong_kind'
    REPLAYED = 'replayed'
    OUT_OF_ORDER = 'out_of_order'
    STALE = 'stale'


def _check_key(key: bytes) -> bytes:
    if not isinstance(key, bytes) or len(key) < MIN_KEY_BYTES:
        raise KeyFileError(f'key must be bytes of length >= {MIN_KEY_BYTES}')
    return key


class Sender:
    """Seals outgoing messages: assigns the next sequence number and appends the HMAC.

    ``seq0`` defaults to the wall clock in ns, so that a restarted sender continues above
    the numbers a still-running receiver has accepted (it is not taken for a replayer).
    """

    def __init__(self, key: bytes, *, seq0: int | None = None,
                 limits: WireLimits = WIRE_LIMITS) -> None:
        self._key = _check_key(key)
        seq = time.time_ns() if seq0 is None else seq0
        if not 0 <= seq <= INT_MAX:
            raise ConfigError(f'Sender.seq0 must be in [0, 2^63-1], got {seq0!r}')
        self._next = seq
        self._limits = limits
        self.sent = 0

    @property
    def next_seq(self) -> int:
        """Sequence number of the next sealed datagram."""
        return self._next

    def seal(self, msg: Message) -> bytes:
        """Datagram for ``msg`` with the next sequence number (``msg.seq`` is ignored).

        Raises:
            ProtocolError: a value is non-finite or out of the wire limits (nothing is sent
                and the sequence number is not consumed).
        """
        msg = replace(msg, seq=self._next)
        body = encode_body(msg, self._limits)
        data = format_datagram(body, mac_hex(self._key, body))
        self._next += 1
        self.sent += 1
        return data


class Receiver:
    """Accepts authenticated, fresh datagrams of one kind from one peer; counts the rest.

    Args:
        key: the shared key.
        expect: the only kind accepted (a bridge expects STATE, a vehicle CMD).
        peer: source address (host, port) datagrams must come from; None accepts any.
        max_backstep_ns: a stamp older than the last accepted one by more than this is
            stale; None disables the check. 0 (default): stamps must not go back.
        window: how many recently accepted sequence numbers are remembered to tell a replay
            from an out-of-order datagram (older ones count as replays).
        limits: wire limits passed to :func:`parse_datagram`.
    """

    def __init__(self, key: bytes, *, expect: MessageKind, peer: tuple[str, int] | None = None,
                 max_backstep_ns: int | None = 0, window: int = 64,
                 limits: WireLimits = WIRE_LIMITS) -> None:
        self._key = _check_key(key)
        if max_backstep_ns is not None and max_backstep_ns < 0:
            raise ConfigError(f'max_backstep_ns must be >= 0 or None, got {max_backstep_ns!r}')
        if window < 1:
            raise ConfigError(f'window must be >= 1, got {window!r}')
        self.expect = expect
        self.peer = peer
        self.max_backstep_ns = max_backstep_ns
        self._limits = limits
        self._recent: deque[int] = deque(maxlen=window)
        self.last_seq: int | None = None
        self.last_t_ns: int | None = None
        self.counters: dict[str, int] = {'accepted': 0, 'missing': 0, 'resyncs': 0}
        self.counters.update({r.value: 0 for r in RejectReason})

    def count(self, reason: RejectReason, n: int = 1) -> None:
        """Count ``n`` datagrams dropped before they reached :meth:`accept` (e.g. the foreign
        datagrams a :class:`~auv_bridge.link.LinkSocket` discarded unparsed)."""
        self.counters[reason.value] += max(0, int(n))

    @property
    def rejected(self) -> int:
        """Total datagrams dropped for any reason."""
        return sum(self.counters[r.value] for r in RejectReason)

    def _reject(self, reason: RejectReason, detail: str) -> SecurityError:
        self.counters[reason.value] += 1
        return SecurityError(reason.value, detail)

    def accept(self, data: bytes, source: tuple[str, int] | None = None) -> Message:
        """The message of ``data`` if it passes every check (then the receiver advances).

        Raises:
            ProtocolError: malformed (counted as ``malformed``).
            SecurityError: refused; ``reason`` is a :class:`RejectReason` value.
        """
        if self.peer is not None and source != self.peer:
            raise self._reject(RejectReason.WRONG_SOURCE, f'datagram from {source!r}, '
                               f'expected {self.peer!r}')
        try:
            msg = parse_datagram(data, self._limits)
        except ProtocolError:
            self.counters[RejectReason.MALFORMED.value] += 1
            raise
        expected = mac_hex(self._key, signed_part(bytes(data)))
        if not hmac.compare_digest(expected, msg.mac_hex):
            raise self._reject(RejectReason.UNAUTHENTICATED, 'HMAC does not match')
        if msg.kind is not self.expect:
            raise self._reject(RejectReason.WRONG_KIND, f'{msg.kind.value} received, '
                               f'{self.expect.value} expected')
        if self.last_seq is not None and msg.seq <= self.last_seq:
            if msg.seq in self._recent or msg.seq < self.last_seq - len(self._recent):
                raise self._reject(RejectReason.REPLAYED, f'seq {msg.seq} already accepted '
                                   f'(last {self.last_seq})')
            raise self._reject(RejectReason.OUT_OF_ORDER, f'seq {msg.seq} after '
                               f'{self.last_seq}')
        if (self.max_backstep_ns is not None and self.last_t_ns is not None
                and msg.t_ns < self.last_t_ns - self.max_backstep_ns):
            raise self._reject(RejectReason.STALE, f't_ns {msg.t_ns} older than last '
                               f'accepted {self.last_t_ns}')
        if self.last_seq is not None:
            gap = msg.seq - self.last_seq - 1
            if gap > _MAX_COUNTED_GAP:
                self.counters['resyncs'] += 1
            else:
                self.counters['missing'] += gap
        self.last_seq = msg.seq
        self.last_t_ns = msg.t_ns if self.last_t_ns is None else max(self.last_t_ns, msg.t_ns)
        self._recent.append(msg.seq)
        self.counters['accepted'] += 1
        return msg


def keygen_main(argv: list[str] | None = None) -> int:
    """``bridge_keygen PATH``: write a new random key file with mode 0600."""
    parser = argparse.ArgumentParser(prog='bridge_keygen', description=keygen_main.__doc__)
    parser.add_argument('path', help='key file to create (must not exist)')
    parser.add_argument('--bytes', type=int, default=32, help='random bytes (default 32)')
    args = parser.parse_args(argv)
    try:
        write_key_file(args.path, nbytes=args.bytes)
    except (OSError, ConfigError) as exc:
        parser.exit(2, f'bridge_keygen: {exc}\n')
    return 0


if __name__ == '__main__':
    raise SystemExit(keygen_main())
