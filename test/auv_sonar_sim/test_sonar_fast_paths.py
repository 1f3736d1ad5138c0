"""The sonar's and the localizer's fast paths give numpy's floats bit for bit.

The localizer's 2x2 Kalman algebra runs in floats (auv_sonar_sim.kalman2) and the sonar's
per-mine selection in a numba kernel; both must reproduce, bit for bit, what the numpy
formulation they replaced computes (the oracles below are that formulation, verbatim), on
random general, covariance-like, diagonal and signed-zero inputs, and the random stream must
stay the same.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from auv_sonar_sim import kalman2 as k2
from auv_sonar_sim import sonar as sonar_mod
from auv_sonar_sim.localization import _inv
from auv_sonar_sim.minefield import Minefield
from auv_sonar_sim.sonar import Sonar, SonarParams

N = 4000  # random cases per check (the development check ran 400 000, see docs/performance.md)


def _bits(values: object) -> bytes:
    return np.asarray(values, dtype=np.float64).tobytes()


def _matrix(rng: np.random.Generator, kind: int) -> np.ndarray:
    if kind == 0:  # general, over 12 decades
        return rng.standard_normal((2, 2)) * 10.0 ** rng.uniform(-6, 6)
    if kind == 1:  # covariance-like
        a = rng.standard_normal((2, 2)) * 10.0 ** rng.uniform(-4, 4)
        return a @ a.T + 1e-4 * np.eye(2)
    if kind == 2:  # diagonal (the noise-free filter's)
        v = 10.0 ** rng.uniform(-8, 3)
        return np.diag([v, v if rng.random() < 0.5 else 10.0 ** rng.uniform(-8, 3)])
    m = rng.standard_normal((2, 2))  # signed zeros
    for _ in range(2):
        m[rng.integers(2), rng.integers(2)] = rng.choice([0.0, -0.0])
    return m


def _numpy_kalman(x: np.ndarray, p: np.ndarray, z: np.ndarray, rz: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The filter update as numpy arrays (the formulation kalman2 replaces)."""
    gain = p @ _inv(p + rz)
    x = x + gain @ (z - x)
    q = (np.eye(2) - gain) @ p
    return x, 0.5 * (q + q.T)


def test_inverse_products_and_gemv_are_numpys() -> None:
    rng = np.random.default_rng(10)
    for _ in range(N):
        a, b = _matrix(rng, int(rng.integers(4))), _matrix(rng, int(rng.integers(4)))
        ta, tb = tuple(a.ravel().tolist()), tuple(b.ravel().tolist())
        assert _bits(k2.matmul2(ta, tb)) == (a @ b).tobytes()
        assert _bits(k2.matmul2_t(ta, tb)) == (a @ b.T).tobytes()
        v = rng.standard_normal(2) * 10.0 ** rng.uniform(-6, 6)
        v[rng.integers(2)] *= rng.choice([1.0, 0.0, -0.0])
        gemv = (k2._dot2(ta[1], v[1], ta[0], v[0]), k2._dot2(ta[3], v[1], ta[2], v[0]))
        assert _bits(gemv) == (a @ v).tobytes()
        try:
            ref = _inv(a)
        except np.linalg.LinAlgError:
            with pytest.raises(np.linalg.LinAlgError):
                k2._inv2(ta)
            continue
        assert _bits(k2._inv2(ta)) == ref.tobytes()
    for singular in ((0.0, 0.0, 0.0, 0.0), (1.0, 2.0, 2.0, 4.0)):
        with pytest.raises(np.linalg.LinAlgError):
            k2._inv2(singular)


def test_fma_is_fused() -> None:
    """The fused multiply-add rounds once (0.1 * 10 - 1 is 2^-54 fused, 0 unfused)."""
    assert k2._fma(0.1, 10.0, -1.0) == 2.0 ** -54
    assert k2._fma(0.0, 5.0, -0.0) == 0.0 and math.copysign(1.0, k2._fma(-0.0, 5.0, -0.0)) < 0
    assert k2._fma_exact(0.1, 10.0, -1.0) == 2.0 ** -54


