"""Simulated sonar mine detector, minefields and mine localization (Cottle 1993).

Pure cores (no ROS): ``minefield``, ``sonar``, ``localization``. Frames: mine positions and
vehicle pose in ``map_ned``; sonar contacts relative to the vehicle (``base_link_frd``). SI.
"""
from __future__ import annotations

from auv_sonar_sim.errors import MinefieldError, SonarSimError
from auv_sonar_sim.localization import (GateMode, LocalizationParams, MineEstimate,
                                        MineLocalizer, estimates_xy, localization_errors)
from auv_sonar_sim.minefield import Minefield, load_minefield, minefield_from_dict
from auv_sonar_sim.sonar import Detection, Sonar, SonarParams

__all__ = [
    'Detection', 'GateMode', 'LocalizationParams', 'MineEstimate', 'MineLocalizer',
    'Minefield', 'MinefieldError', 'Sonar', 'SonarParams', 'SonarSimError', 'estimates_xy',
    'load_minefield', 'localization_errors', 'minefield_from_dict',
]
