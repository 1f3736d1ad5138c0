"""MIMO sliding-mode autopilot of Cottle (1993), pure core and autopilot node.

The pure core (no ROS): :mod:`.gains`, :mod:`.sliding_mode`. The offline closed loop
(references, this law, the plant) is the offline engine's, ``auv_bringup.engine.offline``.
Importing this package does not import rclpy.
"""
from __future__ import annotations

from auv_autopilot.errors import AutopilotError, AutopilotInputError, GainError
from auv_autopilot.gains import APPENDIX_A_GAINS, TEXT_GAINS, SlidingModeGains
from auv_autopilot.sliding_mode import InverseMode, SlidingModeController, SlidingModeOutput

__all__ = ['APPENDIX_A_GAINS', 'AutopilotError', 'AutopilotInputError', 'GainError',
           'InverseMode', 'SlidingModeController', 'SlidingModeGains', 'SlidingModeOutput',
           'TEXT_GAINS']
