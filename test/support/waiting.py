"""Waiting with a timeout: poll a predicate, or spin an rclpy executor until a condition."""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


def wait_until(predicate: Callable[[], object], timeout_s: float,
               period_s: float = 0.02) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` passes; returns its last value."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(period_s)
    return bool(predicate())


def spin_until(executor: Any, done: Callable[[], object], timeout_s: float, *,
               period_s: float = 0.05, also: Callable[[], None] | None = None) -> bool:
    """Spin ``executor`` (``spin_once(timeout_sec=period_s)``) until ``done()`` or the
    timeout; ``also()`` runs after each spin (e.g. a simulated vehicle answering). Returns
    whether ``done()`` became true."""
    end = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() >= end:
            return False
        executor.spin_once(timeout_sec=period_s)
        if also is not None:
            also()
    return True
