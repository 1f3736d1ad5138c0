"""The localizer's 2x2 algebra against exact arithmetic; the sonar's fast path against numpy.

The localizer's 2x2 Kalman algebra runs in explicit fixed-order floats
(auv_sonar_sim.kalman2, no BLAS or LAPACK): its products, inverse, Mahalanobis form and
filter update are checked against the same formulas in exact rational arithmetic
(``fractions.Fraction``) on random general, covariance-like, diagonal and signed-zero
inputs, within the textbook rounding-error bounds stated at each test (u = 2^-53, the unit
roundoff). The sonar's per-mine selection runs in a numba kernel and must reproduce, bit for
bit, the numpy formulation it replaced (the oracle below, verbatim; numpy's ``hypot`` and
``arctan2`` and the generator, no BLAS), compiled and interpreted, with the same random stream.
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from auv_sonar_sim import kalman2 as k2
from auv_sonar_sim import sonar as sonar_mod
from auv_sonar_sim.minefield import Minefield
from auv_sonar_sim.sonar import Sonar, SonarParams

N = 4000  # random cases per check
U = 2.0 ** -53  # unit roundoff of float64
Exact = tuple[Fraction, Fraction, Fraction, Fraction]


def _bits(values: object) -> bytes:
    return np.asarray(values, dtype=np.float64).tobytes()


def _matrix(rng: np.random.Generator, kind: int) -> k2.Mat2:
    if kind == 0:  # general, over 12 decades
        m = rng.standard_normal(4) * 10.0 ** rng.uniform(-6, 6)
    elif kind == 1:  # covariance-like: a a^T + 1e-4 I (2x2 products written out)
        a = rng.standard_normal(4) * 10.0 ** rng.uniform(-4, 4)
        m = np.array([a[0] * a[0] + a[1] * a[1] + 1e-4, a[0] * a[2] + a[1] * a[3],
                      a[0] * a[2] + a[1] * a[3], a[2] * a[2] + a[3] * a[3] + 1e-4])
    elif kind == 2:  # diagonal (the noise-free filter's)
        v = 10.0 ** rng.uniform(-8, 3)
        m = np.array([v, 0.0, 0.0, v if rng.random() < 0.5 else 10.0 ** rng.uniform(-8, 3)])
    else:  # signed zeros
        m = rng.standard_normal(4)
        for _ in range(2):
            m[rng.integers(4)] = rng.choice([0.0, -0.0])
    return (float(m[0]), float(m[1]), float(m[2]), float(m[3]))


def _exact(m: k2.Mat2 | tuple[float, ...]) -> tuple[Fraction, ...]:
    return tuple(Fraction(v) for v in m)


def _mul(a: tuple[Fraction, ...], b: tuple[Fraction, ...]) -> Exact:
    return (a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3],
            a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3])


def _inverse(m: tuple[Fraction, ...]) -> Exact:
    det = m[0] * m[3] - m[1] * m[2]
    return (m[3] / det, -m[1] / det, -m[2] / det, m[0] / det)


def _kalman(x: tuple[float, float], p: k2.Mat2, z: tuple[float, float], rz: k2.Mat2
            ) -> tuple[tuple[Fraction, Fraction], Exact]:
    """The textbook update in exact arithmetic: K = P S^-1, x + K nu, sym((I - K) P)."""
    pe = _exact(p)
    k = _mul(pe, _inverse(tuple(a + b for a, b in zip(pe, _exact(rz), strict=True))))
    n0, n1 = Fraction(z[0]) - Fraction(x[0]), Fraction(z[1]) - Fraction(x[1])
    q = _mul((1 - k[0], -k[1], -k[2], 1 - k[3]), pe)
    off = (q[1] + q[2]) / 2
    return (Fraction(x[0]) + k[0] * n0 + k[1] * n1, Fraction(x[1]) + k[2] * n0 + k[3] * n1), \
        (q[0], off, off, q[3])


def _cond(s: k2.Mat2) -> float:
    """Condition number of s in the max-row-sum norm (exact inverse)."""
    e = _exact(s)
    si = _inverse(e)
    return float(max(abs(e[0]) + abs(e[1]), abs(e[2]) + abs(e[3]))
                 * max(abs(si[0]) + abs(si[1]), abs(si[2]) + abs(si[3])))


def _err(got: tuple[float, ...], want: tuple[Fraction, ...]) -> float:
    return max(float(abs(Fraction(g) - w)) for g, w in zip(got, want, strict=True))


def test_products_are_the_plain_sums_within_their_bound() -> None:
    """``a @ b`` and ``a @ b.T``: each entry is ``a0 b0 + a1 b1`` evaluated left to right in
    floats (the same bits as that Python expression: no fused multiply-add, no BLAS), and within
    gamma_2 = 2u / (1 - 2u) of ``|a0 b0| + |a1 b1|`` of the exact sum."""
    rng = np.random.default_rng(10)
    g2 = 2 * U / (1 - 2 * U)
    for _ in range(N):
        a, b = _matrix(rng, int(rng.integers(4))), _matrix(rng, int(rng.integers(4)))
        bt = (b[0], b[2], b[1], b[3])
        for got, bb in ((k2.matmul2(a, b), b), (k2.matmul2_t(a, b), bt)):
            plain = (a[0] * bb[0] + a[1] * bb[2], a[0] * bb[1] + a[1] * bb[3],
                     a[2] * bb[0] + a[3] * bb[2], a[2] * bb[1] + a[3] * bb[3])
            assert _bits(got) == _bits(plain)
            want = _mul(_exact(a), _exact(bb))
            for i, (r, c) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
                mag = abs(a[2 * r] * bb[c]) + abs(a[2 * r + 1] * bb[2 + c])
                assert float(abs(Fraction(got[i]) - want[i])) <= g2 * mag * (1 + 1e-12)


def test_inverse_against_exact_arithmetic() -> None:
    """``inv2`` (adjugate over the determinant) within ``(2 kappa + 2) u`` relative of the
    exact inverse entry by entry, kappa = (|a d| + |b c|) / |a d - b c| (the determinant's
    cancellation: its rounding error is at most gamma_2 (|a d| + |b c|)); singular matrices raise
    LinAlgError."""
    rng = np.random.default_rng(11)
    inverted = 0
    for _ in range(N):
        m = _matrix(rng, int(rng.integers(4)))
        e = _exact(m)
        det = e[0] * e[3] - e[1] * e[2]
        if det == 0:
            with pytest.raises(np.linalg.LinAlgError):
                k2.inv2(m)
            continue
        kappa = float((abs(e[0] * e[3]) + abs(e[1] * e[2])) / abs(det))
        if kappa > 1e8:  # (nearly singular: the bound says nothing useful)
            continue
        got, want = k2.inv2(m), _inverse(e)
        for g, w in zip(got, want, strict=True):
            assert float(abs(Fraction(g) - w)) <= (2 * kappa + 2) * U * float(abs(w)) * 1.01
        inverted += 1
    assert inverted > N // 2
    for singular in ((0.0, 0.0, 0.0, 0.0), (1.0, 2.0, 2.0, 4.0), (-0.0, 0.0, 3.0, 0.0)):
        with pytest.raises(np.linalg.LinAlgError):
            k2.inv2(singular)
    with pytest.raises(np.linalg.LinAlgError):  # the inverse overflows
        k2.inv2((1e-200, 0.0, 0.0, 1e-200))


def test_mahalanobis_against_exact_arithmetic() -> None:
    """The gate's ``nu^T S^-1 nu`` on covariance-like S, within ``8 kappa u`` relative of the
    exact value (kappa: S's condition number)."""
    rng = np.random.default_rng(12)
    for _ in range(N):
        s = _matrix(rng, 1)
        nu = (float(rng.standard_normal()) * 10.0 ** rng.uniform(-3, 3),
              float(rng.standard_normal()) * 10.0 ** rng.uniform(-3, 3))
        si = _inverse(_exact(s))
        n0, n1 = Fraction(nu[0]), Fraction(nu[1])
        want = n0 * (si[0] * n0 + si[1] * n1) + n1 * (si[2] * n0 + si[3] * n1)
        got = k2.mahalanobis2(nu, s)
        assert float(abs(Fraction(got) - want)) <= 8 * _cond(s) * U * float(abs(want))


def _localizer_cov(rng: np.random.Generator) -> k2.Mat2:
    """A contact's covariance as the localizer builds it: J diag(sr^2, sb^2) J^T + floor^2 I."""
    r, a = float(rng.uniform(1, 50)), float(rng.uniform(-math.pi, math.pi))
    sr, sb = float(rng.uniform(0.01, 1)), float(rng.uniform(1e-3, 0.1))
    c, s = math.cos(a), math.sin(a)
    jac = (c, -r * s, s, r * c)
    m = k2.matmul2_t(k2.matmul2(jac, (sr * sr, 0.0, 0.0, sb * sb)), jac)
    return (m[0] + 1e-4, m[1], m[2], m[3] + 1e-4)


@pytest.mark.parametrize('noisy', [False, True])
def test_kalman_sequences_against_exact_arithmetic(noisy: bool) -> None:
    """30-update tracks (noisy contacts with the localizer's covariances, or the noise-free
    diagonal case): each update from the same float inputs within ``4 kappa u`` of the exact
    textbook update (kappa: the condition number of S = P + Rz), relative to the scale of x
    and z - x for the position and of P for the covariance. (Measured worst: 0.9 and 1.8.)"""
    rng = np.random.default_rng(13 + noisy)
    for _ in range(N // 30):
        x = (float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20)))
        f = 1e-4
        p = _localizer_cov(rng) if noisy else (f, 0.0, 0.0, f)
        for _ in range(30):
            if noisy:
                z = (x[0] + 0.3 * float(rng.standard_normal()),
                     x[1] + 0.3 * float(rng.standard_normal()))
                rz = _localizer_cov(rng)
            else:
                z = (x[0] + float(rng.choice([0.0, 1e-15])), x[1] + float(rng.choice([0.0, 1e-3])))
                rz = (f, 0.0, 0.0, f)
            xw, pw = _kalman(x, p, z, rz)
            xn, pn = k2.kalman_update(x, p, z, rz)
            kappa = _cond((p[0] + rz[0], p[1] + rz[1], p[2] + rz[2], p[3] + rz[3]))
            scale_x = max(abs(x[0]), abs(x[1]), abs(z[0] - x[0]), abs(z[1] - x[1]))
            assert _err(xn, xw) <= 4 * kappa * U * scale_x
            assert _err(pn, pw) <= 4 * kappa * U * max(map(abs, p))
            assert pn[1] == pn[2]  # symmetric
            x, p = xn, pn


