"""Avoidance term delKa (thesis IV-23, IV-24, SENSOR_M.M) with the errata fixed."""
from __future__ import annotations

import math

import numpy as np
import pytest

from auv_common.units import FT_TO_M, ft
from auv_guidance.avoidance import AvoidanceMode, AvoidanceParams, avoidance_dkds
from auv_guidance.errors import GuidanceError

P = AvoidanceParams()
COTTLE = AvoidanceParams(mode=AvoidanceMode.COTTLE1993)


def _iv24(r: float, b: float, p: AvoidanceParams) -> float:
    """IV-24 with the repulsive sign, per mine (valid between R_avoid and R_sensor)."""
    return -((p.sensor_range_m - r) / (r - p.avoid_range_m)) * (1 - abs(b) / (math.pi / 2)) \
        * math.copysign(1.0, b) * p.k_scale_per_m2


def test_repulsive_sign_and_formula() -> None:
    """Starboard mine -> dk/ds < 0 (turn to port), port -> > 0; equals IV-24 (repulsive)."""
    for r, b in ((10.0, 0.4), (12.0, -1.0), (7.0, 0.05)):
        val = avoidance_dkds([r], [b], P)
        assert val == pytest.approx(_iv24(r, b, P), rel=1e-12)
        assert math.copysign(1.0, val) == -math.copysign(1.0, b)


def test_zero_bearing_turns_port() -> None:
    """BRG = 0 exactly: defined turn to port (Appendix B gives NaN)."""
    assert avoidance_dkds([10.0], [0.0], P) < 0.0
    assert math.isfinite(avoidance_dkds([10.0, 9.0], [0.0, 0.0], COTTLE))


def test_finite_and_repulsive_at_and_inside_r_avoid() -> None:
    """At R_avoid, inside it and at R = 0 the term is finite, saturated and still repulsive."""
    sat = -P.range_factor_max * P.k_scale_per_m2 * (1 - 0.3 / (math.pi / 2))
    for r in (P.avoid_range_m + P.saturation_margin_m, P.avoid_range_m, 1.0, 0.0):
        assert avoidance_dkds([r], [0.3], P) == pytest.approx(sat, rel=1e-12)
    for r in (P.avoid_range_m, 0.5 * P.avoid_range_m):
        assert math.isfinite(avoidance_dkds([r], [0.3], COTTLE))


def test_monotonic_in_range() -> None:
    """|delKa| grows as the mine approaches from R_sensor to the saturation range."""
    r = np.linspace(P.sensor_range_m, P.avoid_range_m + P.saturation_margin_m, 50)
    vals = np.array([abs(avoidance_dkds([ri], [0.2], P)) for ri in r])
    assert vals[0] == pytest.approx(0.0, abs=1e-15)
    assert np.all(np.diff(vals) > 0.0)


def test_behind_beam_and_beyond_range_do_not_attract() -> None:
    """|BRG| >= 90 deg or R > R_sensor give 0 (printed IV-24 turns negative behind the beam)."""
    for b in (math.pi / 2, 2.0, -2.5, math.pi):
        assert avoidance_dkds([8.0], [b], P) == 0.0
    assert avoidance_dkds([P.sensor_range_m + 1.0], [0.3], P) == 0.0
    assert avoidance_dkds([8.0], [2.0], COTTLE) > 0.0  # Appendix B: attraction, as printed


def test_per_mine_sign_vs_appendix_b_common_sign() -> None:
    """Two mines: IMPROVED sums per-mine signs; COTTLE1993 is MATLAB's (a b')/(b b')."""
    r, b = np.array([9.0, 11.0]), np.array([0.2, -0.5])
    expect = sum(_iv24(ri, bi, P) for ri, bi in zip(r, b, strict=False))
    assert avoidance_dkds(r, b, P) == pytest.approx(expect, rel=1e-12)
    rf = np.abs((P.sensor_range_m - r) / (r - P.avoid_range_m))
    a = rf * (1 - np.abs(b) * 2 / math.pi) * np.abs(b)
    matlab = -float(a @ b / (b @ b)) * P.k_scale_per_m2
    assert avoidance_dkds(r, b, COTTLE) == pytest.approx(matlab, rel=1e-12)
    assert avoidance_dkds(r, b, COTTLE) != pytest.approx(expect, rel=1e-3)
    # symmetric pair: per-mine signs cancel
    assert avoidance_dkds([9.0, 9.0], [0.3, -0.3], P) == pytest.approx(0.0, abs=1e-15)


def test_feet_and_si_agree() -> None:
    """delKa in 1/ft^2 with thesis numbers equals the SI value times FT_TO_M^2."""
    p_ft = AvoidanceParams(sensor_range_m=50.0, avoid_range_m=20.0, k_scale_per_m2=0.05,
                           saturation_margin_m=1.0)
    for r_ft, b in ((35.0, 0.3), (22.0, -1.2), (10.0, 0.1)):
        si = avoidance_dkds([ft(r_ft)], [b], P)
        assert si * FT_TO_M ** 2 == pytest.approx(avoidance_dkds([r_ft], [b], p_ft), rel=1e-12)


def test_empty_and_validation() -> None:
    """No mines -> 0; bad parameters raise GuidanceError naming the field."""
    assert avoidance_dkds([], [], P) == 0.0
    with pytest.raises(GuidanceError, match='sensor_range_m'):
        AvoidanceParams(sensor_range_m=5.0, avoid_range_m=6.0)
    with pytest.raises(GuidanceError, match='ranges_m'):
        avoidance_dkds([1.0, 2.0], [0.1], P)


def test_improved_term_sums_like_numpy() -> None:
    """The IMPROVED term in float math sums in numpy's order: the value of the array formula
    (range factor x bearing factor x sign, np.sum), bit for bit, for 0..300 mines."""
    rng = np.random.default_rng(5)
    r_sat = P.avoid_range_m + P.saturation_margin_m
    for n in [*range(20), 31, 127, 128, 129, 300]:
        for _ in range(20):
            r = rng.uniform(0.0, 1.2 * P.sensor_range_m, n)
            b = rng.uniform(-math.pi, math.pi, n)
            b[rng.random(n) < 0.1] = 0.0
            rr = np.maximum(r, r_sat)
            rf = np.clip((P.sensor_range_m - rr) / (rr - P.avoid_range_m), 0.0,
                         P.range_factor_max)
            bf = np.maximum(1.0 - np.abs(b) / (0.5 * math.pi), 0.0)
            expected = float(-P.k_scale_per_m2 * np.sum(rf * bf * np.where(b >= 0.0, 1.0, -1.0))
                             ) if n else 0.0  # (no mine: 0.0, not -0.0)
            got = avoidance_dkds(r, b, P)
            assert got == expected and math.copysign(1.0, got) == math.copysign(1.0, expected)
