"""Supervision of the mission's child processes (docs/reliability.md, "Supervision").

- :func:`child_preexec`: each child asks the kernel for a signal when its parent dies
  (``prctl(PR_SET_PDEATHSIG)``), so even a SIGKILL of ``auv-mission`` leaves nothing running:
  the nodes get SIGKILL, the recorder SIGTERM (it closes its bag).
- :class:`StopSignals`: SIGTERM, SIGINT and SIGHUP raise :class:`Stopped` once in the main
  thread; a repeated signal (a double Ctrl-C) is only counted, and :meth:`StopSignals.shield`
  keeps the shutdown of the children from being interrupted at all.
"""
from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

__all__ = ['STOP_SIGNALS', 'StopSignals', 'Stopped', 'child_preexec']

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
_PR_SET_PDEATHSIG = 1
_LIBC: Any = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith('linux') else None


class Stopped(BaseException):
    """A stop signal arrived; ``signum`` is it (exit code 128 + signum)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f'stopped by {signal.Signals(signum).name}')
        self.signum = signum


def child_preexec(death_signal: int) -> Callable[[], None] | None:
    """A ``preexec_fn`` that gives the child ``death_signal`` when this process dies.

    None where ``prctl`` does not exist (not Linux). If the parent is already gone when the
    child runs it, the child exits at once.
    """
    if _LIBC is None:
        return None
    parent = os.getpid()
    prctl = _LIBC.prctl

    def preexec() -> None:
        prctl(_PR_SET_PDEATHSIG, int(death_signal), 0, 0, 0)
        if os.getppid() != parent:  # died between fork and prctl
            os._exit(1)
    return preexec


class StopSignals:
    """Turn the stop signals into one :class:`Stopped`; restore the handlers on exit.

    Installed only in the main thread (elsewhere Python does not allow it, and it is a no-op).
    """

    def __init__(self) -> None:
        self.received: list[int] = []
        self._shielded = False
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for sig in STOP_SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    @property
    def first(self) -> int | None:
        """The first stop signal received, or None."""
        return self.received[0] if self.received else None

    def _handler(self, signum: int, _frame: FrameType | None) -> None:
        self.received.append(signum)
        if len(self.received) == 1 and not self._shielded:
            raise Stopped(signum)

    @contextmanager
    def shield(self) -> Iterator[None]:
        """Within this block, stop signals are recorded and never raise."""
        self._shielded = True
        try:
            yield
        finally:
            self._shielded = False
