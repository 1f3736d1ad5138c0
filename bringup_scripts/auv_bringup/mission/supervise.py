"""Supervision of the mission's child processes (docs/reliability.md, "Supervision").

- :func:`child_preexec`: each child asks the kernel for a signal when its parent dies
  (``prctl(PR_SET_PDEATHSIG)``), so even a SIGKILL of ``auv-mission`` leaves nothing running:
  the nodes get SIGKILL, the recorder SIGTERM (it closes its bag).
- :class:`StopSignals`: SIGTERM, SIGINT and SIGHUP are recorded by the handler, which never
  raises (an exception raised inside rclpy's C++ callbacks comes out as a RuntimeError);
  the runner's loops call :meth:`StopSignals.check`, which raises :class:`Stopped` once. A
  repeated signal (a double Ctrl-C) is only counted, and :meth:`StopSignals.shield` keeps the
  shutdown of the children from being interrupted at all.
- How a run ended: :data:`END_REASONS`, :func:`failed`, :func:`stopped`, :func:`end_status`
  (the ``run_status``, ``end_reason``, ``end_detail`` keys of metrics.json).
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

from auv_bringup.errors import MissionError

__all__ = ['END_REASONS', 'STOP_SIGNALS', 'StopSignals', 'Stopped', 'child_preexec',
           'end_status', 'failed', 'stopped']

#: ``end_reason`` in metrics.json: the first two complete a run (``run_status: complete``),
#: every other one cuts it short (``run_status: cut_short``, non-zero exit).
END_REASONS = ('duration', 'finished', 'stalled', 'node_exited', 'plant_step_failed',
               'signal', 'startup_failed', 'foreign_graph', 'error')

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
        self._raised = False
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

    def check(self) -> None:
        """Raise :class:`Stopped` for the first stop signal, once (not while shielded)."""
        if self.received and not self._raised and not self._shielded:
            self._raised = True
            raise Stopped(self.received[0])

    @contextmanager
    def shield(self) -> Iterator[None]:
        """Within this block, stop signals are recorded and never raise."""
        self._shielded = True
        try:
            yield
        finally:
            self._shielded = False


def failed(reason: str, text: str) -> MissionError:
    """A MissionError that cut the run short for ``reason`` (one of :data:`END_REASONS`)."""
    err = MissionError(text)
    err.end_reason = reason  # type: ignore[attr-defined]
    return err


def stopped(signum: int) -> MissionError:
    """The MissionError of a run stopped by ``signum`` (exit code 128 + signum)."""
    name = signal.Signals(signum).name
    err = failed('signal', f'interrupted ({name})'
                 + (' (Ctrl-C)' if signum == signal.SIGINT else ''))
    err.interrupted = True  # type: ignore[attr-defined]
    err.exit_code = 128 + signum  # type: ignore[attr-defined]
    return err


def end_status(failure: MissionError | None, end_reason: str) -> dict[str, Any]:
    """``run_status``, ``end_reason`` and ``end_detail`` for metrics.json.

    Args:
        failure: what cut the run short, or None.
        end_reason: the runner's own end condition reached ('' if none).
    """
    if failure is None:
        return {'run_status': 'complete', 'end_reason': end_reason or 'duration',
                'end_detail': ''}
    reason = getattr(failure, 'end_reason', None) or end_reason or 'error'
    return {'run_status': 'cut_short', 'end_reason': reason, 'end_detail': str(failure)}
