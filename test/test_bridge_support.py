"""Helpers of the auv_bridge tests (no tests here): env, keys, ports, deadline processes.

Every process started here runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, the session's
ROS_DOMAIN_ID (conftest.py's; else 100 + pid % 100), the venv's python and a PYTHONPATH of the
source packages computed from the repo root (so the tests work before and after ``pip install``).
"""
from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from auv_bridge.protocol import free_udp_ports  # also re-exported for the tests
from typing import IO

ROOT = Path(__file__).resolve().parents[1]
PYTHON = str(ROOT / '.venv' / 'bin' / 'python') if (ROOT / '.venv').exists() else sys.executable
SOURCE_PACKAGES = ('auv_dynamics', 'auv_autopilot', 'auv_guidance', 'auv_sonar_sim',
                   'auv_bridge')
# conftest.py sets the session's domain before any test imports rclpy: use it, never change it
DOMAIN_ID = os.environ.get('ROS_DOMAIN_ID') or str(100 + os.getpid() % 100)


def ros_env() -> dict[str, str]:
    """Environment for ROS processes of this session (loopback discovery only)."""
    paths = [str(ROOT / p) for p in SOURCE_PACKAGES]
    old = os.environ.get('PYTHONPATH', '')
    env = dict(os.environ)
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=DOMAIN_ID,
               AMENT_PREFIX_PATH=os.environ.get('AMENT_PREFIX_PATH', str(ROOT / '.venv')),
               PYTHONPATH=os.pathsep.join(paths + ([old] if old else [])),
               PYTHONUNBUFFERED='1')
    return env


def set_ros_env_in_process() -> None:
    """Same discovery settings for rclpy in the test process (call before rclpy.init)."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_DOMAIN_ID', DOMAIN_ID)
    os.environ.setdefault('AMENT_PREFIX_PATH', str(ROOT / '.venv'))


def make_key(path: Path, key: bytes = b'0123456789abcdef0123456789abcdef') -> Path:
    """A key file with mode 0600."""
    path.write_bytes(key + b'\n')
    path.chmod(0o600)
    return path


class DeadlineProcess:
    """A child process killed at its deadline; ``stop()`` interrupts it and collects output."""

    def __init__(self, args: list[str], log_dir: Path, name: str, *,
                 deadline_s: float = 60.0) -> None:
        self.name = name
        self._out_path, self._err_path = log_dir / f'{name}.out', log_dir / f'{name}.err'
        # closed in stop(): the files outlive this method
        self._out: IO[bytes] = open(self._out_path, 'wb')  # noqa: SIM115
        self._err: IO[bytes] = open(self._err_path, 'wb')  # noqa: SIM115
        self.proc = subprocess.Popen(args, env=ros_env(), stdout=self._out, stderr=self._err,
                                     start_new_session=True, cwd=str(ROOT))
        self.killed_at_deadline = False
        self._timer = threading.Timer(deadline_s, self._kill)
        self._timer.daemon = True
        self._timer.start()

    def _kill(self) -> None:
        if self.proc.poll() is None:
            self.killed_at_deadline = True
            os.killpg(self.proc.pid, signal.SIGKILL)

    def stdout(self) -> str:
        return self._out_path.read_text()

    def stderr(self) -> str:
        return self._err_path.read_text()

    def wait_for_stdout(self, text: str, timeout_s: float = 20.0) -> str:
        """Wait until ``text`` appears on stdout (e.g. the emulator's READY line)."""
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            out = self.stdout()
            if text in out:
                return out
            if self.proc.poll() is not None:
                break
            time.sleep(0.02)
        raise AssertionError(f'{self.name}: {text!r} not seen; stderr:\n{self.stderr()}')

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 5.0) -> int:
        """Send ``sig``, wait, SIGKILL past ``timeout_s``; returns the exit code."""
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, sig)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5.0)
        self._timer.cancel()
        self._out.close()
        self._err.close()
        return self.proc.returncode


def emulator_args(key_file: Path, bind_port: int, peer_port: int, *extra: str) -> list[str]:
    return [PYTHON, '-m', 'auv_bridge.emulator', '--key-file', str(key_file),
            '--bind', f'127.0.0.1:{bind_port}', '--peer', f'127.0.0.1:{peer_port}', *extra]


def bridge_args(key_file: Path, bind_port: int, peer_port: int, *params: str) -> list[str]:
    args = [PYTHON, '-m', 'auv_bridge.bridge_node', '--ros-args',
            '--params-file', str(ROOT / 'auv_bridge' / 'config' / 'bridge.yaml'),
            '-p', f'key_file:={key_file}', '-p', f'link.bind:=127.0.0.1:{bind_port}',
            '-p', f'link.peer:=127.0.0.1:{peer_port}']
    for p in params:
        args += ['-p', p]
    return args


def realtime_bridge(tmp_path: Path, key: bytes, *params: str
                    ) -> tuple[socket.socket, tuple[str, int], DeadlineProcess]:
    """A real-time bridge process and the test's vehicle socket (non-blocking, bound to the
    bridge's peer port): (socket, the bridge's address, the process)."""
    key_file = make_key(tmp_path / 'key', key)
    vehicle_port, bridge_port = free_udp_ports(2)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('127.0.0.1', vehicle_port))
    sock.setblocking(False)
    bridge = DeadlineProcess(bridge_args(key_file, bridge_port, vehicle_port, 'lockstep:=false',
                                         *params), tmp_path, 'bridge_rt', deadline_s=60)
    return sock, ('127.0.0.1', bridge_port), bridge
