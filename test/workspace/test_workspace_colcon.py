"""The same packages build with `colcon build` (colcon from PyPI) into a ROS install layout."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from test.support.ros2_run import ROS_PACKAGES
from test.support.paths import REPO


def test_colcon_build_gives_the_ros2_run_layout(tmp_path: Path) -> None:
    venv = Path(sys.prefix)
    env = dict(os.environ, AMENT_PREFIX_PATH=str(venv), CMAKE_PREFIX_PATH=str(venv),
               PATH=f'{venv / "bin"}{os.pathsep}{os.environ["PATH"]}')
    packages = ['auv_msgs'] + [p for p in ROS_PACKAGES if (REPO / p / 'package.xml').exists()]
    cmd = [str(venv / 'bin' / 'colcon'), '--log-base', str(tmp_path / 'log'), 'build',
           '--base-paths', *[str(REPO / p) for p in packages],
           '--build-base', str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install'),
           '--event-handlers', 'console_direct-']
    # 600 s: the rosidl build of auv_msgs alone takes about 4 min on a loaded 2-core machine
    run = subprocess.run(cmd, env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600,
                         check=False)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    install = tmp_path / 'install'
    generated = list((install / 'auv_msgs').rglob('auv_msgs/msg/_actuator_command.py'))
    assert generated, 'colcon did not generate the auv_msgs Python bindings'
    for pkg in packages:
        assert (install / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages'
                / pkg).exists(), pkg
        assert (install / pkg / 'share' / pkg / 'package.xml').exists(), pkg
    for pkg, exe in [('auv_dynamics', 'plant'), ('auv_autopilot', 'autopilot'),
                     ('auv_guidance', 'path_generator'), ('auv_sonar_sim', 'sonar'),
                     ('auv_sonar_sim', 'localization')]:
        path = install / pkg / 'lib' / pkg / exe
        assert path.is_file() and os.access(path, os.X_OK), path
