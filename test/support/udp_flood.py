"""A bounded loopback UDP flood: garbage datagrams to the given ports, as fast as one process
can send, for a fixed time; prints how many it sent. Used by test_bridge_flood.py.

``python udp_flood.py SECONDS SOURCES PORT [PORT ...]`` (loopback only, stops by itself).
"""
from __future__ import annotations

import json
import os
import socket
import sys
import time


def flood(ports: list[int], seconds: float, sources: int = 1) -> int:
    """Send for ``seconds`` (capped at 30 s) from ``sources`` sockets to 127.0.0.1:ports."""
    seconds = min(float(seconds), 30.0)
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(max(1, sources))]
    for s in socks:
        s.bind(('127.0.0.1', 0))
        s.setblocking(False)
    payloads = [b'AUV1 STATE 1 2 0.5 0 0 0 0 0 ' + b'0' * 64 + b'\n', os.urandom(200),
                b'AUV1 CMD 9 9 1 2 3 ' + b'f' * 64 + b'\n']
    targets = [('127.0.0.1', p) for p in ports]
    sent = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for _ in range(200):  # check the clock every 200 datagrams per source and port
            for s in socks:
                for t in targets:
                    try:
                        s.sendto(payloads[sent % 3], t)
                        sent += 1
                    except (BlockingIOError, ConnectionRefusedError, OSError):
                        pass
    for s in socks:
        s.close()
    return sent


if __name__ == '__main__':
    secs, n_src, *port_args = sys.argv[1:]
    t0 = time.monotonic()
    n = flood([int(p) for p in port_args], float(secs), int(n_src))
    dt = time.monotonic() - t0
    print(json.dumps({'sent': n, 'seconds': dt, 'rate_per_s': n / dt}), flush=True)
