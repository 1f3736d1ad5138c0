"""The UDP endpoint of one end of the link, built to stay alive under a flood (no ROS).

Two sockets share the bound port (``SO_REUSEPORT``, same user only):

- the *peer socket* is ``connect()``-ed to the configured peer, so the kernel queues there only
  datagrams from the peer's address: a flood from any other source cannot fill its queue or
  delay the peer's datagrams (authenticated traffic first). Each call of :meth:`receive`
  drains it, with a token bucket per source (:attr:`rate_per_s`, :attr:`burst`); datagrams
  over it are dropped unparsed and counted (``rate_limited``).
- the *intake socket* gets everything else. It is read at most :attr:`intake_budget`
  datagrams every :attr:`intake_period_s`: those are counted (``foreign``, per source in
  :attr:`sources`) and discarded without parsing, and what the kernel dropped because the
  intake queue was full is counted too (``foreign_kernel_drops``: from ``SO_RXQ_OVFL`` as
  datagrams are read, exactly from ``/proc/net/udp`` on :meth:`refresh_drops`). A flood
  therefore costs the receiver a bounded amount of work, whatever its rate.

The peer socket sends (its source port is the bound port, as the protocol requires).
Datagrams from the peer that reach the intake (before ``connect``) are passed on as usual.
"""
from __future__ import annotations

import contextlib
import os
import select
import socket
import struct
import time

__all__ = ['LinkSocket']

_SO_RXQ_OVFL = getattr(socket, 'SO_RXQ_OVFL', 40)  # Linux
_MAX_SOURCES = 1024
_RECV_BYTES = 4096


def _udp(bind: tuple[str, int], rcvbuf_bytes: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf_bytes)
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.SOL_SOCKET, _SO_RXQ_OVFL, 1)
        sock.bind(bind)
    except OSError:
        sock.close()
        raise
    sock.setblocking(False)
    return sock


