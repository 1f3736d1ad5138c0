"""Simulated sonar: geometry (base_link_frd), closing-only gating, noise, determinism."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auv_sonar_sim.errors import SonarSimError
from auv_sonar_sim.minefield import Minefield
from auv_sonar_sim.sonar import Detection, Sonar, SonarParams

TOL = 1e-12  # float geometry


def test_range_bearing_geometry() -> None:
    """Heading north, mine to the north-east: bearing +45 deg (starboard); west: -90 deg."""
    mf = Minefield.explicit([[3.0, 3.0], [0.0, -4.0]])
    son = Sonar(mf, SonarParams(closing_only=False))
    dets = son.scan(0.0, 0.0, 0.0)
    assert [(d.range_m, d.bearing_rad) for d in dets] == [
        pytest.approx((4.0, -math.pi / 2), abs=TOL), pytest.approx((math.hypot(3, 3),
                                                                    math.pi / 4), abs=TOL)]
    # heading east: the north-east mine is now at -45 deg (port)
    d = next(x for x in son.scan(0.0, 0.0, math.pi / 2) if x.range_m > 4.1)
    assert d.bearing_rad == pytest.approx(-math.pi / 4, abs=TOL)


def test_contact_reconstructs_mine_position() -> None:
    """(R cos(psi + b), R sin(psi + b)) from the vehicle is the mine (map_ned)."""
    mf = Minefield.explicit([[7.0, -2.0]])
    son = Sonar(mf, SonarParams(closing_only=False))
    x, y, psi = 1.0, 2.0, 2.7
    d = son.scan(x, y, psi)[0]
    a = psi + d.bearing_rad
    assert (x + d.range_m * math.cos(a), y + d.range_m * math.sin(a)) == \
        pytest.approx((7.0, -2.0), abs=1e-12)


def test_range_and_fov_limits() -> None:
    """Beyond range_max or outside the forward field of view: not detected."""
    mf = Minefield.explicit([[10.0, 0.0], [20.0, 0.0], [-5.0, 0.0], [0.0, 5.0]])
    son = Sonar(mf, SonarParams(range_max_m=15.0, fov_rad=math.radians(120.0),
                                closing_only=False))
    dets = son.scan(0.0, 0.0, 0.0)
    assert [round(d.range_m, 9) for d in dets] == [10.0]


def test_closing_only() -> None:
    """First scan: nothing (no previous range); approaching: detected; receding: not."""
    mf = Minefield.explicit([[10.0, 0.0]])
    son = Sonar(mf)
    assert son.scan(0.0, 0.0, 0.0) == []
    assert len(son.scan(1.0, 0.0, 0.0)) == 1
    assert son.scan(0.5, 0.0, 0.0) == []


def test_no_identity_in_contacts() -> None:
    """A contact carries only range and bearing (what a real sonar driver reports)."""
    assert [f.name for f in dataclasses.fields(Detection)] == ['range_m', 'bearing_rad']


def _stats(params: SonarParams, n: int = 4000) -> tuple[np.ndarray, np.ndarray, int]:
    mf = Minefield.explicit([[10.0, 0.0]])
    son = Sonar(mf, dataclasses.replace(params, closing_only=False))
    r, b, total = [], [], 0
    for _ in range(n):
        dets = son.scan(0.0, 0.0, 0.0)
        total += len(dets)
        r += [d.range_m for d in dets if abs(d.range_m - 10.0) < 2.0]
        b += [d.bearing_rad for d in dets if abs(d.range_m - 10.0) < 2.0]
    return np.array(r), np.array(b), total


def test_noise_statistics() -> None:
    """Noise std as configured (4000 samples: std estimate within 5 %, mean within 4 sigma)."""
    r, b, _ = _stats(SonarParams(range_noise_std_m=0.2, bearing_noise_std_rad=0.01, seed=3))
    assert r.std() == pytest.approx(0.2, rel=0.05)
    assert b.std() == pytest.approx(0.01, rel=0.05)
    assert abs(r.mean() - 10.0) < 4 * 0.2 / math.sqrt(r.size)


def test_detection_probability_and_false_alarms() -> None:
    """Pd = 0.7 -> fraction 0.7 +- 0.03 (> 4 sigma); clutter mean 0.5 per scan +- 0.05."""
    r, _, _ = _stats(SonarParams(detection_probability=0.7, seed=5))
    assert r.size / 4000 == pytest.approx(0.7, abs=0.03)
    mf = Minefield.explicit(np.zeros((0, 2)))
    son = Sonar(mf, SonarParams(false_alarm_rate_per_scan=0.5, seed=7))
    counts = [len(son.scan(0.0, 0.0, 0.0)) for _ in range(4000)]
    assert np.mean(counts) == pytest.approx(0.5, abs=0.05)
    assert all(d.range_m <= son.params.range_max_m for d in son.scan(0.0, 0.0, 0.0))


def test_deterministic_for_seed() -> None:
    """Same seed and calls -> identical contacts; another seed -> different noise."""
    mf = Minefield.random_uniform(n=15, x_range_m=(-20, 20), y_range_m=(-20, 20), seed=2)
    p = SonarParams(range_noise_std_m=0.1, bearing_noise_std_rad=0.01,
                    detection_probability=0.8, false_alarm_rate_per_scan=0.3, seed=11)

    def run(params: SonarParams) -> list[list[Detection]]:
        son = Sonar(mf, params)
        return [son.scan(0.1 * i - 10.0, 0.05 * i, 0.01 * i) for i in range(200)]

    assert run(p) == run(p)
    assert run(p) != run(dataclasses.replace(p, seed=12))


def test_validation() -> None:
    """Bad parameters raise SonarSimError naming the field."""
    with pytest.raises(SonarSimError, match='detection_probability'):
        SonarParams(detection_probability=1.5)
    with pytest.raises(SonarSimError, match='fov_rad'):
        SonarParams(fov_rad=7.0)
    with pytest.raises(SonarSimError, match='range_max_m'):
        SonarParams(range_max_m=-1.0)
