"""Model tests: SI conversion, SI vs feet motion, Fx, scalar vs numpy forms, configs."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from auv_common import units
from auv_dynamics.errors import ParameterError
from auv_dynamics.feet_model import derivatives_ft, simulate_ft
from auv_dynamics.model import (ScalarModel, derivatives, forcing, input_matrix, jacobian,
                                mass_matrix)
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import Current, VehicleParams, thesis_feet_coefficients
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from test.support.paths import REPO

P = VehicleParams.from_thesis()
RNG = np.random.default_rng(1993)


def random_states(n: int) -> np.ndarray:
    """States around the operating point (|U| up to 1 m/s, turns, any heading)."""
    return np.column_stack([RNG.uniform(-0.3, 1.0, n), RNG.uniform(-0.3, 0.3, n),
                            RNG.uniform(-0.5, 0.5, n), RNG.uniform(-math.pi, math.pi, n),
                            RNG.uniform(-100, 100, n), RNG.uniform(-100, 100, n)])


def test_from_thesis_matches_table_iii_1_in_si() -> None:
    # Exact unit conversions of hand-checked Appendix A numbers; 1e-12 is rounding only.
    assert P.mass_kg == pytest.approx(435.0 / 32.2 * units.SLUG_TO_KG, rel=1e-12)
    assert P.izz_kg_m2 == pytest.approx(45.0 * units.SLUG_FT2_TO_KG_M2, rel=1e-12)
    assert P.length_m == pytest.approx(87.625 / 12.0 * 0.3048, rel=1e-12)
    length = 87.625 / 12.0
    xuu_ft = 0.015 * 0.5 * 1.94 * length**2
    assert P.x_uu_kg_per_m == pytest.approx(xuu_ft * units.SLUG_TO_KG / 0.3048, rel=1e-12)
    assert P.x_prop_n_per_rpm2 == pytest.approx(xuu_ft * (2.3 / 500) ** 2 * units.LBF_TO_N,
                                                rel=1e-12)
    assert P.n_drs_kg == pytest.approx(-0.377 * length * 0.02345 * 0.5 * 1.94 * length**2
                                       * units.SLUG_TO_KG, rel=1e-12)
    # The two coefficients that III-1 does not use are still carried (Table III-1).
    assert P.y_rdot_kg_m < 0.0 and P.n_vdot_kg_m < 0.0


def test_propeller_calibration_gives_umax_at_rpm_max() -> None:
    # Xprop = Xuu (Umax/RPMmax)^2: steady surge at 500 rpm is 2.3 ft/s exactly (analytic).
    u = math.sqrt(P.x_prop_n_per_rpm2 * 500.0**2 / P.x_uu_kg_per_m)
    assert units.to_ft(u) == pytest.approx(2.3, rel=1e-12)


def test_si_and_feet_models_give_the_same_motion() -> None:
    # Same equations, dimensionally homogeneous: trajectories differ by rounding only, so a
    # 1e-9 relative tolerance (with 1e-12 absolute floor in feet) is ample.
    cmds = [(500.0 * (0.6 + 0.4 * math.sin(0.05 * k)), math.radians(20) * math.sin(0.03 * k),
             math.radians(-15) * math.cos(0.02 * k)) for k in range(300)]
    cur_ft = (0.3, -0.2)
    x0_ft = np.array([2.0, 0.1, 0.02, 0.3, 1.0, -2.0])
    traj_ft = simulate_ft(x0_ft, cmds, dt_control_s=0.1, dt_s=0.01, current_ft_s=cur_ft)
    to_si = np.array([0.3048, 0.3048, 1.0, 1.0, 0.3048, 0.3048])
    s0 = x0_ft * to_si
    plant = Plant(P, current=Current(x_m_s=cur_ft[0] * 0.3048, y_m_s=cur_ft[1] * 0.3048),
                  state0=VehicleState.from_array(s0, 0.0))
    traj = [s0]
    traj.extend(plant.step(ActuatorCommand(*c), 0.1).as_array() for c in cmds)
    si = np.array(traj)
    si_ft = si / to_si
    si_ft[:, 3] = np.unwrap(si_ft[:, 3])
    np.testing.assert_allclose(si_ft, traj_ft, rtol=1e-9, atol=1e-12)
    assert np.ptp(traj_ft[:, 3]) > 0.5  # the sequence really turns the vehicle


def test_numpy_derivatives_equal_feet_derivatives_pointwise() -> None:
    # Pointwise version of the above; rounding only (1e-12 relative).
    to_si = np.array([0.3048, 0.3048, 1.0, 1.0, 0.3048, 0.3048])
    for x_ft in random_states(20) / to_si:
        delta = np.array([RNG.uniform(0, 500**2), RNG.uniform(-0.4, 0.4), RNG.uniform(-0.4, 0.4)])
        xd_si = derivatives(x_ft * to_si, delta, P)
        np.testing.assert_allclose(xd_si / to_si, derivatives_ft(x_ft, delta), rtol=1e-12,
                                   atol=1e-15)


def test_jacobian_equals_central_differences() -> None:
    # F is quadratic in U, V, R (central differences exact but for rounding) and smooth in psi
    # (truncation h^2/6 ~ 2e-13): 1e-7 relative of the largest entry covers rounding / h.
    h = 1e-6
    for x in random_states(30):
        fd = np.empty((6, 6))
        for j in range(6):
            e = np.zeros(6)
            e[j] = h
            fd[:, j] = (forcing(x + e, P) - forcing(x - e, P)) / (2 * h)
        fx = jacobian(x, P)
        np.testing.assert_allclose(fx, fd, rtol=0.0, atol=1e-7 * np.abs(fx).max())


def test_scalar_model_equals_matrix_form() -> None:
    # Same arithmetic up to association order: 1e-12 relative (the contract of the fast path).
    sm = ScalarModel.from_params(P)
    cur = Current(x_m_s=0.1, y_m_s=-0.05)
    for x in random_states(200):
        delta = np.array([RNG.uniform(-500**2, 500**2), RNG.uniform(-0.4, 0.4),
                          RNG.uniform(-0.4, 0.4)])
        ref = derivatives(x, delta, P, cur)
        fast = np.array(sm.derivatives(*x[:4].tolist(), *delta.tolist(), cur.x_m_s, cur.y_m_s))
        np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
        free = np.linalg.solve(mass_matrix(P), forcing(x, P))[:3]
        np.testing.assert_allclose(sm.free_accelerations(*x[:3].tolist()), free, rtol=1e-12,
                                   atol=1e-15)


def test_input_matrix_has_no_output_rows() -> None:
    # H M^-1 G = 0 (III-13) is what forces the second-order sliding surface: exact zeros.
    x = np.array([0.6, 0.05, 0.1, 0.4, 3.0, -2.0])
    g = input_matrix(x, P)
    assert np.all(g[3:] == 0.0)
    assert g[1, 1] == pytest.approx(0.36 * P.y_drb_kg_per_m, rel=1e-15)


def test_parameter_validation_names_the_field() -> None:
    with pytest.raises(ParameterError, match='mass_kg'):
        VehicleParams.from_mapping({**vars(P), 'mass_kg': -1.0})
    with pytest.raises(ParameterError, match='rudder_limit_rad'):
        ActuatorLimits(rudder_limit_rad=0.0)
    with pytest.raises(ParameterError, match='x_m_s'):
        Current(x_m_s=math.nan)
    assert issubclass(ParameterError, ValueError)


def test_plant_yaml_holds_the_dataclass_defaults() -> None:
    # Flat dotted names as the plant node declares them; repr() round-trips floats exactly.
    data = yaml.safe_load((REPO / 'auv_dynamics/config/plant.yaml').read_text())
    params = data['plant']['ros__parameters']

    def group(prefix: str) -> dict[str, object]:
        return {k[len(prefix):]: v for k, v in params.items() if k.startswith(prefix)}

    assert not group('vehicle.')  # the coefficients are not node parameters
    assert ActuatorLimits.from_mapping(group('limits.')) == ActuatorLimits()
    assert Current(**group('current.')) == Current()  # type: ignore[arg-type]
    assert params['integrator'] == 'rk4' and params['integration_step_s'] == 0.01
    assert params['dt_s'] == 0.1


def test_feet_coefficients_are_appendix_a() -> None:
    k = thesis_feet_coefficients()
    assert k['mass'] == pytest.approx(13.509316770186336, rel=1e-14)
    assert k['ndrb'] == pytest.approx(0.283 * k['length'] * k['ydrb'], rel=1e-15)


def test_importing_the_cores_leaves_rclpy_out() -> None:
    code = ('import sys, auv_dynamics, auv_dynamics.model, auv_dynamics.plant, '
            'auv_dynamics.feet_model, auv_autopilot, auv_autopilot.sliding_mode, '
            'auv_guidance.profiles; print("rclpy" in sys.modules)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == 'False'
