"""The offline closed loop (the engine's, in profile mode): step order, determinism.

The engine (``auv_bringup.engine.offline.run_offline``) is the one offline loop and the
lockstep graph's reference. Per step k: the controller reads state k (its heading through the
odometry quaternion, as the nodes read it) and reference k, gives command k, then the plant
integrates [t_k, t_k+1] under it.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auv_dynamics.plant import ActuatorCommand
from auv_common.units import ft
from auv_guidance.profiles import generate_references
from auv_bringup.engine.offline import build_controller, build_plant, run_offline
from auv_bringup.errors import ScenarioError
from auv_bringup.scenario.loader import scenario_from_dict
from auv_common.frames import heading_through_quaternion

UD = ft(2.0)
SCENARIO = {
    'name': 'closed_loop', 'duration_s': 30.0, 'dt_s': 0.1,
    'vehicle': {'initial': {'offset_x_m': 0.05, 'offset_y_m': -0.03}},
    'guidance': {'mode': 'profile', 'start': {'x_m': 0.0, 'y_m': 0.0, 'theta_rad': 0.0},
                 'speed_m_s': UD,
                 'profile': {'kind': 'sinusoid', 'amplitude_per_m': 0.1, 'wavelength_m': 30.0}}}
SC = scenario_from_dict(SCENARIO)


def test_runs_are_bit_for_bit_repeatable() -> None:
    a, b = run_offline(SC), run_offline(SC)
    for f in dataclasses.fields(a):
        if isinstance(getattr(a, f.name), np.ndarray):
            np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name))


def test_step_order_matches_a_hand_driven_loop() -> None:
    # What a lockstep graph does: read state k and reference k, command k, step the plant.
    # Equality is exact (same float operations in the same order).
    r = run_offline(SC)
    refs = generate_references(SC.profile, start=SC.start, speed_m_s=UD, dt_s=SC.dt_s,
                               duration_s=SC.duration_s + SC.dt_s)
    plant, ctrl = build_plant(SC), build_controller(SC)
    assert len(r.t_s) == SC.steps + 1 == 301  # rows 0..300: the last is the end state, answered
    for k, ref in enumerate(refs[:SC.steps + 1]):
        x = plant.state.as_array()
        x[3] = heading_through_quaternion(x[3])
        np.testing.assert_array_equal(
            x, [r.u_m_s[k], r.v_m_s[k], r.r_rad_s[k], r.psi_rad[k], r.x_m[k], r.y_m[k]])
        assert plant.state.t_s == pytest.approx(r.t_s[k], abs=1e-9)
        assert (ref.heading_rad, ref.x_m, ref.y_m) == \
            (r.ref_heading_rad[k], r.ref_x_m[k], r.ref_y_m[k])
        out = ctrl.compute(x, ref.yd(), ref.yd_dot(), ref.yd_ddot())
        assert out.command == ActuatorCommand(r.rpm[k], r.bow_rudder_rad[k],
                                              r.stern_rudder_rad[k])
        np.testing.assert_array_equal(out.saturated, r.saturated[k])
        plant.step(out.command, SC.dt_s)
    assert r.saturated.shape == (301, 3)


def test_a_scenario_without_steps_is_refused() -> None:
    with pytest.raises(ScenarioError, match='duration_s'):
        scenario_from_dict({**SCENARIO, 'duration_s': 0.0})
