"""Child processes with deadlines: every process a test starts is killed past its deadline.

FastDDS sometimes hangs in rmw_destroy_node (docs/DESIGN.md), so no test may wait on a node
process without a bound. :class:`DeadlineProcess` is one child (stdout and stderr in log
files, SIGKILL of its process group at the deadline); :class:`ProcessGroup` starts several
(fixture ``procs``) and stops them all after the test.
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from test.support.paths import REPO
from test.support.ros_env import VENV, ros_environment
from test.support.waiting import wait_until

__all__ = ['VENV', 'DeadlineProcess', 'ProcessGroup', 'wait_until']


class DeadlineProcess:
    """A child process (own session, cwd the repository) killed at its deadline.

    Args:
        argv: the command.
        log_dir: where ``<name>.out`` and ``<name>.err`` are written.
        name: the name in logs and messages.
        deadline_s: wall-clock seconds after which the process group gets SIGKILL.
        env: the environment (default: :func:`ros_environment`).
    """

    def __init__(self, argv: list[str], log_dir: Path, name: str, *, deadline_s: float = 60.0,
                 env: dict[str, str] | None = None) -> None:
        self.name = name
        self._out_path, self._err_path = log_dir / f'{name}.out', log_dir / f'{name}.err'
        # closed in close(): the files outlive this method
        self._out: IO[bytes] = open(self._out_path, 'wb')  # noqa: SIM115
        self._err: IO[bytes] = open(self._err_path, 'wb')  # noqa: SIM115
        self.popen = subprocess.Popen(argv, env=env or ros_environment(), stdout=self._out,
                                      stderr=self._err, stdin=subprocess.DEVNULL,
                                      start_new_session=True, cwd=str(REPO))
        self.deadline = time.monotonic() + deadline_s
        self.killed_at_deadline = False
        self._timer = threading.Timer(deadline_s, self._at_deadline)
        self._timer.daemon = True
        self._timer.start()

    def _at_deadline(self) -> None:
        if self.popen.poll() is None:
            self.killed_at_deadline = True
            self.kill()

    def stdout(self) -> str:
        """Everything the process wrote to stdout so far."""
        return self._out_path.read_text(errors='replace')

    def stderr(self) -> str:
        """Everything the process wrote to stderr so far."""
        return self._err_path.read_text(errors='replace')

    def output(self) -> str:
        """stdout, then stderr."""
        return self.stdout() + self.stderr()

    def wait_for_stdout(self, text: str, timeout_s: float = 20.0) -> str:
        """Wait until ``text`` appears on stdout (e.g. the emulator's READY line)."""
        if wait_until(lambda: text in self.stdout() or self.popen.poll() is not None,
                      timeout_s) and text in self.stdout():
            return self.stdout()
        raise AssertionError(f'{self.name}: {text!r} not seen; stderr:\n{self.stderr()}')

    def interrupt(self, sig: int = signal.SIGINT) -> None:
        """Send ``sig`` to the process group if it still runs."""
        if self.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.popen.pid, sig)

    def kill(self) -> None:
        """SIGKILL the process group."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.popen.pid, signal.SIGKILL)

    def wait(self, timeout_s: float | None = None) -> int:
        """Wait until the exit (at most until the deadline, or ``timeout_s``); a process
        still running then is killed (returns -9)."""
        left = self.deadline - time.monotonic() if timeout_s is None else timeout_s
        try:
            return self.popen.wait(timeout=max(0.0, left))
        except subprocess.TimeoutExpired:
            self.kill()
            self.popen.wait(timeout=10)
            return -9

    def close(self) -> None:
        """Cancel the deadline and close the log files (the process must have ended)."""
        self._timer.cancel()
        self._out.close()
        self._err.close()

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 5.0) -> int:
        """Send ``sig``, wait, SIGKILL past ``timeout_s``; returns the exit code."""
        self.interrupt(sig)
        self.wait(timeout_s)
        self.close()
        return self.popen.returncode


@dataclass
class ProcessGroup:
    """Starts processes with deadlines and stops them together (fixture ``procs``)."""

    env: dict[str, str]
    log_dir: Path
    procs: list[DeadlineProcess] = field(default_factory=list)

    def start(self, name: str, argv: list[str], *, deadline_s: float = 60.0,
              env: dict[str, str] | None = None) -> DeadlineProcess:
        """Start ``argv`` with the group's environment (or ``env``)."""
        proc = DeadlineProcess(argv, self.log_dir, name, deadline_s=deadline_s,
                               env=env or self.env)
        self.procs.append(proc)
        return proc

    def stop_all(self, grace_s: float = 5.0) -> None:
        """SIGINT everything still running, then SIGKILL what is left after ``grace_s``."""
        for proc in self.procs:
            proc.interrupt()
        end = time.monotonic() + grace_s
        for proc in self.procs:
            proc.wait(max(0.0, end - time.monotonic()))
            proc.close()
