"""Thesis figures III-1 .. III-6 and the appendix-gain chatter, from prescribed curvature.

Setup as chapter III: U_d = 2 ft/s, text gains (III-30..32), RK4 plant at 0.01 s, 10 Hz
control, 160 s (320 ft of path, Appendix A's finplot scale), vehicle starting at the path
start with U = U_d. The thesis prints neither the wavelengths nor the sharp-turn amplitude;
chosen here: III-2 0.0375 1/ft over 200 ft, III-3 0.08 1/ft over 100 ft (beyond the ~0.048 1/ft
that 25 deg rudders can hold), III-4 a triangle of 0.0375 1/ft over 200 ft, III-5 R = 20 ft.
The model is the controller's own (no uncertainty), so tracking is far tighter than the
thesis' plots wherever no actuator saturates; the assertions are on the qualitative claims
of section III-D with numeric bounds taken from the physics. Each run goes through the
offline engine (``auv_bringup.engine.offline.run_offline``), the loop the node graph reproduces.
"""
from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import pytest

from auv_autopilot.gains import TEXT_GAINS
from auv_common.units import ft, knots, to_ft
from auv_guidance.profiles import CurvatureProfile, ProfileKind
from auv_bringup.engine.offline import run_offline
from auv_bringup.scenario.loader import scenario_from_dict

UD = ft(2.0)
PER_FT = 1.0 / ft(1.0)  # 1/ft in 1/m
DT = 0.1
PROFILES = {
    'III-1': CurvatureProfile(ProfileKind.ZERO),
    'III-2': CurvatureProfile(ProfileKind.SINUSOID, 0.0375 * PER_FT, ft(200.0)),
    'III-3': CurvatureProfile(ProfileKind.SINUSOID, 0.08 * PER_FT, ft(100.0)),
    'III-4': CurvatureProfile(ProfileKind.SAWTOOTH, 0.0375 * PER_FT, ft(200.0)),
    'III-5': CurvatureProfile(ProfileKind.CONSTANT, 1.0 / ft(20.0)),
    'III-6': CurvatureProfile(ProfileKind.ZERO),
}
C_III6 = knots(0.2)


class TrackingResult(NamedTuple):
    """One row per control step k of the offline engine's run (state k before command k):
    ``state`` is X = [U, V, R, psi, x, y], ``yd`` the reference [heading, x, y]."""

    t_s: np.ndarray
    state: np.ndarray
    yd: np.ndarray
    rpm: np.ndarray
    bow_rudder_rad: np.ndarray
    stern_rudder_rad: np.ndarray
    saturated: np.ndarray


@functools.cache
def run(fig: str, gains: str = 'text') -> TrackingResult:
    """The figure's run through the offline engine (profile guidance, no mines), cut to the
    steps 0..1599 whose command is held for a full step (160 s)."""
    prof = PROFILES[fig]
    off = ft(0.1) if fig == 'III-1' else 0.0
    sc = scenario_from_dict({
        'name': fig, 'duration_s': 160.0, 'dt_s': DT, 'integration_step_s': 0.01,
        'vehicle': {'initial': {'offset_x_m': off, 'offset_y_m': off},
                    'current': {'x_m_s': C_III6 if fig == 'III-6' else 0.0, 'y_m_s': 0.0}},
        'autopilot': {'gains': gains},
        'guidance': {'mode': 'profile', 'start': {'x_m': 0.0, 'y_m': 0.0, 'theta_rad': 0.0},
                     'speed_m_s': UD,
                     'profile': {'kind': prof.kind.value, 'amplitude_per_m': prof.amplitude_per_m,
                                 'wavelength_m': prof.wavelength_m}}})
    rec = run_offline(sc)
    steps = slice(0, round(160.0 / DT))
    return TrackingResult(
        t_s=rec.t_s[steps],
        state=np.column_stack([rec.u_m_s, rec.v_m_s, rec.r_rad_s, rec.psi_rad, rec.x_m,
                               rec.y_m])[steps],
        yd=np.column_stack([rec.ref_heading_rad, rec.ref_x_m, rec.ref_y_m])[steps],
        rpm=rec.rpm[steps], bow_rudder_rad=rec.bow_rudder_rad[steps],
        stern_rudder_rad=rec.stern_rudder_rad[steps], saturated=rec.saturated[steps])


