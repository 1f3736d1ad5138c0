"""Thesis IV-6 / IV-7: lawnmower search through 20 random mines, sonar -> localizer -> avoidance.

The path generator avoids the ESTIMATED mines (closed loop). Field 400 x 400 ft, 20 mines at
least 30 ft apart and 30 ft from every waypoint, 5 lanes 80 ft apart (sensor 50 ft covers
them all), U = 2 ft/s. Chosen here: the figures are not in the thesis text.
"""
from __future__ import annotations

import math

import numpy as np

from auv_common.units import ft, to_ft
from auv_guidance.kinematics import PathState
from auv_guidance.path_generator import GuidanceMode, PathGenerator
from auv_guidance.waypoints import Track, Waypoint
from auv_sonar_sim.localization import (LocalizationParams, MineLocalizer, estimates_xy,
                                        localization_errors)
from auv_sonar_sim.minefield import Minefield
from auv_sonar_sim.sonar import Sonar, SonarParams


def _lawnmower() -> Track:
    wps = []
    for i, y in enumerate((-160.0, -80.0, 0.0, 80.0, 160.0)):
        a, b = (-200.0, 200.0) if i % 2 == 0 else (200.0, -200.0)
        wps += [Waypoint(ft(a), ft(y)), Waypoint(ft(b), ft(y))]
    return Track(wps, speed_m_s=ft(2), reached_radius_m=ft(2))


def _mission(seed: int, sr: float, sb: float) -> tuple[Minefield, MineLocalizer, float, str]:
    tr = _lawnmower()
    mf = Minefield.random_uniform(n=20, x_range_m=(ft(-200), ft(200)),
                                  y_range_m=(ft(-200), ft(200)), seed=seed, min_spacing_m=ft(30),
                                  clearance_m=ft(30),
                                  keep_clear=[[w.x_m, w.y_m] for w in tr.waypoints])
    son = Sonar(mf, SonarParams(range_noise_std_m=sr, bearing_noise_std_rad=sb, seed=seed))
    loc = MineLocalizer(LocalizationParams(range_noise_std_m=sr, bearing_noise_std_rad=sb))
    w0 = tr.waypoints[0]
    gen = PathGenerator(tr, start=PathState(w0.x_m, w0.y_m, 0.0))
    rmin, out = math.inf, None
    for _ in range(20000):
        st = gen.state
        rmin = min(rmin, float(np.min(np.hypot(*(mf.positions_m - [st.x_m, st.y_m]).T))))
        ests = loc.update(son.scan(st.x_m, st.y_m, st.theta_rad), st.x_m, st.y_m, st.theta_rad)
        out = gen.step(estimates_xy(ests))
        assert math.isfinite(out.reference.x_m) and math.isfinite(out.reference.dkds_per_m2)
        if out.mode in (GuidanceMode.FINISHED, GuidanceMode.ALL_STOP):
            break
    assert out is not None
    return mf, loc, rmin, out.mode.value


def test_iv6_noise_free_localization_exact() -> None:
    """Noise-free: every mine detected once as one track, at its true position."""
    mf, loc, rmin, mode = _mission(0, 0.0, 0.0)
    err = localization_errors(loc.estimates, mf)
    print(f'IV-6 noise-free: {len(loc.estimates)} estimates for 20 mines, max error '
          f'{err.max():.2e} m, min true range {to_ft(rmin):.1f} ft, end {mode}')
    assert mode == 'finished'
    assert len(loc.estimates) == 20
    assert err.max() < 1e-6  # m: identical exact contacts, float rounding only


def test_iv7_noisy_localization() -> None:
    """0.15 m / 1 deg sonar noise: all mines found, errors well below the single-contact
    error (~0.3 m at 15 m range) thanks to hundreds of fused contacts."""
    mf, loc, rmin, mode = _mission(0, 0.15, math.radians(1.0))
    err = localization_errors(loc.estimates, mf)
    counts = [e.detection_count for e in loc.estimates]
    print(f'IV-7 noisy: {len(loc.estimates)} estimates, error median {np.median(err):.3f} m, '
          f'max {err.max():.3f} m, contacts per mine min {min(counts)} median '
          f'{int(np.median(counts))}, min true range {to_ft(rmin):.1f} ft, end {mode}')
    assert mode == 'finished'
    assert len(loc.estimates) == 20  # seeded run; 1-deg noise at 15 m << 10 ft gate
    assert np.all(err < 0.15)  # m: >= tens of contacts each, 0.3 m / sqrt(n) scale
