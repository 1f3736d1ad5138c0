"""Sliding-mode law tests: III-26/27 inverse, sigma dynamics, low speed, inputs, gains."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from auv_autopilot.errors import AutopilotInputError, GainError
from auv_autopilot.gains import APPENDIX_A_GAINS, TEXT_GAINS, SlidingModeGains
from auv_autopilot.sliding_mode import (InverseMode, SlidingModeController,
                                        transformation_matrix)
from auv_dynamics.integrator import rk4_step
from auv_dynamics.model import derivatives
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import VehicleParams
from auv_common.units import ft
from test.support.paths import REPO

P = VehicleParams.from_thesis()
UD = ft(2.0)
RNG = np.random.default_rng(33)
CTRL = SlidingModeController(P)


def random_case() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    x = np.array([RNG.uniform(0.2, 1.5), RNG.uniform(-0.2, 0.2), RNG.uniform(-0.3, 0.3),
                  RNG.uniform(-math.pi, math.pi), RNG.uniform(-5, 5), RNG.uniform(-5, 5)])
    yd = np.array([RNG.uniform(-math.pi, math.pi), RNG.uniform(-5, 5), RNG.uniform(-5, 5)])
    return x, yd, RNG.uniform(-1, 1, 3), RNG.uniform(-0.1, 0.1, 3)


def test_closed_form_inverse_equals_linalg_solve() -> None:
    # III-27/III-29 vs np.linalg.solve of the numpy III-26 product: the matrix mixes 1e-7
    # (Xprop/m) and 1e-1 (U^2 Y_DR/m) entries, cond ~ 1e6, so solve is good to ~1e-10 relative;
    # 1e-8 is the tolerance.
    solve = SlidingModeController(P, inverse=InverseMode.SOLVE)
    for _ in range(200):
        case = random_case()
        a, b = CTRL.compute(*case), solve.compute(*case)
        np.testing.assert_allclose(a.delta_unsaturated, b.delta_unsaturated, rtol=1e-8)
        np.testing.assert_array_equal(a.sigma, b.sigma)


def test_transformation_matrix_is_iii_26_with_errata() -> None:
    # III-26 as printed but with m - X_Udot (not m - Y_Udot) and row 2 divided by m - Y_Vdot.
    x = np.array([0.7, 0.05, -0.1, 0.9, 1.0, 2.0])
    lam = TEXT_GAINS.lambda_
    u2, c, s = x[0] ** 2, math.cos(x[3]), math.sin(x[3])
    mx, my = P.mass_kg - P.x_udot_kg, P.mass_kg - P.y_vdot_kg
    iz = P.izz_kg_m2 - P.n_rdot_kg_m2
    printed = np.array([
        [0.0, lam[0] * u2 * P.n_drb_kg / iz, lam[0] * u2 * P.n_drs_kg / iz],
        [lam[1] * c * P.x_prop_n_per_rpm2 / mx, -lam[1] * u2 * s * P.y_drb_kg_per_m / my,
         -lam[1] * u2 * s * P.y_drs_kg_per_m / my],
        [lam[2] * s * P.x_prop_n_per_rpm2 / mx, lam[2] * u2 * c * P.y_drb_kg_per_m / my,
         lam[2] * u2 * c * P.y_drs_kg_per_m / my]])
    np.testing.assert_allclose(transformation_matrix(x, P, lam), printed, rtol=1e-12,
                               atol=1e-18)


def circle_reference(t: float, kappa: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    th = kappa * UD * t
    return (np.array([th, math.sin(th) / kappa, (1.0 - math.cos(th)) / kappa]),
            np.array([kappa * UD, UD * math.cos(th), UD * math.sin(th)]),
            np.array([0.0, -UD**2 * kappa * math.sin(th), UD**2 * kappa * math.cos(th)]))


def test_sigma_obeys_reaching_law_in_continuous_time() -> None:
    # Continuous-time closed loop (law re-evaluated at every RK4 stage, time carried as an
    # augmented state, unsaturated delta fed to the model): sigma_dot must equal
    # -eta tanh(sigma/phi) (III-15). Central differences of sigma at dt = 1 ms have truncation
    # ~ (d3 sigma/dt3) dt^2 / 6 ~ 1e-8 (measured max 3e-8); tolerance 1e-6 (rad/s, m/s)
    # against |sigma_dot| up to 0.17.
    kappa = 1.0 / ft(40.0)
    dt = 1e-3

    def f(z: np.ndarray) -> np.ndarray:
        out = CTRL.compute(z[:6], *circle_reference(z[6], kappa))
        return np.append(derivatives(z[:6], out.delta_unsaturated, P), 1.0)

    z = np.array([0.9 * UD, 0.02, 0.0, 0.1, 0.3, -0.2, 0.0])
    sig = []
    for _ in range(1001):
        sig.append(CTRL.compute(z[:6], *circle_reference(z[6], kappa)).sigma)
        z = rk4_step(f, z, dt)
    s = np.array(sig)
    sdot = (s[2:] - s[:-2]) / (2 * dt)
    eta, phi = np.array(TEXT_GAINS.eta), np.array(TEXT_GAINS.phi)
    expect = -eta * np.tanh(s[1:-1] / phi)
    assert np.abs(s[0]).max() > 0.1  # starts well off the surface
    np.testing.assert_allclose(sdot, expect, atol=1e-6)
    # and the reaching law makes |sigma| shrink: heading channel (eta/phi = 1/s) by ~e^-1 in 1 s
    assert abs(s[-1, 0]) < 0.5 * abs(s[0, 0])


def test_zero_error_straight_path_gives_zero_rudders_and_cruise_rpm() -> None:
    # On a straight reference with no error: sigma = 0, rudders exactly 0 and n^2 balancing the
    # drag, i.e. rpm = 500 U / 2.3 ft/s (Xprop = Xuu (Umax/RPMmax)^2); rounding only.
    x = np.array([UD, 0.0, 0.0, 0.0, 3.0, 0.0])
    out = CTRL.compute(x, np.array([0.0, 3.0, 0.0]), np.array([0.0, UD, 0.0]), np.zeros(3))
    np.testing.assert_array_equal(out.sigma, np.zeros(3))
    assert out.command.bow_rudder_rad == 0.0 and out.command.stern_rudder_rad == 0.0
    assert out.command.rpm == pytest.approx(500.0 * 2.0 / 2.3, rel=1e-12)
    assert out.saturated == (False, False, False) and not out.low_speed


def test_heading_error_is_wrapped() -> None:
    # psi = pi - 0.01 vs psi_d = -pi + 0.01 is a -0.02 rad error, not 2 pi - 0.02.
    x = np.array([UD, 0.0, 0.0, math.pi - 0.01, 0.0, 0.0])
    out = CTRL.compute(x, np.array([-math.pi + 0.01, 0.0, 0.0]), np.zeros(3), np.zeros(3))
    assert out.sigma[0] == pytest.approx(-0.02, abs=1e-12)


@pytest.mark.parametrize('u', [0.0, 1e-12, -0.05, 0.0999])
def test_low_speed_gives_finite_speed_only_command(u: float) -> None:
    # Below min_speed (0.1 m/s) the rudders are held at 0 and only n^2 is commanded.
    x = np.array([u, 0.01, 0.05, 0.3, 1.0, -1.0])
    out = CTRL.compute(x, np.array([0.5, 2.0, 0.0]), np.array([0.0, UD, 0.0]), np.zeros(3))
    assert out.low_speed
    assert out.command.bow_rudder_rad == 0.0 and out.command.stern_rudder_rad == 0.0
    assert math.isfinite(out.command.rpm) and 0.0 <= out.command.rpm <= 500.0
    assert np.all(np.isfinite(out.delta_unsaturated))


def test_just_above_min_speed_saturates_finitely() -> None:
    # At U = 0.1001 m/s the 1/U^2 rudder gains are ~36x the cruise value: a 0.5 rad heading
    # error slams the rudders to the 25 deg limits, flagged, finite.
    x = np.array([0.1001, 0.0, 0.0, 0.0, 0.0, 0.0])
    out = CTRL.compute(x, np.array([0.5, 0.0, 0.0]), np.array([0.0, UD, 0.0]), np.zeros(3))
    lim = ActuatorLimits().rudder_limit_rad
    assert not out.low_speed and out.saturated[1] and out.saturated[2]
    assert abs(out.command.bow_rudder_rad) == lim and abs(out.command.stern_rudder_rad) == lim
    # Full opposite rudders to turn to starboard: bow positive, stern negative (N_DRs < 0).
    assert out.command.bow_rudder_rad > 0.0 > out.command.stern_rudder_rad


def test_non_finite_or_misshaped_inputs_raise() -> None:
    good = (np.array([UD, 0, 0, 0, 0, 0.0]), np.zeros(3), np.zeros(3), np.zeros(3))
    for i, name in enumerate(('x', 'yd', 'yd_dot', 'yd_ddot')):
        bad = [a.copy() for a in good]
        bad[i][0] = math.nan
        with pytest.raises(AutopilotInputError, match=name):
            CTRL.compute(*bad)
    with pytest.raises(AutopilotInputError, match='shape'):
        CTRL.compute(np.zeros(5), *good[1:])
    assert issubclass(AutopilotInputError, ValueError)


def test_inputs_are_not_modified() -> None:
    case = random_case()
    copies = [a.copy() for a in case]
    CTRL.compute(*case)
    for a, b in zip(case, copies, strict=False):
        np.testing.assert_array_equal(a, b)


def test_gains_validation_and_sets() -> None:
    assert TEXT_GAINS.lambda_ == (0.075, 5.0, 5.0)
    assert TEXT_GAINS.eta == pytest.approx((1.0, 3.048, 3.048), rel=1e-15)  # 10 ft/s in m/s
    assert APPENDIX_A_GAINS.lambda_ == (0.5, 5.0, 5.0) and APPENDIX_A_GAINS.eta[0] == 20.0
    for kw in ({'eta': (1.0, 0.0, 1.0)}, {'phi': (1.0, -1.0, 1.0)}, {'lambda_': (1.0, 1.0)},
               {'lambda_': (math.nan, 1.0, 1.0)}):
        with pytest.raises(GainError, match=next(iter(kw))):
            SlidingModeGains(**kw)  # type: ignore[arg-type]
    with pytest.raises(GainError, match='min_speed_m_s'):
        SlidingModeController(P, min_speed_m_s=0.0)


def test_autopilot_yaml_holds_the_defaults() -> None:
    # Flat dotted names as the autopilot node declares them: 'text' names TEXT_GAINS, zero
    # override lists mean "use the named set".
    data = yaml.safe_load((REPO / 'auv_autopilot/config/autopilot.yaml').read_text())
    params = data['autopilot']['ros__parameters']
    assert params['gains'] == 'text' and SlidingModeGains() == TEXT_GAINS
    assert all(params[f'gains.{k}'] == [0.0, 0.0, 0.0] for k in ('lambda', 'eta', 'phi'))
    limits = {k[len('limits.'):]: v for k, v in params.items() if k.startswith('limits.')}
    assert ActuatorLimits.from_mapping(limits) == ActuatorLimits()
    assert params['min_speed_m_s'] == CTRL.min_speed_m_s


def test_reverse_thrust_option_keeps_sign() -> None:
    # Appendix A clips n^2 to +-RPMmax^2 keeping the sign; the option reproduces it.
    ctrl = SlidingModeController(P, allow_reverse_thrust=True)
    x = np.array([UD, 0.0, 0.0, 0.0, 5.0, 0.0])  # 5 m ahead of the reference: brake hard
    out = ctrl.compute(x, np.array([0.0, 0.0, 0.0]), np.array([0.0, UD, 0.0]), np.zeros(3))
    assert out.delta_unsaturated[0] < 0.0 and out.command.rpm < 0.0
    default = CTRL.compute(x, np.array([0.0, 0.0, 0.0]), np.array([0.0, UD, 0.0]), np.zeros(3))
    assert default.command.rpm == 0.0 and default.saturated[0]
