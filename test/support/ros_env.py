"""The one ROS environment of a test session: loopback-only DDS, one ROS_DOMAIN_ID.

``test/conftest.py`` applies :func:`ros_environment` to the test process before any test
imports rclpy; node processes get the same mapping (fixture ``ros_env``, or
:func:`ros_environment` directly). Every process runs the installed packages of the venv
(``make setup`` installs them), so in-process and out-of-process code are the same.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

VENV = Path(sys.prefix)
PYTHON = sys.executable


def session_domain_id() -> int:
    """The ROS_DOMAIN_ID of this test session (1..200; FastDDS domains map to UDP ports)."""
    return 1 + os.getpid() % 200


def ros_environment() -> dict[str, str]:
    """Environment for node processes: loopback discovery, this session's domain, the venv."""
    env = dict(os.environ)
    env.update({
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_DOMAIN_ID': str(session_domain_id()),
        'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
        'AMENT_PREFIX_PATH': str(VENV),
        'PATH': f'{VENV / "bin"}{os.pathsep}{env.get("PATH", "")}',
        'PYTHONUNBUFFERED': '1',
    })
    env.pop('ROS_STATIC_PEERS', None)
    return env


#: The bag tests' DDS settings (loopback, UDP transport; test_bags_record.py says why).
UDP_ENV = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}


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
