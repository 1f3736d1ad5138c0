"""Session setup shared by all tests: loopback-only DDS and a per-session ROS_DOMAIN_ID.

The environment is set here, before any test imports rclpy, so in-process nodes and the node
processes started through the `procs` fixture both stay on this machine.
"""
from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ros_harness import (
    ProcessGroup, clean_shared_memory, ros_environment, session_domain_id)

DOMAIN_ID = session_domain_id()
os.environ.update(ros_environment(DOMAIN_ID))


@pytest.fixture(scope='session')
def ros_env() -> dict[str, str]:
    """Environment for node processes (LOCALHOST discovery, this session's domain)."""
    return ros_environment(DOMAIN_ID)


@pytest.fixture
def procs(ros_env: dict[str, str], tmp_path: Path) -> Iterator[ProcessGroup]:
    """Start node processes with deadlines; all are stopped (or killed) after the test."""
    group = ProcessGroup(env=ros_env, log_dir=tmp_path)
    yield group
    group.stop_all()


@pytest.fixture(scope='session')
def rclpy_context() -> Iterator[None]:
    """rclpy initialised once for in-process test nodes."""
    import rclpy
    rclpy.init()
    yield
    rclpy.try_shutdown()


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Remove shared-memory files left behind by killed node processes (only dead ones)."""
    clean_shared_memory()


def pytest_terminal_summary(terminalreporter, exitstatus: int, config) -> None:  # type: ignore[no-untyped-def]
    """Print how many fuzzed / bad inputs each fuzz test tried."""
    from fuzz_report import COUNTS
    if COUNTS:
        terminalreporter.section('fuzzed and bad inputs tried')
        for kind, n in sorted(COUNTS.items()):
            terminalreporter.write_line(f'{kind}: {n}')
