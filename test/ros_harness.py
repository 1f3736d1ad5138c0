"""Test harness for node processes: loopback-only DDS, per-session domain, deadlines.

Every process a test starts gets a deadline and is killed past it (FastDDS sometimes hangs
in rmw_destroy_node, DESIGN.md). Shared-memory files left by killed processes are removed.
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
VENV = Path(sys.prefix)
SOURCE_DIRS = ['auv_dynamics', 'auv_autopilot', 'auv_guidance', 'auv_sonar_sim', 'auv_bridge',
               'bringup_scripts']


def session_domain_id() -> int:
    """A ROS_DOMAIN_ID for this test session (1..200; FastDDS domains map to UDP ports)."""
    return 1 + os.getpid() % 200


def ros_environment(domain_id: int) -> dict[str, str]:
    """Environment for node processes: loopback discovery, this session's domain."""
    env = dict(os.environ)
    env.update({
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_DOMAIN_ID': str(domain_id),
        'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
        'AMENT_PREFIX_PATH': str(VENV),
        'PATH': f'{VENV / "bin"}{os.pathsep}{env.get("PATH", "")}',
        'PYTHONUNBUFFERED': '1',
    })
    env.pop('ROS_STATIC_PEERS', None)
    return env


def clean_shared_memory() -> None:
    """Remove FastDDS shared-memory files whose owner process is gone.

    ``fastdds shm clean`` checks FastDDS' own locks, so the live files of any other graph
    running on the machine (another test session, a mission) are left alone; unlinking files
    by name broke such graphs (their readers silently stopped receiving).
    """
    tool = VENV / 'bin' / 'fastdds'
    if tool.exists():
        subprocess.run([str(tool), 'shm', 'clean'], capture_output=True, timeout=60,
                       check=False)


@dataclass
class ManagedProcess:
    """A child process with a name and a wall-clock deadline."""

    name: str
    popen: subprocess.Popen[bytes]
    deadline: float
    log_path: Path

    def output(self) -> str:
        """Everything the process wrote to stdout/stderr so far."""
        return self.log_path.read_text(errors='replace') if self.log_path.exists() else ''


@dataclass
class ProcessGroup:
    """Starts processes, stops them politely, kills them past their deadline."""

    env: dict[str, str]
    log_dir: Path
    procs: list[ManagedProcess] = field(default_factory=list)

    def start(self, name: str, argv: list[str], *, deadline_s: float = 60.0,
              env: dict[str, str] | None = None) -> ManagedProcess:
        """Start ``argv`` with the harness environment; output goes to a log file."""
        log_path = self.log_dir / f'{name}.log'
        log = open(log_path, 'wb')  # noqa: SIM115 - closed with the process
        popen = subprocess.Popen(argv, env=env or self.env, stdout=log, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, start_new_session=True)
        proc = ManagedProcess(name, popen, time.monotonic() + deadline_s, log_path)
        self.procs.append(proc)
        return proc

    def wait(self, proc: ManagedProcess) -> int:
        """Wait for ``proc`` until its deadline; kill it past the deadline (returns -9)."""
        try:
            return proc.popen.wait(timeout=max(0.0, proc.deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            self.kill(proc)
            return -9

    def kill(self, proc: ManagedProcess) -> None:
        """Kill the process group of ``proc``."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.popen.pid, signal.SIGKILL)
        proc.popen.wait(timeout=10)

    def stop_all(self, grace_s: float = 5.0) -> None:
        """SIGINT everything still running, then SIGKILL what is left after ``grace_s``."""
        for proc in self.procs:
            if proc.popen.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.popen.pid, signal.SIGINT)
        end = time.monotonic() + grace_s
        for proc in self.procs:
            try:
                proc.popen.wait(timeout=max(0.0, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                self.kill(proc)


def wait_until(predicate, timeout_s: float, period_s: float = 0.02) -> bool:  # type: ignore[no-untyped-def]
    """Poll ``predicate`` until it is true or ``timeout_s`` passes."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(period_s)
    return bool(predicate())
