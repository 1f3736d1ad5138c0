"""Plant tests: V-1 turning, integrator modes, limits, lags, current, non-finite commands."""
from __future__ import annotations

import math

import numpy as np
import pytest

from auv_dynamics.errors import CommandError, ParameterError, StateError
from auv_dynamics.integrator import IntegratorMode, euler_step, rk4_step
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import Current, VehicleParams, thesis_feet_coefficients
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState, validate_command
from auv_common.units import ft, to_ft

P = VehicleParams.from_thesis()
U0 = ft(2.0)
S0 = VehicleState(t_s=0.0, u_m_s=U0, v_m_s=0.0, r_rad_s=0.0, psi_rad=0.0, x_m=0.0, y_m=0.0)
FULL_TURN = ActuatorCommand(rpm=500.0, bow_rudder_rad=math.radians(25),
                            stern_rudder_rad=-math.radians(25))


def turn(integrator: IntegratorMode = IntegratorMode.RK4, seconds: float = 300.0) -> Plant:
    plant = Plant(P, integrator=integrator, state0=S0)
    for _ in range(round(seconds / 0.1)):
        plant.step(FULL_TURN, 0.1)
    return plant


def test_v1_full_opposite_rudders_turn_rate_over_speed() -> None:
    # Thesis V-1: R/U ~ 0.16 1/ft and 2U/R ~ 12.5 ft ("about"); the model's own steady state
    # (linear sway/yaw balance) is 0.1681 1/ft / 11.90 ft: 10 % covers the thesis' rounding
    # and reading off a plot. After 300 s the transient (time constant ~ 10 s) is gone.
    s = turn().state
    r_over_u = s.r_rad_s / to_ft(s.u_m_s)
    assert r_over_u == pytest.approx(0.16, rel=0.10)
    assert 2.0 * to_ft(s.u_m_s) / s.r_rad_s == pytest.approx(12.5, rel=0.10)
    # Analytic steady state of III-1 rows 2-3 with Y_DRb = Y_DRs (no net rudder side force):
    k = thesis_feet_coefficients()
    dn = (k['ndrb'] - k['ndrs']) * math.radians(25)
    analytic = -dn / (k['nv'] * (k['mass'] - k['yr']) / k['yv'] + k['nr'])
    assert r_over_u == pytest.approx(analytic, rel=1e-6)  # converged steady state


def test_rk4_converges_and_cottle1993_differs() -> None:
    # RK4 at 0.01 s vs 0.005 s: global error O(h^4), far below 1e-6 m over a 60 s turn.
    a = Plant(P, state0=S0, dt_s=0.01)
    b = Plant(P, state0=S0, dt_s=0.005)
    c = Plant(P, state0=S0, integrator=IntegratorMode.COTTLE1993)
    gaps = []
    for _ in range(600):
        sa, sb, sc = a.step(FULL_TURN, 0.1), b.step(FULL_TURN, 0.1), c.step(FULL_TURN, 0.1)
        gaps.append(math.hypot(sa.x_m - sc.x_m, sa.y_m - sc.y_m))
    np.testing.assert_allclose(sa.as_array(), sb.as_array(), atol=1e-6)
    # Euler at 0.1 s has an O(h) transient error: measured 8.3 cm track gap at t = 17 s of the
    # full-rudder turn (bounds: 3 cm .. 30 cm). Euler keeps the equilibria of the U, V, R
    # subsystem, so the turn converges to the same R/U (2.7e-5 apart at 60 s, still settling).
    assert 0.03 < max(gaps) < 0.3
    assert sc.r_rad_s / sc.u_m_s == pytest.approx(sa.r_rad_s / sa.u_m_s, rel=1e-4)


def test_cottle1993_is_one_euler_step_with_heading_advanced() -> None:
    plant = Plant(P, integrator=IntegratorMode.COTTLE1993, state0=S0)
    s = plant.step(FULL_TURN, 0.1)
    x0 = S0.as_array()
    from auv_dynamics.model import derivatives
    delta = np.array([500.0**2, math.radians(25), -math.radians(25)])
    expect = euler_step(lambda x: derivatives(x, delta, P), x0, 0.1)
    np.testing.assert_allclose(s.as_array(), expect, rtol=1e-12, atol=1e-15)
    s2 = plant.step(FULL_TURN, 0.1)
    assert s2.psi_rad > s.psi_rad  # heading advances (Appendix A's reset bug not reproduced)


