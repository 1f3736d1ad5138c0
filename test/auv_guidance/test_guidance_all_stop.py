"""ALL_STOP in the reflexive modes holds in free water at steerage way, it does not coast on.

The AUV II has no reverse thrust. The old zero-speed pose hold let the vehicle coast on: on the
3 x 3 grid below it passed 1.29 m (improved, t = 69 s) and 0.90 m (cottle1993, t = 71 s) from
a mine, and with a mine 3.17 m ahead it coasted to 12 mm of it (this file at commit eddd9f4
prints these before failing). Now, once latched, the path turns away on the manoeuvre of
largest clearance, then holds on a loiter circle clear of every known mine by R_avoid +
plan_margin (docs/guidance_sonar.md, ALL_STOP). Closed loop through the offline engine (plant,
sonar, localization, autopilot), vehicle positions against the true mines.

Tolerances (measured, docs/guidance_sonar.md): the latch happens inside R_avoid / 2 with the
mine closing, so some loss of range is unavoidable within |kappa| <= kappa_max and |dkappa/ds|
<= its limit: the grid cases keep >= 2.16 m (improved) and 1.53 m (cottle1993) after latching
at 3.02 / 3.04 m; with the mine 3.17 m dead ahead the curvature needs 3.05 m of travel to reach
kappa_max, and the vehicle passes 0.21 m from the mine (was 1.4 mm). Bounds below are these
minus 0.1-0.2 m; afterwards the vehicle never comes back inside R_avoid + plan_margin - 0.1 m.
"""
from __future__ import annotations

import numpy as np
import pytest

from auv_bringup.engine.offline import run_offline
from auv_bringup.analysis.mission_record import ReferenceMode
from auv_bringup.scenario.loader import scenario_from_dict
from auv_common.units import ft

R_AVOID = ft(20.0)
CLEAR = R_AVOID + ft(3.0)  # R_avoid + plan_margin (defaults)


def _grid(mode: str) -> dict[str, object]:
    s = 33.3
    return {'name': 'all_stop_grid', 'duration_s': 150.0, 'guidance': {
        'mode': 'track', 'start': {'x_m': ft(-50), 'y_m': ft(-50), 'theta_rad': np.pi / 4},
        'speed_m_s': ft(2), 'avoidance': {'mode': mode},
        'track': {'waypoints': [[ft(-50), ft(-50)], [ft(50), ft(50)]],
                  'reached_radius_m': ft(5)}},
        'minefield': {'grid': {'origin': [ft(-s), ft(-s)], 'spacing': ft(s), 'rows': 3,
                               'cols': 3}}}


def _ahead(mode: str) -> dict[str, object]:
    return {'name': 'all_stop_ahead', 'duration_s': 150.0, 'guidance': {
        'mode': 'track', 'start': {'x_m': 0.0, 'y_m': 0.0, 'theta_rad': 0.0},
        'speed_m_s': ft(2), 'avoidance': {'mode': mode},
        'track': {'waypoints': [[0.0, 0.0], [60.0, 0.0]], 'reached_radius_m': ft(5)}},
        'minefield': {'mines': [{'x': 3.17, 'y': 0.0}]}}


# docs/guidance_sonar.md (ALL_STOP table), per case: the latch (s, m from the nearest mine),
# the closest approach after it (m), when the range reaches R_avoid + margin (s) and the least
# range from then on (m); quoted to 0.1 s and 0.01 m, so asserted within half of that.
QUOTED = {(_grid, 'improved'): (7.1, 3.02, 2.16, 40.6, 7.02),
          (_grid, 'cottle1993'): (6.9, 3.04, 1.53, 45.6, 7.02),
          (_ahead, 'improved'): (0.3, 2.99, 0.21, 31.1, 7.02),
          (_ahead, 'cottle1993'): (0.3, 2.99, 0.21, 31.1, 7.02)}


@pytest.mark.parametrize(('case', 'mode'), list(QUOTED))
def test_all_stop_holds_clear_instead_of_coasting(case, mode: str) -> None:  # type: ignore[no-untyped-def]
    latch_s, latch_m, min_after_m, clear_s, then_m = QUOTED[(case, mode)]
    sc = scenario_from_dict(case(mode))
    r = run_offline(sc)
    mines = np.asarray(sc.minefield.positions_m)
    x, y = np.asarray(r.x_m), np.asarray(r.y_m)
    rng = np.min(np.hypot(x[:, None] - mines[None, :, 0], y[:, None] - mines[None, :, 1]),
                 axis=1)
    stop = np.flatnonzero(np.asarray(r.mode) == ReferenceMode.ALL_STOP)
    assert len(stop) > 0
    k = int(stop[0])
    after = rng[k:]
    print(f'{sc.name} {mode}: latch t={r.t_s[k]:.1f} s at {rng[k]:.3f} m, min after '
          f'{after.min():.3f} m, end {after[-1]:.2f} m')  # before the asserts
    assert r.t_s[k] == pytest.approx(latch_s, abs=0.05)  # latched early
    assert rng[k] == pytest.approx(latch_m, abs=0.005)
    assert np.all(np.asarray(r.mode)[k:-1] == ReferenceMode.ALL_STOP)  # latched to the end
    # steerage way: the reference keeps the slow speed (0.1 U, at least 1 ft/s), never zero
    ref_speed = np.asarray(r.ref_speed_m_s)[k:-1]
    assert np.all(ref_speed > 0.0)
    assert ref_speed[-1] == pytest.approx(ft(1.0))
    assert after.min() == pytest.approx(min_after_m, abs=0.005)
    assert after.min() <= rng[k]  # (the bound is not vacuous: the turn does lose range)
    # it does not go on towards the mine: it leaves to clear water and stays there
    out = np.flatnonzero(after >= CLEAR)
    assert len(out) > 0
    assert r.t_s[k + out[0]] == pytest.approx(clear_s, abs=0.05)
    assert after[out[0]:].min() >= CLEAR - 0.1
    assert after[out[0]:].min() == pytest.approx(then_m, abs=0.005)
    assert after[-1] > rng[k] + 5.0
