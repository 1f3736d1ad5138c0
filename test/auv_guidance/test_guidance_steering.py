"""Steering function and cross-track geometry (thesis IV-10 .. IV-19), map_ned."""
from __future__ import annotations

import math

import numpy as np
import pytest

from auv_common.units import FT_TO_M
from auv_guidance.kinematics import KinematicsMode, PathState, advance
from auv_guidance.path_generator import PathGenerator, PathGeneratorParams
from auv_guidance.steering import (Leg, SteeringMode, along_track, signed_cross_track,
                                   steering_dkds, steering_dkds_saturated)
from auv_guidance.waypoints import Track, Waypoint

TOL_GEOM_M = 1e-9  # pure float geometry


@pytest.mark.parametrize('theta', np.linspace(-math.pi, math.pi, 17))
def test_cross_track_sign_all_directions(theta: float) -> None:
    """D is + to starboard for every leg direction, incl. vertical legs and +-pi."""
    x0, y0 = 3.0, -7.0
    u = np.array([math.cos(theta), math.sin(theta)])
    n_stbd = np.array([-math.sin(theta), math.cos(theta)])  # heading + 90 deg (clockwise)
    leg = Leg(x0, y0, x0 + 50.0 * u[0], y0 + 50.0 * u[1])
    for a, c in ((10.0, 2.5), (-4.0, -6.0), (60.0, 0.0)):
        p = np.array([x0, y0]) + a * u + c * n_stbd
        assert signed_cross_track(p[0], p[1], leg) == pytest.approx(c, abs=TOL_GEOM_M)
        assert along_track(p[0], p[1], leg) == pytest.approx(a, abs=TOL_GEOM_M)


def test_cross_track_examples() -> None:
    """North leg: a point east is starboard (+); east leg: a point north is port (-)."""
    assert signed_cross_track(5.0, 2.0, Leg(0.0, 0.0, 10.0, 0.0)) == pytest.approx(2.0)
    assert signed_cross_track(3.0, 5.0, Leg(0.0, 0.0, 0.0, 10.0)) == pytest.approx(-3.0)


def test_steering_formula_and_wrap() -> None:
    """IV-13/IV-15 coefficients; dtheta is wrapped so 2 pi + 0.1 acts as 0.1."""
    k = 0.3
    val = steering_dkds(kappa=0.02, kappa_track=0.01, dtheta=0.1, cross_track=-2.0, k=k)
    assert val == pytest.approx(-(3 * k * 0.01 + 3 * k * k * 0.1 + k ** 3 * -2.0), rel=1e-12)
    wrapped = steering_dkds(kappa=0.02, kappa_track=0.01, dtheta=0.1 + 2 * math.pi,
                            cross_track=-2.0, k=k)
    assert wrapped == pytest.approx(val, rel=1e-9)


def test_linear_response_is_triple_pole() -> None:
    """Small offset, no clipping: D(s) = D0 (1 + ks + (ks)^2/2) exp(-ks) (IV-14, IV-16)."""
    p = PathGeneratorParams()
    d0 = 0.05  # m: small enough that dk/ds never reaches the clip
    track = Track([Waypoint(0.0, 0.0), Waypoint(1000.0, 0.0)], speed_m_s=0.6096,
                  reached_radius_m=1.0)
    gen = PathGenerator(track, p, start=PathState(0.0, d0, 0.0))
    ds, s, dev = 0.6096 * p.dt_s, 0.0, []
    for _ in range(600):
        out = gen.step(None)
        ks = p.k_per_m * s
        dev.append(out.cross_track_m - d0 * (1 + ks + 0.5 * ks * ks) * math.exp(-ks))
        assert abs(out.reference.dkds_per_m2) < p.dkds_max_per_m2
        s += ds
    # Euler discretisation with k*ds = 0.02 per step: a few percent of D0
    assert np.max(np.abs(dev)) < 0.03 * d0


@pytest.mark.parametrize('mode', list(KinematicsMode))
def test_constant_curvature_arc(mode: KinematicsMode) -> None:
    """Fixed kappa = 1/R: the points lie on a circle of radius R centred to starboard."""
    radius, th0 = 7.0, 2.5
    st = PathState(1.0, 2.0, th0, kappa_per_m=1.0 / radius)
    centre = np.array([1.0 - radius * math.sin(th0), 2.0 + radius * math.cos(th0)])
    pts = []
    for _ in range(1000):
        st = advance(st, speed_m_s=0.6, dkds_per_m2=0.0, dt_s=0.1, mode=mode)
        pts.append((st.x_m, st.y_m))
    r = np.hypot(*(np.array(pts) - centre).T)
    # EXACT uses the chord (exact circle); COTTLE1993 steps ds instead of the chord: the
    # radius grows by ~ (kappa ds)^2 / 24 relative per step over 1000 steps
    tol = 1e-9 if mode is KinematicsMode.EXACT else 1e-3 * radius
    np.testing.assert_allclose(r, radius, atol=tol)