def errors(r: TrackingResult) -> np.ndarray:
    e = r.state[:, 3:6] - r.yd
    e[:, 0] = (e[:, 0] + math.pi) % (2.0 * math.pi) - math.pi
    return e


def kappa_along(fig: str, r: TrackingResult) -> np.ndarray:
    return np.array([PROFILES[fig].kappa(UD * t) for t in r.t_s])


def test_iii_1_straight_path_offset_crabs_back() -> None:
    r = run('III-1')
    e = errors(r)
    # Rudders first work together (same sign) to push to port, toward the track.
    assert r.bow_rudder_rad[0] < 0.0 and r.stern_rudder_rad[0] < 0.0
    # The vehicle crabs: it slides sideways (V < 0) while the heading barely moves.
    assert r.state[:100, 1].min() < -ft(0.01)
    assert np.degrees(np.abs(e[:, 0]).max()) < 0.01
    # Off-track error decays as the linear surface predicts: sigma = e + 5 e' decays at
    # eta/phi = 1/s, so e(t) = 1.25 e0 exp(-t/5) - 0.25 e0 exp(-t). The 10 Hz hold delays the
    # control ~0.05 s against 1 s and 5 s time constants: 3 % of e0 covers it (measured 0.6 %).
    t = r.t_s[:600]
    e0 = ft(0.1)
    lin = 1.25 * e0 * np.exp(-t / 5.0) - 0.25 * e0 * np.exp(-t)
    np.testing.assert_allclose(e[:600, 2], lin, atol=0.03 * e0)
    np.testing.assert_allclose(e[:600, 1], lin, atol=0.03 * e0)
    assert np.abs(e[-1, 1:]).max() < 1e-9  # exp(-32) of 3 cm is nothing


def test_iii_2_bow_rudder_follows_curvature() -> None:
    r = run('III-2')
    k = kappa_along('III-2', r)
    # Bow rudder makes the turn rate: correlation with curvature measured 0.9994.
    assert np.corrcoef(r.bow_rudder_rad, k)[0, 1] > 0.99
    # The stern rudder opposes (rudders in opposite directions) and stays small.
    assert np.corrcoef(r.stern_rudder_rad, k)[0, 1] < -0.9
    assert np.abs(r.stern_rudder_rad).max() < 0.25 * np.abs(r.bow_rudder_rad).max()
    # No saturation; exact model, so errors are millimetric (measured 0.0015 ft, 0.014 deg).
    assert not r.saturated.any()
    e = errors(r)
    assert to_ft(np.abs(e[:, 1:]).max()) < 0.01 and np.degrees(np.abs(e[:, 0]).max()) < 0.1


def test_iii_3_sharp_turn_reaches_rudder_limits_but_stays_bounded() -> None:
    r = run('III-3')
    lim = math.radians(25.0)
    assert np.abs(r.bow_rudder_rad).max() == pytest.approx(lim, rel=1e-12)
    assert r.saturated[:, 1].sum() > 100  # many steps clipped (measured 1272 of 1600)
    e = errors(r)
    # Errors grow while clipped (measured max 3.3 ft, 3.8 deg) but stay bounded: below a
    # tenth of the 100 ft wavelength and 10 deg, and the run ends back near the track.
    assert to_ft(np.abs(e[:, 1:]).max()) < 10.0
    assert np.degrees(np.abs(e[:, 0]).max()) < 10.0
    assert to_ft(np.hypot(e[-1, 1], e[-1, 2])) < 1.0
    # The aft rudder shifts to use sway force: it spends time on the same side as the bow.
    same = np.sign(r.bow_rudder_rad) == np.sign(r.stern_rudder_rad)
    assert same.mean() > 0.1  # measured 31 % of the steps


