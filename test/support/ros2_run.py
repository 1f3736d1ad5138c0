"""Node executables found the way `ros2 run` finds them, and their `--ros-args` command lines."""
from __future__ import annotations

import os
from pathlib import Path

from ament_index_python.packages import get_package_prefix, get_package_share_directory

from test.support.waiting import spin_until

__all__ = ['NODE_PACKAGES', 'ROS_PACKAGES', 'package_executables', 'ros2_run_path', 'ros_args',
           'spin_until']

NODE_PACKAGES = ['auv_dynamics', 'auv_autopilot', 'auv_guidance', 'auv_sonar_sim', 'auv_bridge']
#: Every ament_python package of the workspace: the contract and the node packages.
ROS_PACKAGES = ['auv_common', *NODE_PACKAGES]


def ros2_run_path(package: str, executable: str) -> Path:
    """The file `ros2 run <package> <executable>` executes (ament index lookup).

    ros2run checks the package in the ament index (share/ament_index/resource_index/packages),
    then takes <prefix>/lib/<package>/<executable>, which must be an executable file.
    """
    prefix = Path(get_package_prefix(package))  # raises PackageNotFoundError
    get_package_share_directory(package)
    path = prefix / 'lib' / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise FileNotFoundError(f'no executable {executable!r} in {prefix / "lib" / package}')
    return path


def package_executables(package: str) -> list[str]:
    """Executables installed in <prefix>/lib/<package> (what `ros2 pkg executables` lists)."""
    lib = Path(get_package_prefix(package)) / 'lib' / package
    return sorted(p.name for p in lib.iterdir() if p.is_file() and os.access(p, os.X_OK))


def ros_args(params: dict[str, object]) -> list[str]:
    """`--ros-args -p name:=value ...` for a parameter dict."""
    out = ['--ros-args']
    for name, value in params.items():
        if isinstance(value, bool):
            text = 'true' if value else 'false'
        elif isinstance(value, (list, tuple)):
            text = '[' + ','.join(repr(float(v)) for v in value) + ']'
        else:
            text = repr(value) if isinstance(value, float) else str(value)
        out += ['-p', f'{name}:={text}']
    return out
