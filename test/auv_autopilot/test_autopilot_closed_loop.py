"""Offline closed loop: step order, determinism (the lockstep graph's reference)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auv_autopilot.closed_loop import TrackingResult, run_closed_loop
from auv_autopilot.errors import AutopilotError
from auv_autopilot.sliding_mode import SlidingModeController
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from auv_dynamics.units import ft
from auv_guidance.kinematics import PathState
from auv_guidance.profiles import CurvatureProfile, ProfileKind, generate_references

P = VehicleParams.from_thesis()
UD = ft(2.0)
S0 = VehicleState(0.0, UD, 0.0, 0.0, 0.0, 0.05, -0.03)
REFS = generate_references(CurvatureProfile(ProfileKind.SINUSOID, 0.1, 30.0),
                           start=PathState(0.0, 0.0, 0.0), speed_m_s=UD, duration_s=30.0)


def run() -> TrackingResult:
    return run_closed_loop(REFS, Plant(P, state0=S0), SlidingModeController(P))


def test_runs_are_bit_for_bit_repeatable() -> None:
    a, b = run(), run()
    for f in dataclasses.fields(a):
        np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name))


def test_step_order_matches_a_hand_driven_loop() -> None:
    # What a lockstep graph does: read state k and reference k, command k, step the plant.
    # Equality is exact (same float operations in the same order).
    r = run()
    plant, ctrl = Plant(P, state0=S0), SlidingModeController(P)
    for k, ref in enumerate(REFS):
        x = plant.state.as_array()
        np.testing.assert_array_equal(x, r.state[k])
        assert plant.state.t_s == r.t_s[k]
        out = ctrl.compute(x, ref.yd(), ref.yd_dot(), ref.yd_ddot())
        assert out.command == ActuatorCommand(r.rpm[k], r.bow_rudder_rad[k],
                                              r.stern_rudder_rad[k])
        plant.step(out.command, 0.1)
    np.testing.assert_array_equal(plant.state.as_array(), r.final_state)
    assert r.state.shape == (300, 6) and r.saturated.shape == (300, 3)


def test_empty_references_raise() -> None:
    with pytest.raises(AutopilotError, match='references'):
        run_closed_loop([], Plant(P, state0=S0), SlidingModeController(P))