def _acquire(leg_heading: float, start_offset: float, heading_error: float,
             n: int = 2500) -> tuple[list[float], list[float], list[float], float, float]:
    p = PathGeneratorParams()
    u = np.array([math.cos(leg_heading), math.sin(leg_heading)])
    start = np.array([10.0, -20.0])
    track = Track([Waypoint(*start), Waypoint(*(start + 2000.0 * u))], speed_m_s=0.6096,
                  reached_radius_m=1.0)
    st0 = start + start_offset * np.array([-u[1], u[0]])
    gen = PathGenerator(track, p, start=PathState(st0[0], st0[1], leg_heading + heading_error))
    d, dth, kap = [], [], []
    for _ in range(n):
        out = gen.step(None)
        d.append(out.cross_track_m)
        dth.append(out.heading_error_rad)
        kap.append(out.reference.curvature_per_m)
    return d, dth, kap, p.kappa_max_per_m, p.dkds_max_per_m2 * 0.6096 * p.dt_s


@pytest.mark.parametrize('leg_heading', [0.3, 2.0, -2.0, -0.7, math.pi, -math.pi + 1e-3])
@pytest.mark.parametrize(('offset', 'err'), [(5.0, 0.5), (-8.0, -1.0), (3.0, 3.0)])
def test_track_acquired_all_quadrants(leg_heading: float, offset: float, err: float) -> None:
    """D, dtheta, dkappa -> 0 from an offset and heading error; kappa continuous, limited."""
    d, dth, kap, kmax, dk_step = _acquire(leg_heading, offset, err)
    assert abs(d[-1]) < 1e-3  # m: 2500 steps = 150 m = 49/k, exp decay leaves far less
    assert abs(dth[-1]) < 1e-4  # rad: same reason
    assert abs(kap[-1]) < 1e-4  # 1/m: same reason
    assert np.max(np.abs(kap)) <= kmax + 1e-12
    assert np.max(np.abs(np.diff(kap))) <= dk_step + 1e-12  # clip on dk/ds, then on kappa


def test_thesis_units_give_same_path_in_metres() -> None:
    """Feet parameters in feet give the SI path times FT_TO_M (k, kappa, dk/ds conversions)."""
    p_si = PathGeneratorParams()
    p_ft = PathGeneratorParams(k_per_m=0.1, kappa_max_per_m=0.05, dkds_max_per_m2=0.005)
    tr_si = Track([Waypoint(0.0, 0.0), Waypoint(100.0 * FT_TO_M, 30.0 * FT_TO_M)],
                  speed_m_s=2 * FT_TO_M, reached_radius_m=2 * FT_TO_M, speed_min_m_s=0.0,
                  speed_max_m_s=3 * FT_TO_M, speed_rate_max_m_s2=0.2 * FT_TO_M)
    tr_ft = Track([Waypoint(0.0, 0.0), Waypoint(100.0, 30.0)], speed_m_s=2.0,
                  reached_radius_m=2.0, speed_min_m_s=0.0, speed_max_m_s=3.0,
                  speed_rate_max_m_s2=0.2)
    g_si = PathGenerator(tr_si, p_si, start=PathState(0.0, 10 * FT_TO_M, 1.0))
    g_ft = PathGenerator(tr_ft, p_ft, start=PathState(0.0, 10.0, 1.0))
    for _ in range(400):
        a, b = g_si.step(None).reference, g_ft.step(None).reference
        assert a.x_m == pytest.approx(b.x_m * FT_TO_M, abs=1e-9)  # float rounding only
        assert a.y_m == pytest.approx(b.y_m * FT_TO_M, abs=1e-9)
        assert a.curvature_per_m == pytest.approx(b.curvature_per_m / FT_TO_M, abs=1e-9)


def test_saturated_equals_linear_for_small_errors() -> None:
    """The cascade form is IV-13 exactly while no intermediate command saturates."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        kw = dict(kappa=rng.uniform(-0.02, 0.02), kappa_track=0.0,
                  dtheta=rng.uniform(-0.2, 0.2), cross_track=rng.uniform(-2.0, 2.0), k=0.33)
        sat = steering_dkds_saturated(**kw, approach_angle_max_rad=1.0, kappa_max=0.16)
        assert sat == pytest.approx(steering_dkds(**kw), rel=1e-12, abs=1e-15)


def test_saturated_bounds_approach_far_from_track() -> None:
    """100 m off the track the path closes it at <= the approach angle (+ settling)."""
    p = PathGeneratorParams(steering=SteeringMode.SATURATED)
    track = Track([Waypoint(0.0, 0.0), Waypoint(5000.0, 0.0)], speed_m_s=0.6096,
                  reached_radius_m=1.0)
    gen = PathGenerator(track, p, start=PathState(0.0, 100.0, 0.0))
    outs = [gen.step(None) for _ in range(4000)]
    mid = [o.heading_error_rad for o in outs if 20.0 < o.cross_track_m < 80.0]
    # while far off, the heading error settles at the approach angle (no overshoot beyond
    # 5 deg: the curvature command is rate limited and enters the cascade smoothly)
    assert max(abs(a) for a in mid) < p.approach_angle_max_rad + math.radians(5.0)
    assert abs(outs[-1].cross_track_m) < 1e-3
