"""Mine localization: association, Kalman fusion, covariance consistency, reporting."""
from __future__ import annotations

import math

import numpy as np
import pytest

from auv_sonar_sim.errors import SonarSimError
from auv_sonar_sim.localization import (GateMode, LocalizationParams, MineLocalizer,
                                        estimates_xy, localization_errors)
from auv_sonar_sim.minefield import Minefield
from auv_sonar_sim.sonar import Detection, Sonar, SonarParams


def _contact(mine: np.ndarray, x: float, y: float, psi: float, rng: np.random.Generator,
             sr: float, sb: float) -> Detection:
    dx, dy = mine[0] - x, mine[1] - y
    b = math.atan2(dy, dx) - psi
    return Detection(math.hypot(dx, dy) + sr * rng.standard_normal(),
                     b + sb * rng.standard_normal())


def test_noise_free_exact() -> None:
    """Noise-free contacts from many poses give the true position (float rounding only)."""
    mine = np.array([12.0, -5.0])
    loc = MineLocalizer()
    rng = np.random.default_rng(0)
    for i in range(40):
        x, y, psi = -10.0 + 0.5 * i, 3.0 - 0.2 * i, 0.1 * i
        loc.update([_contact(mine, x, y, psi, rng, 0.0, 0.0)], x, y, psi)
    (e,) = loc.estimates
    assert (e.x_m, e.y_m) == pytest.approx(tuple(mine), abs=1e-9)
    assert e.detection_count == 40


def test_error_shrinks_and_covariance_is_consistent() -> None:
    """300 seeded trials: RMS error after 50 contacts < 0.3 x after 1 (1/sqrt(50) = 0.14 for
    equal geometry); mean NEES e^T P^-1 e within 2 +- 0.5 (chi-square 2 dof, +-4 sigma)."""
    sr, sb = 0.15, math.radians(1.0)
    p = LocalizationParams(range_noise_std_m=sr, bearing_noise_std_rad=sb)
    e1, e50, nees = [], [], []
    for trial in range(300):
        rng = np.random.default_rng(trial)
        mine = rng.uniform(-5.0, 5.0, 2)
        loc = MineLocalizer(p)
        for i in range(50):
            x, y = -15.0 + 0.3 * i, -3.0
            loc.update([_contact(mine, x, y, 0.0, rng, sr, sb)], x, y, 0.0)
            if i == 0:
                e1.append(np.hypot(*(estimates_xy(loc.estimates)[0] - mine)))
        (est,) = loc.estimates
        err = np.array([est.x_m, est.y_m]) - mine
        e50.append(np.hypot(*err))
        nees.append(float(err @ np.linalg.solve(est.covariance_m2, err)))
    rms1, rms50 = np.sqrt(np.mean(np.square(e1))), np.sqrt(np.mean(np.square(e50)))
    print(f'localization RMS error: 1 contact {rms1:.3f} m, 50 contacts {rms50:.3f} m, '
          f'mean NEES {np.mean(nees):.2f}')
    assert rms50 < 0.3 * rms1
    assert np.mean(nees) == pytest.approx(2.0, abs=0.5)


def test_association_two_close_mines_and_gate() -> None:
    """Two mines 5 m apart, gate 2 m: two tracks, each fed by its own contacts only."""
    mines = np.array([[10.0, 0.0], [10.0, 5.0]])
    loc = MineLocalizer(LocalizationParams(gate_m=2.0))
    rng = np.random.default_rng(1)
    for i in range(30):
        x = 0.2 * i
        loc.update([_contact(m, x, 2.0, 0.0, rng, 0.0, 0.0) for m in mines], x, 2.0, 0.0)
    assert len(loc.estimates) == 2
    assert [e.detection_count for e in loc.estimates] == [30, 30]
    np.testing.assert_allclose(np.sort(localization_errors(loc.estimates,
                                                           Minefield.explicit(mines))), 0.0,
                               atol=1e-9)


def test_clutter_filtered_by_min_detections() -> None:
    """Single false contacts open tracks but are not reported with min_detections = 3."""
    loc = MineLocalizer(LocalizationParams(min_detections_to_report=3))
    rng = np.random.default_rng(2)
    mine = np.array([8.0, 8.0])
    for _ in range(10):
        clutter = Detection(rng.uniform(5, 15), rng.uniform(-math.pi, math.pi))
        loc.update([_contact(mine, 0.0, 0.0, 0.0, rng, 0.0, 0.0), clutter], 0.0, 0.0, 0.0)
    assert len(loc.estimates) == 1 and loc.estimates[0].detection_count == 10