@pytest.mark.parametrize('noisy', [False, True])
def test_kalman_sequences_are_numpys(noisy: bool) -> None:
    """50-update tracks from one position with noisy or noise-free (diagonal) covariances."""
    rng = np.random.default_rng(11 + noisy)
    for _ in range(N // 50):
        f = 1e-4
        x = rng.uniform(-20, 20, 2)
        p = _matrix(rng, 1) if noisy else f * np.eye(2)
        xs, ps = tuple(x.tolist()), tuple(p.ravel().tolist())
        for _ in range(50):
            z = x + (rng.standard_normal(2) * 0.3 if noisy else rng.choice([0.0, 1e-15], 2))
            rz = _matrix(rng, 1) if noisy else f * np.eye(2)
            x, p = _numpy_kalman(x, p, z, rz)
            xs, ps = k2.kalman_update(xs, ps, tuple(z.tolist()), tuple(rz.ravel().tolist()))
            assert _bits(xs) == x.tobytes()
            assert _bits(ps) == np.ascontiguousarray(p).tobytes()


def test_diagonal_fast_path_edge_cases() -> None:
    """Signed-zero off-diagonals, z = x, signed-zero positions, underflowing gains."""
    rng = np.random.default_rng(12)
    taken = 0
    for _ in range(N):
        def sz() -> float:
            return float(rng.choice([0.0, -0.0]))
        p00 = float(10.0 ** rng.uniform(-12, 2))
        p11 = p00 if rng.random() < 0.5 else float(10.0 ** rng.uniform(-12, 2))
        f = float(10.0 ** rng.uniform(-8, 0))
        p = (p00, sz(), sz(), p11)
        rz = (f, sz(), sz(), f if rng.random() < 0.5 else float(10.0 ** rng.uniform(-8, 0)))
        x = tuple(float(v) for v in rng.uniform(-20, 20, 2))
        u = rng.random()
        if u < 0.3:
            z = x
        elif u < 0.45:
            x, z = (sz(), sz()), (sz(), sz())
        elif u < 0.6:
            z = (x[0] + float(rng.choice([1.0, -1.0])) * 1e-300, x[1])
        else:
            z = tuple(float(v) for v in rng.uniform(-20, 20, 2))
        xr, pr = _numpy_kalman(np.array(x), np.array(p).reshape(2, 2), np.array(z),
                               np.array(rz).reshape(2, 2))
        taken += k2.kalman_update_diagonal(x, p00, p11, z, p00 + rz[0], p11 + rz[3]) is not None
        xs, ps = k2.kalman_update(x, p, z, rz)
        assert _bits(xs) == xr.tobytes() and _bits(ps) == np.ascontiguousarray(pr).tobytes()
    assert taken > N // 2  # the fast path is the one exercised
    # an underflowing K nu: numpy's fused sum gives x1 = -0 + (+0) = +0, the bare product -0
    x, z, p = (1.0, -0.0), (1.0, -5e-324), (1e-4, 0.0, 0.0, 1e-4)
    xr, _ = _numpy_kalman(np.array(x), np.array(p).reshape(2, 2), np.array(z),
                          np.array(p).reshape(2, 2))
    assert _bits(k2.kalman_update(x, p, z, p)[0]) == xr.tobytes()
    assert math.copysign(1.0, xr[1]) > 0.0


def _numpy_scan(son: Sonar, prev: list[float], first: bool, x: float, y: float, psi: float,
                rng: np.random.Generator) -> tuple[list[tuple[float, float]], list[float]]:
    """Sonar.scan as numpy arrays (the formulation the kernel replaces), on its own stream."""
    p, pos = son.params, son.minefield.positions_m
    dx, dy = pos[:, 0] - x, pos[:, 1] - y
    r, angle = np.hypot(dx, dy).tolist(), np.arctan2(dy, dx).tolist()
    u = rng.random(len(r)).tolist()
    rr: list[float] = []
    bb: list[float] = []
    for i, ri in enumerate(r):
        if ri <= p.range_max_m and (not p.closing_only or (not first and ri < prev[i])) \
                and u[i] < p.detection_probability:
            bi = (angle[i] - psi + math.pi) % (2.0 * math.pi) - math.pi
            if abs(bi) <= 0.5 * p.fov_rad:
                rr.append(ri)
                bb.append(bi)
    if rr:
        rr = [v + p.range_noise_std_m * z for v, z in
              zip(rr, rng.standard_normal(len(rr)).tolist(), strict=True)]
        bb = [v + p.bearing_noise_std_rad * z for v, z in
              zip(bb, rng.standard_normal(len(bb)).tolist(), strict=True)]
    n_fa = int(rng.poisson(p.false_alarm_rate_per_scan)) if p.false_alarm_rate_per_scan else 0
    if n_fa:
        rr += (p.range_max_m * np.sqrt(rng.random(n_fa))).tolist()
        bb += ((rng.random(n_fa) - 0.5) * p.fov_rad).tolist()
    rr = [v if v > 0.0 else 0.0 for v in rr]
    bb = [(v + math.pi) % (2.0 * math.pi) - math.pi for v in bb]
    order = sorted(range(len(bb)), key=bb.__getitem__)
    return [(rr[i], bb[i]) for i in order], r


@pytest.mark.parametrize('compiled', [False, True])
def test_scan_is_the_numpy_scan(compiled: bool) -> None:
    """Random fields, fields of view, noise, detection probability, clutter, closing or not:
    the same contacts bit for bit and the same random stream, compiled and interpreted."""
    from auv_common.jit import JIT_AVAILABLE, enable_jit
    if compiled:
        assert JIT_AVAILABLE and enable_jit()
    rng = np.random.default_rng(13)
    for trial in range(40 if compiled else 12):
        n = int(rng.integers(0, 20))
        mf = Minefield.explicit(rng.uniform(-30, 30, (n, 2)).tolist() if n else [])
        noisy = trial % 2 == 1
        params = SonarParams(
            range_max_m=float(rng.uniform(5, 40)), closing_only=bool(trial % 3),
            fov_rad=float(rng.choice([2 * math.pi, rng.uniform(0.3, 6.2)])),
            range_noise_std_m=float(rng.uniform(0, 0.5)) * noisy,
            bearing_noise_std_rad=float(rng.uniform(0, 0.05)) * noisy,
            detection_probability=float(rng.choice([1.0, rng.uniform(0.3, 1)])),
            false_alarm_rate_per_scan=float(rng.choice([0.0, rng.uniform(0, 2)])),
            seed=trial)
        son, ref_rng = Sonar(mf, params), np.random.default_rng(trial)
        prev, first = [math.inf] * n, True
        x, y, psi = (float(v) for v in rng.uniform(-30, 30, 3))
        for _ in range(60):
            want, prev = _numpy_scan(son, prev, first, x, y, psi, ref_rng)
            got = [(d.range_m, d.bearing_rad) for d in son.scan(x, y, psi)]
            first = False
            assert _bits(got) == _bits(want) and all(type(v) is float for c in got for v in c)
            assert son._rng.bit_generator.state == ref_rng.bit_generator.state
            x, y = x + float(rng.uniform(-1, 1)), y + float(rng.uniform(-1, 1))
            psi += float(rng.uniform(-0.5, 0.5))
    if compiled:
        assert type(sonar_mod._in_range).__name__ == 'CPUDispatcher'


def test_one_call_of_2k_normals_is_two_calls_of_k() -> None:
    """The scan draws its range and bearing noise in one call (the stream is the same)."""
    for seed in range(50):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        k = seed % 7 + 1
        two = np.concatenate([a.standard_normal(k), a.standard_normal(k)])
        assert two.tobytes() == b.standard_normal(2 * k).tobytes()
        assert a.bit_generator.state == b.bit_generator.state
