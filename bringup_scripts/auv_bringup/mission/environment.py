"""The ROS environment of a mission's processes."""
from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ['ros_environment']


def ros_environment(env: dict[str, str] | None = None) -> dict[str, str]:
    """The environment for the graph: loopback-only discovery unless the user set otherwise."""
    out = dict(os.environ if env is None else env)
    out.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    out.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 200))
    out.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    out.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    out['PYTHONUNBUFFERED'] = '1'
    bindir = str(Path(sys.prefix) / 'bin')
    if bindir not in out.get('PATH', '').split(os.pathsep):
        out['PATH'] = bindir + os.pathsep + out.get('PATH', '')
    return out
