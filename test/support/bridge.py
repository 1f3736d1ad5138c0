"""Helpers of the auv_bridge tests (no tests here): keys, ports, emulator and bridge commands.

Processes run through :class:`~test.support.processes.DeadlineProcess` with the session's ROS
environment (:mod:`test.support.ros_env`).
"""
from __future__ import annotations

import socket
from pathlib import Path

from auv_bridge.protocol import free_udp_ports  # also re-exported for the tests
from test.support.paths import REPO
from test.support.processes import DeadlineProcess
from test.support.ros_env import PYTHON

__all__ = ['PYTHON', 'DeadlineProcess', 'bridge_args', 'emulator_args', 'free_udp_ports',
           'make_key', 'realtime_bridge']


def make_key(path: Path, key: bytes = b'0123456789abcdef0123456789abcdef') -> Path:
    """A key file with mode 0600."""
    path.write_bytes(key + b'\n')
    path.chmod(0o600)
    return path


def emulator_args(key_file: Path, bind_port: int, peer_port: int, *extra: str) -> list[str]:
    return [PYTHON, '-m', 'auv_bridge.emulator', '--key-file', str(key_file),
            '--bind', f'127.0.0.1:{bind_port}', '--peer', f'127.0.0.1:{peer_port}', *extra]


def bridge_args(key_file: Path, bind_port: int, peer_port: int, *params: str) -> list[str]:
    args = [PYTHON, '-m', 'auv_bridge.bridge_node', '--ros-args',
            '--params-file', str(REPO / 'auv_bridge' / 'config' / 'bridge.yaml'),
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