def test_iii_4_sawtooth_transients_at_corners_bounded() -> None:
    r = run('III-4')
    d = np.abs(np.diff(r.bow_rudder_rad))
    corners = np.array([25.0, 75.0, 125.0])  # s = 50, 150, 250 ft: dkappa/ds jumps
    near = np.min(np.abs(r.t_s[1:, None] - corners[None, :]), axis=1) < 0.35
    # Rudder steps at the corners (measured ~2 deg) dwarf the smooth parts (~0.08 deg).
    assert d[near].max() > 10.0 * np.median(d[~near])
    assert d[~near].max() < 0.5 * d[near].max()
    # ... and have little effect on tracking (measured 0.001 ft).
    assert to_ft(np.abs(errors(r)[:, 1:]).max()) < 0.01
    assert not r.saturated.any()


def test_iii_5_circle_steady_rudders_and_constant_error() -> None:
    r = run('III-5')
    last = slice(1000, 1600)  # t >= 100 s; transient time constants are <= 5 s (lambda)
    # R = 20 ft needs a little more than 25 deg of bow rudder: it sits at the limit, and the
    # stern rudder holds a steady sway force (measured -4.63 deg, std 2e-4 deg).
    assert np.all(r.saturated[last, 1])
    assert np.degrees(np.std(r.stern_rudder_rad[last])) < 0.01
    assert np.degrees(np.abs(np.mean(r.stern_rudder_rad[last]))) > 1.0
    e = errors(r)
    mag = np.hypot(e[last, 1], e[last, 2])
    # x and y errors oscillate (they rotate with the vehicle) but |e| is constant: measured
    # 0.532 ft, std 0.0004 ft; 1 % of the mean is the bound.
    assert np.std(mag) < 0.01 * np.mean(mag)
    assert np.ptp(e[last, 1]) > 0.5 * np.mean(mag)
    assert np.std(e[last, 0]) < math.radians(0.01)


def test_iii_6_current_gives_steady_offset_and_lower_speed_order() -> None:
    r, r0 = run('III-6'), run('III-1')
    e = errors(r)
    lam, eta, phi = TEXT_GAINS.lambda_[1], TEXT_GAINS.eta[1], TEXT_GAINS.phi[1]
    # Steady state: ground speed U + c = U_d, so U = U_d - c; the x channel then needs
    # eta tanh(sigma/phi) = c, i.e. sigma = phi atanh(c/eta) and e_x = sigma + lambda c
    # (the controller does not know the current). Analytic 2.03 ft; converged after 160 s to
    # exp(-32) of the transient: 1e-6 m.
    offset = phi * math.atanh(C_III6 / eta) + lam * C_III6
    assert e[-1, 1] == pytest.approx(offset, abs=1e-6)
    assert to_ft(offset) == pytest.approx(2.03, abs=0.01)
    # Speed order reduced: steady rpm = 500 (U_d - c) / 2.3 ft/s vs 500 U_d / 2.3 ft/s.
    assert r.rpm[-1] == pytest.approx(500.0 * to_ft(UD - C_III6) / 2.3, rel=1e-6)
    assert r.rpm[-1] < r0.rpm[-1] - 50.0
    assert r.state[-1, 0] == pytest.approx(UD - C_III6, rel=1e-6)


def test_appendix_a_gains_chatter_under_rk4() -> None:
    # Errata: eta_1/phi_1 = 20/s sampled at 0.1 s gives a reaching-law factor 1 - 20*0.1 = -1,
    # the stability limit: with the continuous (RK4) plant the bow rudder bangs between the
    # limits (measured 1591 sign changes in 1600 steps); text gains: smooth (3).
    def sign_changes(r: TrackingResult) -> int:
        return int((np.diff(np.sign(np.diff(r.bow_rudder_rad))) != 0).sum())

    assert sign_changes(run('III-2', 'appendix_a')) > 1000
    assert sign_changes(run('III-2')) < 20
