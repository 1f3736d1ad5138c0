"""Offline closed loop: references -> sliding-mode controller -> plant (no ROS).

This is the reference the lockstep ROS graph must reproduce bit for bit. Per step k:
the controller reads state k and reference k, gives command k, then
``plant.step(command k, dt_control_s)`` gives state k+1.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from auv_autopilot.errors import AutopilotError
from auv_autopilot.sliding_mode import SlidingModeOutput
from auv_dynamics.plant import Plant
from auv_guidance.kinematics import Reference

__all__ = ['TrackingResult', 'run_closed_loop']

FloatArray = NDArray[np.float64]


class _Controller(Protocol):
    def compute(self, x: FloatArray, yd: FloatArray, yd_dot: FloatArray,
                yd_ddot: FloatArray) -> SlidingModeOutput: ...


@dataclass(frozen=True)
class TrackingResult:
    """Labelled arrays of a run, one row per control step k (state k is *before* command k).

    ``state`` columns are X = [U, V, R, psi, x, y] (map_ned, SI); ``yd*``, ``sigma`` are
    [heading, x, y]; ``delta_unsaturated`` is [n^2, DRb, DRs]; ``saturated`` flags the clipped
    ones. ``final_state`` is the state after the last command.
    """

    t_s: FloatArray
    state: FloatArray
    yd: FloatArray
    yd_dot: FloatArray
    yd_ddot: FloatArray
    sigma: FloatArray
    delta_unsaturated: FloatArray
    rpm: FloatArray
    bow_rudder_rad: FloatArray
    stern_rudder_rad: FloatArray
    saturated: NDArray[np.bool_]
    low_speed: NDArray[np.bool_]
    final_state: FloatArray


def run_closed_loop(references: Sequence[Reference], plant: Plant, controller: _Controller, *,
                    dt_control_s: float = 0.1) -> TrackingResult:
    """Run one command per reference, holding each for ``dt_control_s`` (zero-order hold)."""
    if not references:
        raise AutopilotError('run_closed_loop: references is empty')
    if not dt_control_s > 0.0:
        raise AutopilotError(f'run_closed_loop: dt_control_s must be > 0, got {dt_control_s!r}')
    n = len(references)
    t = np.empty(n)
    state = np.empty((n, 6))
    yd, yd_dot, yd_ddot = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    sigma, delta = np.empty((n, 3)), np.empty((n, 3))
    rpm, drb, drs = np.empty(n), np.empty(n), np.empty(n)
    sat = np.zeros((n, 3), dtype=bool)
    low = np.zeros(n, dtype=bool)
    current = plant.state
    for k, ref in enumerate(references):
        x = current.as_array()
        out = controller.compute(x, ref.yd(), ref.yd_dot(), ref.yd_ddot())
        t[k] = current.t_s
        state[k] = x
        yd[k], yd_dot[k], yd_ddot[k] = ref.yd(), ref.yd_dot(), ref.yd_ddot()
        sigma[k], delta[k] = out.sigma, out.delta_unsaturated
        rpm[k] = out.command.rpm
        drb[k], drs[k] = out.command.bow_rudder_rad, out.command.stern_rudder_rad
        sat[k] = out.saturated
        low[k] = out.low_speed
        current = plant.step(out.command, dt_control_s)
    return TrackingResult(t_s=t, state=state, yd=yd, yd_dot=yd_dot, yd_ddot=yd_ddot,
                          sigma=sigma, delta_unsaturated=delta, rpm=rpm, bow_rudder_rad=drb,
                          stern_rudder_rad=drs, saturated=sat, low_speed=low,
                          final_state=current.as_array())
