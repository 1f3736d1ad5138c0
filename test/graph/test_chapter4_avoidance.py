"""Thesis figures IV-2 .. IV-5: avoidance paths through minefields (Appendix B scenario), and
the README's closest approaches of the shipped IV-2 .. IV-5 scenario files.

Track (-50, -50) -> (50, 50) ft, U = 2 ft/s, dt = 0.1 s, k = 0.1 1/ft, |kappa| <= 0.05 1/ft,
|dk/ds| <= 0.005 1/ft^2, R_sensor = 50 ft, R_avoid = 20 ft, all in SI. The figures are not in
the text, so the grids are chosen here (docs/guidance_sonar.md): 2x2 at 25 ft and 3x3 at 20 ft
spacing centred on the track's midpoint, and 10 uniform mines in the +-50 ft box at least 25 ft
from the track's ends.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from auv_common.units import FT_TO_M, ft, to_ft
from auv_bringup.analysis.metrics import compute_metrics
from auv_bringup.engine.offline import run_offline
from auv_bringup.scenario.loader import load_scenario
from auv_guidance.avoidance import AvoidanceMode, AvoidanceParams
from auv_guidance.kinematics import KinematicsMode, PathState
from auv_guidance.path_generator import GuidanceMode, PathGenerator, PathGeneratorParams
from auv_guidance.steering import SteeringMode
from auv_guidance.waypoints import Track, Waypoint
from auv_sonar_sim.minefield import Minefield
from test.support.paths import SCENARIOS

R_AVOID = ft(20.0)


@dataclass(frozen=True)
class Run:
    min_range_m: float
    kappa_max_per_m: float
    final_cross_track_m: float
    final_mode: GuidanceMode
    kappa: np.ndarray
    ds_m: float


def _run(mines_ft: np.ndarray, *, cottle: bool = False, n: int = 2000) -> Run:
    tr = Track([Waypoint(ft(-50), ft(-50)), Waypoint(ft(50), ft(50))], speed_m_s=ft(2),
               reached_radius_m=ft(2))
    p = PathGeneratorParams()
    if cottle:
        p = PathGeneratorParams(kinematics=KinematicsMode.COTTLE1993,
                                steering=SteeringMode.LINEAR,
                                avoidance=AvoidanceParams(mode=AvoidanceMode.COTTLE1993))
    gen = PathGenerator(tr, p, start=PathState(ft(-50), ft(-50), math.pi / 4))
    mines = np.asarray(mines_ft, dtype=np.float64) * FT_TO_M
    outs = []
    for _ in range(n):
        out = gen.step(mines)
        for v in (out.reference.x_m, out.reference.y_m, out.reference.dkds_per_m2,
                  out.reference.heading_accel_rad_s2, out.reference.x_accel_m_s2):
            assert math.isfinite(v)
        outs.append(out)
        if out.mode in (GuidanceMode.FINISHED, GuidanceMode.ALL_STOP):
            break
    moving = [o for o in outs if o.mode in (GuidanceMode.TRACKING, GuidanceMode.AVOIDING)]
    kappa = np.array([o.reference.curvature_per_m for o in moving])
    return Run(min(o.nearest_mine_range_m for o in outs), float(np.max(np.abs(kappa))),
               moving[-1].cross_track_m, outs[-1].mode, kappa, ft(2) * p.dt_s)


def _report(name: str, r: Run) -> None:
    print(f'{name}: min range {to_ft(r.min_range_m):.2f} ft (R_avoid 20), kappa max '
          f'{r.kappa_max_per_m * FT_TO_M:.4f} 1/ft, final D {to_ft(r.final_cross_track_m):.2f} '
          f'ft, end {r.final_mode.value}')


def _check_limits(r: Run) -> None:
    p = PathGeneratorParams()
    assert r.kappa_max_per_m <= p.kappa_max_per_m + 1e-12
    assert np.max(np.abs(np.diff(r.kappa))) <= p.dkds_max_per_m2 * r.ds_m + 1e-12


def test_iv2_single_mine_on_track() -> None:
    """IV-2: never inside R_avoid (27.4 ft quoted), returns to the track (final cross-track
    -1.41 ft quoted), kappa continuous and limited."""
    r = _run(np.array([[0.0, 0.0]]))
    _report('IV-2', r)
    assert r.final_mode is GuidanceMode.FINISHED
    assert r.min_range_m > R_AVOID
    assert to_ft(r.min_range_m) == pytest.approx(27.4, abs=0.05)
    _check_limits(r)
    # ~70 ft = 7/k after CPA: the triple-pole return leaves well under 1.5 ft
    assert to_ft(r.final_cross_track_m) == pytest.approx(-1.41, abs=0.005)


def test_iv2_cottle1993_variant() -> None:
    """Appendix B formula, kinematics and linear IV-13 on IV-2: also clear of R_avoid (26.4 ft
    quoted, final cross-track -0.89 ft)."""
    r = _run(np.array([[0.0, 0.0]]), cottle=True)
    _report('IV-2 cottle1993', r)
    assert r.min_range_m > R_AVOID
    assert to_ft(r.min_range_m) == pytest.approx(26.4, abs=0.05)
    assert to_ft(r.final_cross_track_m) == pytest.approx(-0.89, abs=0.005)


def test_iv3_four_mines() -> None:
    """IV-3: 2x2 grid, 25 ft spacing: clear of R_avoid (27.4 ft quoted)."""
    h = 12.5
    r = _run(np.array([[-h, -h], [-h, h], [h, -h], [h, h]]))
    _report('IV-3', r)
    assert r.final_mode is GuidanceMode.FINISHED
    assert r.min_range_m > R_AVOID
    assert to_ft(r.min_range_m) == pytest.approx(27.4, abs=0.05)
    _check_limits(r)


def test_iv4_nine_mines() -> None:
    """IV-4: 3x3 grid, 20 ft spacing: clear of R_avoid (22.3 ft quoted)."""
    r = _run(np.array([[a, b] for a in (-20.0, 0.0, 20.0) for b in (-20.0, 0.0, 20.0)]))
    _report('IV-4', r)
    assert r.final_mode is GuidanceMode.FINISHED
    assert r.min_range_m > R_AVOID
    assert to_ft(r.min_range_m) == pytest.approx(22.3, abs=0.05)
    _check_limits(r)


# IV-5 per seed, default modes: closest range to a mine (ft) and how the run ends, as quoted
# in docs/guidance_sonar.md ("Measured numbers"; one decimal, so +-0.05 ft).
IV5_QUOTED = {0: (29.0, GuidanceMode.FINISHED), 1: (10.0, GuidanceMode.ALL_STOP),
              2: (15.5, GuidanceMode.FINISHED), 3: (15.5, GuidanceMode.FINISHED),
              4: (17.9, GuidanceMode.FINISHED), 5: (9.9, GuidanceMode.ALL_STOP)}


@pytest.mark.parametrize('seed', sorted(IV5_QUOTED))
def test_iv5_ten_random_mines(seed: int) -> None:
    """IV-5: finite; ends and keeps the range quoted for the seed (ALL_STOP where quoted with
    `*`), and never closer than all_stop_range - one step."""
    mf = Minefield.random_uniform(n=10, x_range_m=(ft(-50), ft(50)),
                                  y_range_m=(ft(-50), ft(50)), seed=seed, clearance_m=ft(25),
                                  keep_clear=[[ft(-50), ft(-50)], [ft(50), ft(50)]])
    r = _run(mf.positions_m / FT_TO_M)
    _report(f'IV-5 seed {seed}', r)
    range_ft, mode = IV5_QUOTED[seed]
    assert r.final_mode is mode
    assert to_ft(r.min_range_m) == pytest.approx(range_ft, abs=0.05)
    assert r.min_range_m >= PathGeneratorParams().all_stop_range_m - r.ds_m
    _check_limits(r)


# The README's figure table: the scenario files through auv-sim's engine, closest approach of
# the path to a mine in ft (one decimal quoted, so +-0.05 ft), R_avoid 20 ft.
README_CLOSEST_FT = {'IV-2_single_mine.yaml': 27.4, 'IV-3_four_mines.yaml': 27.4,
                     'IV-4_nine_mines.yaml': 22.1, 'IV-5_ten_random_mines.yaml': 22.9}


@pytest.mark.parametrize('name', sorted(README_CLOSEST_FT))
def test_scenario_files_keep_the_quoted_closest_approach(name: str) -> None:
    """IV-2..IV-5 as shipped: a success, the vehicle never inside R_avoid, and the path's
    closest approach as the README quotes it."""
    sc = load_scenario(SCENARIOS / name)
    m = compute_metrics(run_offline(sc))
    assert m['outcome'] == 'success'
    assert m['avoid_range_m'] == pytest.approx(ft(20.0))
    assert not m['avoid_range_violated'] and not m['avoid_range_violated_vehicle']
    assert to_ft(m['min_mine_range_path_m']) == pytest.approx(README_CLOSEST_FT[name], abs=0.05)