class LinkSocket:
    """One end's UDP endpoint: ``bind`` locally, talk to ``peer`` (module docstring).

    Args:
        bind: local (IPv4, port); port 0 picks a free one (see :attr:`address`).
        peer: the other end's (IPv4, port).
        rate_per_s, burst: token bucket per source on the peer socket.
        intake_budget, intake_period_s: foreign datagrams read per intake drain, and the
            period of the drains.
        rcvbuf_bytes: requested receive buffer of each socket (the kernel may cap it).
    """

    def __init__(self, bind: tuple[str, int], peer: tuple[str, int], *,
                 rate_per_s: float = 20_000.0, burst: float = 2000.0, intake_budget: int = 256,
                 intake_period_s: float = 0.05, rcvbuf_bytes: int = 1 << 20) -> None:
        self.peer = peer
        self.rate_per_s, self.burst = float(rate_per_s), float(burst)
        self.intake_budget, self.intake_period_s = int(intake_budget), float(intake_period_s)
        self._intake = _udp(bind, rcvbuf_bytes)
        self.address: tuple[str, int] = self._intake.getsockname()[:2]
        try:
            self._sock = _udp(self.address, rcvbuf_bytes)
            self._sock.connect(peer)
        except OSError:
            self._intake.close()
            raise
        self.counters = {'foreign': 0, 'foreign_kernel_drops': 0, 'peer_kernel_drops': 0,
                         'rate_limited': 0}
        #: datagrams read from each foreign source (at most 1024 sources are listed)
        self.sources: dict[tuple[str, int], int] = {}
        self._buckets: dict[tuple[str, int], list[float]] = {}
        self._next_intake_s = 0.0

    def refresh_drops(self) -> None:
        """Bring the ``*_kernel_drops`` counters up to date from ``/proc/net/udp`` (Linux).

        ``SO_RXQ_OVFL`` reports the drops only with the next datagram queued; this reads the
        kernel's per-socket count at once (for diagnostics and exit statistics).
        """
        try:
            with open('/proc/net/udp', encoding='ascii') as f:
                rows = [line.split() for line in f.readlines()[1:]]
        except OSError:
            return
        drops = {row[9]: int(row[12]) for row in rows if len(row) > 12 and row[12].isdigit()}
        for sock, key in ((self._intake, 'foreign_kernel_drops'),
                          (self._sock, 'peer_kernel_drops')):
            try:
                inode = str(os.fstat(sock.fileno()).st_ino)
            except (OSError, ValueError):
                continue
            if inode in drops:
                self.counters[key] = max(self.counters[key], drops[inode])

    def fileno(self) -> int:
        """The peer socket's descriptor (for ``select``)."""
        return self._sock.fileno()

    def wait(self, timeout_s: float) -> None:
        """Block until the peer sent something, ``timeout_s`` passed, or the next intake
        drain is due."""
        due = self._next_intake_s - time.monotonic()
        timeout = max(0.0, min(timeout_s, due))
        try:
            select.select([self._sock], [], [], timeout)
        except (OSError, ValueError):  # closed meanwhile
            time.sleep(min(timeout, 0.01))

    def send(self, data: bytes) -> None:
        """Send one datagram to the peer (raises OSError, e.g. ECONNREFUSED)."""
        self._sock.send(data)

    def receive(self, now_s: float | None = None) -> list[tuple[bytes, tuple[str, int]]]:
        """The peer's pending datagrams (after the rate limit), then, when due, one bounded
        drain of the intake; returns (data, source) pairs for the caller to verify."""
        now = time.monotonic() if now_s is None else now_s
        out: list[tuple[bytes, tuple[str, int]]] = []
        for _ in range(int(self.burst) + 1):
            item = self._recv(self._sock, 'peer_kernel_drops')
            if item is None:
                break
            if self._allow(item[1], now):
                out.append(item)
            else:
                self.counters['rate_limited'] += 1
        if now >= self._next_intake_s:
            self._next_intake_s = now + self.intake_period_s
            for _ in range(self.intake_budget):
                item = self._recv(self._intake, 'foreign_kernel_drops')
                if item is None:
                    break
                if item[1] == self.peer:  # before connect(): the peer's own datagram
                    out.append(item)
                    continue
                self.counters['foreign'] += 1
                if item[1] in self.sources or len(self.sources) < _MAX_SOURCES:
                    self.sources[item[1]] = self.sources.get(item[1], 0) + 1
        return out

    def _recv(self, sock: socket.socket, drops_key: str) -> tuple[bytes, tuple[str, int]] | None:
        try:
            data, anc, _flags, source = sock.recvmsg(_RECV_BYTES, socket.CMSG_SPACE(4))
        except (BlockingIOError, InterruptedError):
            return None
        except ConnectionRefusedError:  # an ICMP error for an earlier send: not data
            try:
                data, anc, _flags, source = sock.recvmsg(_RECV_BYTES, socket.CMSG_SPACE(4))
            except OSError:
                return None
        except OSError:
            return None
        for level, kind, value in anc:
            if level == socket.SOL_SOCKET and kind == _SO_RXQ_OVFL and len(value) >= 4:
                self.counters[drops_key] = max(self.counters[drops_key],
                                               struct.unpack('=I', value[:4])[0])
        return data, source[:2]

    def _allow(self, source: tuple[str, int], now: float) -> bool:
        bucket = self._buckets.get(source)
        if bucket is None:
            if len(self._buckets) >= _MAX_SOURCES:
                self._buckets.clear()
            bucket = self._buckets[source] = [self.burst, now]
        tokens = min(self.burst, bucket[0] + (now - bucket[1]) * self.rate_per_s)
        bucket[1] = now
        if tokens < 1.0:
            bucket[0] = tokens
            return False
        bucket[0] = tokens - 1.0
        return True

    def close(self) -> None:
        """Close both sockets (a thread blocked in :meth:`wait` returns)."""
        for sock in (self._sock, self._intake):
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_RDWR)
            sock.close()
