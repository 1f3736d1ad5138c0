"""Every node executable is found by the lookup `ros2 run` performs, and starts as a node."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory, get_packages_with_prefixes
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from test.support.ros2_run import (NODE_PACKAGES, ROS_PACKAGES, package_executables,
                                   ros2_run_path, spin_until)
from test.support.paths import REPO as ROOT

# executable -> the ROS node name it creates
EXPECTED = {
    ('auv_dynamics', 'plant'): 'plant',
    ('auv_autopilot', 'autopilot'): 'autopilot',
    ('auv_guidance', 'path_generator'): 'path_generator',
    ('auv_sonar_sim', 'sonar'): 'sonar',
    ('auv_sonar_sim', 'localization'): 'localization',
    ('auv_bridge', 'vehicle_bridge'): 'vehicle_bridge',
}


def test_every_package_is_in_the_ament_index() -> None:
    listed = {(pkg, exe) for pkg in NODE_PACKAGES for exe in package_executables(pkg)}
    assert set(EXPECTED) <= listed, f'missing: {set(EXPECTED) - listed}'
    assert set(ROS_PACKAGES) <= set(get_packages_with_prefixes())
    for pkg in ROS_PACKAGES:  # the contract package too (it has no executables)
        assert (Path(get_package_share_directory(pkg)) / 'package.xml').is_file(), pkg


def test_every_package_declares_the_contract_package() -> None:
    for pkg in NODE_PACKAGES:
        xml = ET.parse(ROOT / pkg / 'package.xml').getroot()
        depends = {e.text for e in xml if e.tag in ('depend', 'exec_depend')}
        assert 'auv_common' in depends, pkg
        assert "'auv_common'" in (ROOT / pkg / 'setup.py').read_text(), pkg
    assert "'auv_common'" in (ROOT / 'bringup_scripts' / 'setup.py').read_text()


def test_launchers_use_no_absolute_interpreter_of_this_venv() -> None:
    # The launchers must also work on a full ROS install (`#!/usr/bin/env python3`); here the
    # harness puts the venv's python first on PATH.
    for pkg, exe in EXPECTED:
        first = ros2_run_path(pkg, exe).read_text().splitlines()[0]
        assert first == '#!/usr/bin/env python3', (pkg, exe, first)


@pytest.mark.usefixtures('rclpy_context')
@pytest.mark.parametrize(('package', 'executable'), sorted(EXPECTED))
def test_ros2_run_lookup_starts_the_node(procs, package: str, executable: str) -> None:  # type: ignore[no-untyped-def]
    path = ros2_run_path(package, executable)
    extra = []
    if executable == 'vehicle_bridge':
        extra = ['--ros-args', '-p', f'key_file:={procs.log_dir / "key"}']
        (procs.log_dir / 'key').write_bytes(b'0123456789abcdef0123456789abcdef')
        (procs.log_dir / 'key').chmod(0o600)
    proc = procs.start(executable, [str(path), *extra], deadline_s=30)
    node = Node(f'probe_{executable}')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    want = EXPECTED[(package, executable)]
    try:
        found = spin_until(ex, lambda: want in node.get_node_names() or
                           proc.popen.poll() is not None, timeout_s=15)
        assert found and proc.popen.poll() is None, \
            f'{package}/{executable} did not come up as node {want!r}:\n{proc.output()[-3000:]}'
    finally:
        ex.remove_node(node)
        node.destroy_node()
