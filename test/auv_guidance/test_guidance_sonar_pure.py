"""The guidance and sonar cores import no ROS (pure cores: numpy and the standard library only)."""
from __future__ import annotations

import os
import subprocess
import sys


def test_cores_do_not_import_rclpy() -> None:
    """A fresh interpreter importing every core module leaves rclpy out of sys.modules."""
    code = ('import sys\n'
            'import auv_guidance, auv_guidance.steering, auv_guidance.avoidance\n'
            'import auv_guidance.waypoints, auv_guidance.path_generator\n'
            'import auv_sonar_sim, auv_sonar_sim.minefield, auv_sonar_sim.sonar\n'
            'import auv_sonar_sim.localization\n'
            'roots = {m.split(".")[0] for m in sys.modules}\n'
            'bad = [m for m in roots if m == "rclpy" or m.endswith("_msgs")]\n'
            'assert not bad, bad\n')
    res = subprocess.run([sys.executable, '-c', code], env=dict(os.environ), capture_output=True,
                         text=True, timeout=60, check=False)
    assert res.returncode == 0, res.stderr
