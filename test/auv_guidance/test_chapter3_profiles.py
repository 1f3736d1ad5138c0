"""Prescribed-curvature reference paths (auv_guidance.profiles) used by the chapter III runs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from auv_guidance.kinematics import KinematicsMode, PathState
from auv_guidance.profiles import (CurvatureProfile, ProfileError, ProfileKind,
                                   ProfileReferenceGenerator, generate_references)

START = PathState(x_m=1.0, y_m=-2.0, theta_rad=0.3)


def test_kappa_shapes_and_derivatives() -> None:
    sin = CurvatureProfile(ProfileKind.SINUSOID, amplitude_per_m=0.1, wavelength_m=40.0)
    saw = CurvatureProfile(ProfileKind.SAWTOOTH, amplitude_per_m=0.1, wavelength_m=40.0)
    assert sin.kappa(10.0) == pytest.approx(0.1, rel=1e-15)
    assert saw.kappa(10.0) == pytest.approx(0.1, rel=1e-15)
    assert saw.kappa(20.0) == pytest.approx(0.0, abs=1e-15)
    assert saw.kappa(30.0) == pytest.approx(-0.1, rel=1e-15)
    assert saw.dkds(5.0) == pytest.approx(0.01) and saw.dkds(15.0) == pytest.approx(-0.01)
    assert CurvatureProfile(ProfileKind.CONSTANT, amplitude_per_m=0.2).kappa(7.0) == 0.2
    assert CurvatureProfile(ProfileKind.ZERO).dkds(3.0) == 0.0
    # dkds is the derivative of kappa: central differences, truncation ~ k^3 h^2 A / 6 ~ 1e-12.
    h = 1e-4
    for prof in (sin, saw):
        for s in np.linspace(0.3, 79.7, 37):
            if saw is prof and min(abs((s / 10.0) % 2 - 1), 1) < 0.01:
                continue  # skip the triangle's corners
            fd = (prof.kappa(s + h) - prof.kappa(s - h)) / (2 * h)
            assert fd == pytest.approx(prof.dkds(s), abs=1e-9)
    with pytest.raises(ProfileError, match='wavelength_m'):
        CurvatureProfile(ProfileKind.SINUSOID, amplitude_per_m=0.1, wavelength_m=0.0)


def test_constant_profile_is_a_circle_of_radius_one_over_kappa() -> None:
    # EXACT kinematics moves along exact chords: every point lies on the circle (rounding).
    radius = 6.096
    refs = generate_references(CurvatureProfile(ProfileKind.CONSTANT, 1.0 / radius),
                               start=START, speed_m_s=0.6096, duration_s=100.0)
    assert len(refs) == 1000
    th = START.theta_rad
    cx, cy = START.x_m - radius * math.sin(th), START.y_m + radius * math.cos(th)
    r = np.hypot([e.x_m - cx for e in refs], [e.y_m - cy for e in refs])
    np.testing.assert_allclose(r, radius, atol=1e-9)
    assert refs[5].heading_rate_rad_s == pytest.approx(0.6096 / radius, rel=1e-12)


def test_curvature_stays_on_profile_and_streaming_equals_list() -> None:
    prof = CurvatureProfile(ProfileKind.SINUSOID, amplitude_per_m=0.12, wavelength_m=60.0)
    refs = generate_references(prof, start=START, speed_m_s=0.6, duration_s=200.0)
    k = np.array([e.curvature_per_m for e in refs])
    s = np.array([e.arc_length_m for e in refs])
    np.testing.assert_allclose(k, [prof.kappa(e) for e in s - START.s_m], atol=1e-12)
    np.testing.assert_allclose(s, 0.06 * np.arange(len(refs)), atol=1e-9)
    gen = ProfileReferenceGenerator(prof, start=START, speed_m_s=0.6)
    assert [gen.step() for _ in range(len(refs))] == refs
    # Heading acceleration is U^2 dkappa/ds (IV-20): analytic derivative, rounding only.
    assert refs[77].heading_accel_rad_s2 == pytest.approx(0.36 * prof.dkds(s[77]), rel=1e-12)


def test_cottle1993_kinematics_mode_runs_backward_differences() -> None:
    prof = CurvatureProfile(ProfileKind.CONSTANT, amplitude_per_m=0.1)
    refs = generate_references(prof, start=START, speed_m_s=0.6, duration_s=1.0,
                               mode=KinematicsMode.COTTLE1993)
    assert refs[0].x_accel_m_s2 == 0.0
    assert refs[3].x_accel_m_s2 == pytest.approx(
        (refs[3].x_rate_m_s - refs[2].x_rate_m_s) / 0.1, rel=1e-12)