def test_mahalanobis_gate_rejects_outlier() -> None:
    """Mahalanobis gate: a contact 1 m off a 1-cm track opens a new track (Euclidean: fuses)."""
    for mode, n_tracks in ((GateMode.EUCLIDEAN, 1), (GateMode.MAHALANOBIS, 2)):
        loc = MineLocalizer(LocalizationParams(gate_mode=mode, gate_m=3.0))
        for _ in range(5):
            loc.update([Detection(10.0, 0.0)], 0.0, 0.0, 0.0)
        loc.update([Detection(11.0, 0.0)], 0.0, 0.0, 0.0)
        assert len(loc.estimates) == n_tracks


def test_sonar_to_localizer_pass() -> None:
    """A straight pass with a noisy sonar localizes each mine within 3 sigma of its cov."""
    mf = Minefield.explicit([[0.0, 6.0], [10.0, -8.0], [25.0, 3.0]])
    sp = SonarParams(range_noise_std_m=0.1, bearing_noise_std_rad=math.radians(0.5), seed=4)
    son = Sonar(mf, sp)
    loc = MineLocalizer(LocalizationParams(range_noise_std_m=0.1,
                                           bearing_noise_std_rad=math.radians(0.5)))
    for i in range(600):
        x = -20.0 + 0.1 * i
        loc.update(son.scan(x, 0.0, 0.0), x, 0.0, 0.0)
    assert len(loc.estimates) == 3
    for e in loc.estimates:
        k = int(np.argmin(np.hypot(*(mf.positions_m - [e.x_m, e.y_m]).T)))
        err = np.array([e.x_m, e.y_m]) - mf.positions_m[k]
        assert float(err @ np.linalg.solve(e.covariance_m2, err)) < 13.8  # chi2(2) p=0.001


def test_errors_helper_and_validation() -> None:
    """localization_errors: nearest-estimate distance per true mine, inf without estimates."""
    mf = Minefield.explicit([[0.0, 0.0], [10.0, 0.0]])
    assert np.all(np.isinf(localization_errors([], mf)))
    loc = MineLocalizer()
    loc.update([Detection(3.0, 0.0)], 0.0, 4.0, 0.0)  # estimate at (3, 4)
    np.testing.assert_allclose(localization_errors(loc.estimates, mf),
                               [5.0, math.hypot(7.0, 4.0)], atol=1e-12)
    with pytest.raises(SonarSimError, match='min_detections_to_report'):
        LocalizationParams(min_detections_to_report=0)
    with pytest.raises(SonarSimError, match='gate_m'):
        LocalizationParams(gate_m=0.0)


def test_mahalanobis_gate_is_the_exact_chi_square_test() -> None:
    """The gate's ``nu^T (P + Rz)^-1 nu`` (kalman2, fixed-order floats) decides as the exact
    rational value does against ``gate_chi2``, for noisy contacts on noisy tracks (cases within
    1e-9 relative of the threshold, where the last bits may decide, are left out)."""
    from fractions import Fraction
    rng = np.random.default_rng(7)
    params = LocalizationParams(range_noise_std_m=0.2, bearing_noise_std_rad=0.02,
                                gate_mode=GateMode.MAHALANOBIS, gate_m=50.0)
    decided = {True: 0, False: 0}
    for _ in range(300):
        loc = MineLocalizer(params)
        mine = rng.uniform(-30, 30, 2)
        for _ in range(int(rng.integers(1, 6))):
            loc.update([_contact(mine, 0.0, 0.0, 0.0, rng, 0.2, 0.02)], 0.0, 0.0, 0.0)
        tr = loc._tracks[0]
        z, rz = loc._measure(float(np.hypot(*mine)) + float(rng.normal(0.0, 2.0)),
                             math.atan2(mine[1], mine[0]) + float(rng.normal(0.0, 0.2)),
                             0.0, 0.0, 0.0)
        s = [Fraction(a) + Fraction(b) for a, b in zip(tr.p, rz, strict=True)]
        n0, n1 = Fraction(z[0]) - Fraction(tr.x[0]), Fraction(z[1]) - Fraction(tr.x[1])
        det = s[0] * s[3] - s[1] * s[2]
        d2 = (n0 * (s[3] * n0 - s[1] * n1) + n1 * (s[0] * n1 - s[2] * n0)) / det
        chi2 = Fraction(params.gate_chi2)
        if abs(d2 - chi2) <= chi2 / 10 ** 9:
            continue
        rejects = d2 > chi2
        assert loc._mahalanobis_rejects(tr, z, rz) is rejects
        decided[rejects] += 1
    assert decided[True] > 30 and decided[False] > 30