def test_diagonal_fast_path_against_exact_arithmetic() -> None:
    """Diagonal P and Rz (signed-zero off-diagonals) take ``kalman_update_diagonal``: per axis
    ``k = p / s``, ``x + k (z - x)``, ``(1 - k) p``, within ``4u`` of ``|x| + |z - x|`` and
    ``4u p`` of the exact update, +0 off-diagonals; the general path on the same inputs agrees
    within the same bounds (times S's condition number)."""
    rng = np.random.default_rng(14)
    taken = 0
    for _ in range(N):
        def sz() -> float:
            return float(rng.choice([0.0, -0.0]))
        p00 = float(10.0 ** rng.uniform(-12, 2))
        p11 = p00 if rng.random() < 0.5 else float(10.0 ** rng.uniform(-12, 2))
        f = float(10.0 ** rng.uniform(-8, 0))
        p = (p00, sz(), sz(), p11)
        rz = (f, sz(), sz(), f if rng.random() < 0.5 else float(10.0 ** rng.uniform(-8, 0)))
        x = (float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20)))
        u = rng.random()
        z = x if u < 0.3 else (sz(), sz()) if u < 0.45 else \
            (float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20)))
        if u >= 0.3 and u < 0.45:
            x = (sz(), sz())
        out = k2.kalman_update_diagonal(x, p00, p11, z, p00 + rz[0], p11 + rz[3])
        assert out is not None
        taken += 1
        xn, pn = k2.kalman_update(x, p, z, rz)
        assert _bits(xn) == _bits(out[0]) and _bits(pn) == _bits(out[1])
        assert _bits((pn[1], pn[2])) == _bits((0.0, 0.0))
        xw, pw = _kalman(x, p, z, rz)
        scale = [abs(x[i]) + abs(z[i] - x[i]) for i in range(2)]
        for i in range(2):
            assert float(abs(Fraction(xn[i]) - xw[i])) <= 4 * U * scale[i]
            assert float(abs(Fraction(pn[3 * i]) - pw[3 * i])) <= 4 * U * p[3 * i]
        s = (p00 + rz[0], 0.0, 0.0, p11 + rz[3])
        gx, gp = k2._kalman_general(x, p, z, rz)
        kappa = _cond(s)
        for i in range(2):
            assert float(abs(Fraction(gx[i]) - xw[i])) <= 8 * kappa * U * max(scale)
            assert float(abs(Fraction(gp[3 * i]) - pw[3 * i])) <= 8 * kappa * U * max(p00, p11)
    assert taken == N
    # a pivot below the smallest normal float takes the general path
    assert k2.kalman_update_diagonal((0.0, 0.0), 1e-310, 1.0, (1.0, 1.0), 2e-310, 2.0) is None


def test_kalman_update_uses_no_numpy() -> None:
    """The update's bits cannot depend on numpy's BLAS: it calls no numpy function (the only
    numpy name the module uses is ``LinAlgError``)."""
    import ast
    import inspect
    tree = ast.parse(inspect.getsource(k2))
    used = {node.attr for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
            and node.value.id == 'np'}
    assert used <= {'linalg'}
    linalg = {node.attr for node in ast.walk(tree) if isinstance(node, ast.Attribute)
              and isinstance(node.value, ast.Attribute) and node.value.attr == 'linalg'}
    assert linalg == {'LinAlgError'}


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