def test_rpm_clipping_modes() -> None:
    back = ActuatorCommand(rpm=-400.0, bow_rudder_rad=1.0, stern_rudder_rad=-1.0)
    lim = ActuatorLimits()
    assert validate_command(back, lim) == ActuatorCommand(0.0, lim.rudder_limit_rad,
                                                          -lim.rudder_limit_rad)
    # Default mode: no reverse thrust, so U decays like free drag; COTTLE1993: n^2 < 0 brakes.
    a = Plant(P, state0=S0)
    c = Plant(P, state0=S0, integrator=IntegratorMode.COTTLE1993)
    sa, sc = a.step(back, 0.1), c.step(back, 0.1)
    assert a.commanded_actuators.rpm == 0.0 and c.commanded_actuators.rpm == -400.0
    mx = P.mass_kg - P.x_udot_kg
    drag = -P.x_uu_kg_per_m * U0**2 / mx
    assert sc.u_m_s == pytest.approx(U0 + 0.1 * (drag - P.x_prop_n_per_rpm2 * 400.0**2 / mx),
                                     rel=1e-12)
    assert sc.u_m_s < sa.u_m_s < U0


def test_non_finite_command_raises_and_leaves_state() -> None:
    plant = Plant(P, state0=S0)
    before = plant.state
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(CommandError, match='bow_rudder_rad'):
            plant.step(ActuatorCommand(rpm=300.0, bow_rudder_rad=bad, stern_rudder_rad=0.0),
                       0.1)
    assert plant.state == before
    with pytest.raises(ParameterError, match='duration_s'):
        plant.step(FULL_TURN, 0.0)
    with pytest.raises(StateError, match='u_m_s'):
        VehicleState(t_s=0.0, u_m_s=math.nan, v_m_s=0, r_rad_s=0, psi_rad=0, x_m=0, y_m=0)
    assert issubclass(CommandError, ValueError)


def test_heading_wrapped_and_time_advanced() -> None:
    plant = turn(seconds=60.0)  # R ~ 0.2 rad/s: several full turns
    s = plant.state
    assert -math.pi <= s.psi_rad < math.pi
    assert s.t_s == pytest.approx(60.0, abs=1e-9)  # sum of 600 x 0.1 s, rounding only


def test_first_order_rudder_lag_is_exact() -> None:
    # Exact solution of the lag over each substep: position = c (1 - exp(-t/tau)) to 1e-12.
    lim = ActuatorLimits(rudder_time_constant_s=0.5, rpm_time_constant_s=2.0)
    plant = Plant(P, limits=lim, state0=S0,
                  actuators0=ActuatorCommand(rpm=0.0, bow_rudder_rad=0.0, stern_rudder_rad=0.0))
    cmd = ActuatorCommand(rpm=400.0, bow_rudder_rad=0.2, stern_rudder_rad=-0.1)
    for _ in range(7):
        plant.step(cmd, 0.1)
    act = plant.commanded_actuators
    assert act.bow_rudder_rad == pytest.approx(0.2 * (1 - math.exp(-0.7 / 0.5)), rel=1e-12)
    assert act.stern_rudder_rad == pytest.approx(-0.1 * (1 - math.exp(-0.7 / 0.5)), rel=1e-12)
    assert act.rpm == pytest.approx(400.0 * (1 - math.exp(-0.7 / 2.0)), rel=1e-12)


def test_current_adds_to_ground_velocity_only() -> None:
    # At rest with zero thrust the water-relative state stays zero: the vehicle drifts with
    # the current exactly (rounding only).
    cur = Current(x_m_s=0.1, y_m_s=-0.05)
    rest = VehicleState(t_s=0, u_m_s=0, v_m_s=0, r_rad_s=0, psi_rad=0.7, x_m=1.0, y_m=2.0)
    plant = Plant(P, current=cur, state0=rest)
    for _ in range(100):
        s = plant.step(ActuatorCommand(0.0, 0.0, 0.0), 0.1)
    assert (s.u_m_s, s.v_m_s, s.r_rad_s) == (0.0, 0.0, 0.0)
    assert s.x_m == pytest.approx(1.0 + 0.1 * 10.0, rel=1e-12)
    assert s.y_m == pytest.approx(2.0 - 0.05 * 10.0, rel=1e-12)


def test_generic_integrators_on_exponential() -> None:
    # x' = -x over 1 s in 10 steps: RK4 error ~ 3e-7, Euler 0.0192 (analytic values).
    def f(x: np.ndarray) -> np.ndarray:
        return -x
    x_rk = x_eu = np.array([1.0])
    for _ in range(10):
        x_rk, x_eu = rk4_step(f, x_rk, 0.1), euler_step(f, x_eu, 0.1)
    assert abs(x_rk[0] - math.exp(-1)) < 1e-6
    assert x_eu[0] == pytest.approx(0.9**10, rel=1e-12)


def test_state_array_round_trip() -> None:
    x = np.array([0.6, -0.01, 0.02, 1.0, 5.0, -3.0])
    s = VehicleState.from_array(x, 2.5)
    np.testing.assert_array_equal(s.as_array(), x)
    assert s.t_s == 2.5
