"""The path generator's per-step shortcuts give the floats of the plain formulas.

``_scan`` (compiled and interpreted) against numpy's vector ``np.hypot`` and the closing
selection; the kept mines array against fresh copies; ``GuidanceOutput.of`` against the
constructor; ``avoidance_dkds`` against the array formulas of IV-24 / Appendix B (numpy
element-wise, as written in the thesis module docstring; COTTLE1993's dot products summed in
index order).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from auv_common.jit import JIT_AVAILABLE, enable_jit
from auv_guidance.avoidance import AvoidanceMode, AvoidanceParams, avoidance_dkds
from auv_guidance.kinematics import PathState
from auv_guidance.path_generator import (GuidanceMode, GuidanceOutput, PathGenerator,
                                         PathGeneratorParams, _gather, _scan)
from auv_guidance.waypoints import Track, TrackFollower, Waypoint

U = 0.6096
TRACK = Track([Waypoint(0.0, 0.0), Waypoint(60.0, 0.0), Waypoint(60.0, 40.0)], speed_m_s=U,
              reached_radius_m=1.0)


def _scan_numpy(mx: np.ndarray, my: np.ndarray, x: float, y: float, prev: np.ndarray,
                sensor: float) -> tuple[list[float], list[int]]:
    """Ranges (numpy's vector hypot) and the closing mines within sensor range."""
    ranges = np.hypot(mx - x, my - y).tolist()
    used = [i for i, r in enumerate(ranges)
            if r <= sensor and i < len(prev) and r < prev[i]]
    return ranges, used


def _kernel(fn: Any, compiled: bool) -> Any:
    """The compiled function or its plain Python version."""
    if not compiled:
        return getattr(fn, 'py_func', fn)
    assert JIT_AVAILABLE, 'numba is pinned in requirements.txt'
    assert enable_jit()
    return fn


@pytest.mark.parametrize('compiled', [False, True])
def test_scan_equals_vector_formula(compiled: bool) -> None:
    fn = _kernel(_scan, compiled)
    rng = np.random.default_rng(7)
    for trial in range(300):
        n = int(rng.integers(0, 25))
        scale = float(rng.choice([1.0, 30.0, 1e3]))
        mx, my = rng.uniform(-scale, scale, n), rng.uniform(-scale, scale, n)
        if n and trial % 5 == 0:
            mx[0] = my[0] = math.inf  # a non-finite row
        x, y = rng.uniform(-scale, scale, 2).tolist()
        prev = rng.uniform(0.0, 2.0 * scale, int(rng.integers(0, n + 2)))
        sensor = 0.5 * scale
        ranges, dx, dy = np.empty(n), np.empty(n), np.empty(n)
        used = np.empty(n, dtype=np.int64)
        nearest, n_used, best = fn(mx, my, x, y, prev, sensor, True, ranges, dx, dy, used)
        want_r, want_used = _scan_numpy(mx, my, x, y, prev, sensor)
        assert ranges.tolist() == want_r  # bit for bit (== on floats, no NaN here)
        assert dx.tolist() == (mx - x).tolist() and dy.tolist() == (my - y).tolist()
        assert used[:n_used].tolist() == want_used
        assert nearest == (min(want_r) if n else math.inf)
        assert best == (min(want_used, key=want_r.__getitem__) if want_used else -1)
    # compiled hypot is libm's, as numpy's: checked on many offsets in one go
    n = 200_000
    mx, my = rng.uniform(-50.0, 50.0, n), rng.uniform(-50.0, 50.0, n)
    ranges, dx, dy, used = np.empty(n), np.empty(n), np.empty(n), np.empty(n, dtype=np.int64)
    if compiled:
        fn(mx, my, 1.25, -3.5, np.zeros(0), 10.0, False, ranges, dx, dy, used)
        assert np.array_equal(ranges, np.hypot(mx - 1.25, my + 3.5))


@pytest.mark.parametrize('compiled', [False, True])
def test_gather_equals_float_formula(compiled: bool) -> None:
    """Bearings of the used mines: (atan2 - theta + pi) % 2 pi - pi in Python floats."""
    fn = _kernel(_gather, compiled)
    rng = np.random.default_rng(5)
    n = 20_000
    angles = rng.uniform(-math.pi, math.pi, n)
    angles[:4] = (math.pi, -math.pi, 0.0, -0.0)
    ranges = rng.uniform(0.0, 30.0, n)
    used = rng.permutation(n)[: n // 2].astype(np.int64)
    for theta in (0.0, 0.7, -3.1, math.pi):
        r_out, b_out = np.empty(n), np.empty(n)
        fn(angles, ranges, used, used.size, theta, r_out, b_out)
        want = [(a - theta + math.pi) % (2.0 * math.pi) - math.pi
                for a in angles[used].tolist()]
        assert b_out[:used.size].tolist() == want
        assert r_out[:used.size].tolist() == ranges[used].tolist()


def _outputs(gen: PathGenerator, mines_per_step: list[np.ndarray], same_array: bool
             ) -> list[str]:
    buf = np.zeros_like(mines_per_step[0])
    out = []
    for m in mines_per_step:
        if same_array:
            buf[...] = m  # one array, written in place: the kept copy must follow its content
            out.append(repr(gen.step(buf)))
        else:
            out.append(repr(gen.step(m.copy())))
    return out


def test_kept_mines_follow_the_input_content() -> None:
    rng = np.random.default_rng(3)
    base = np.array([[20.0, 1.5], [35.0, -2.0], [50.0, 3.0], [60.0, 20.0]])
    steps = []
    for k in range(600):
        if k % 50 == 0:  # estimates move now and then (and one turns non-finite)
            base = base + rng.normal(0.0, 0.3, base.shape)
        m = base.copy()
        if 200 <= k < 230:
            m[1] = np.nan
        steps.append(m)
    p = PathGeneratorParams()
    start = PathState(0.0, 0.0, 0.0)
    a = _outputs(PathGenerator(TRACK, p, start=start), steps, same_array=True)
    b = _outputs(PathGenerator(TRACK, p, start=start), steps, same_array=False)
    assert a == b
    assert any('AVOIDING' in r for r in a)  # the mines were in the way


def test_guidance_output_of_equals_constructor() -> None:
    gen = PathGenerator(TRACK, start=PathState(0.0, 0.0, 0.0))
    ref = gen.step().reference
    args = (ref, 1, 2, False, GuidanceMode.AVOIDING, 3.5, 'note', -0.25, 0.125, 4)
    fast, plain = GuidanceOutput.of(*args), GuidanceOutput(*args)
    assert fast == plain and repr(fast) == repr(plain) and hash(fast) == hash(plain)
    with pytest.raises(AttributeError):
        fast.leg_index = 3  # type: ignore[misc]  # still frozen


def _index_order_dot(a: np.ndarray, b: np.ndarray) -> float:
    """``a . b`` summed in index order from +0 (COTTLE1993's documented order; not numpy's
    BLAS ``np.dot``, whose order and fused steps depend on the CPU's kernel)."""
    acc = 0.0
    for x, y in zip(a.tolist(), b.tolist(), strict=True):
        acc += x * y
    return acc


def _dkds_arrays(r: np.ndarray, b: np.ndarray, p: AvoidanceParams) -> float:
    """IV-24 (IMPROVED) and Appendix B (COTTLE1993) on arrays, as numpy evaluates them
    element-wise (sums: numpy's ``np.sum``, COTTLE1993's ``_index_order_dot``)."""
    keep = np.isfinite(r) & np.isfinite(b)
    r, b = r[keep], b[keep]
    if r.size == 0:
        return 0.0
    sign = np.where(b >= 0.0, 1.0, -1.0)
    if p.mode is AvoidanceMode.COTTLE1993:
        den = r - p.avoid_range_m
        near = np.abs(den) < 1e-12
        rf = np.where(near, p.range_factor_max,
                      np.abs((p.sensor_range_m - r) / np.where(near, 1.0, den)))
        bf = 1.0 - np.abs(b) * 2.0 / math.pi
        bb = _index_order_dot(b, b)
        if bb == 0.0:
            return float(-p.k_scale_per_m2 * _index_order_dot(rf * bf, sign))
        return float(-p.k_scale_per_m2 * _index_order_dot(rf * bf * np.abs(b), b) / bb)
    r_sat = p.avoid_range_m + p.saturation_margin_m
    rr = np.maximum(r, r_sat)
    rf = np.minimum(np.maximum((p.sensor_range_m - rr) / (rr - p.avoid_range_m), 0.0),
                    p.range_factor_max)
    bf = np.maximum(1.0 - np.abs(b) / (0.5 * math.pi), 0.0)
    return float(-p.k_scale_per_m2 * np.sum(rf * bf * sign))


@pytest.mark.parametrize('mode', [AvoidanceMode.IMPROVED, AvoidanceMode.COTTLE1993])
def test_avoidance_equals_array_formulas(mode: AvoidanceMode) -> None:
    p = AvoidanceParams(mode=mode)
    rng = np.random.default_rng(11)
    for trial in range(3000):
        n = int(rng.integers(1, 20))
        r = rng.uniform(0.0, p.sensor_range_m, n)
        b = rng.uniform(-math.pi, math.pi, n)
        if trial % 7 == 0:
            r[0] = p.avoid_range_m  # the singular range
        if trial % 11 == 0:
            b[:] = 0.0  # all bearings 0 (COTTLE1993: per-mine sign +1)
        if trial % 13 == 0:
            r[-1] = math.nan  # a non-finite row is ignored
        got, want = avoidance_dkds(r, b, p), _dkds_arrays(r, b, p)
        assert got == want or (got == 0.0 and want == 0.0), (trial, got, want)
        assert math.copysign(1.0, got) == math.copysign(1.0, want)  # zero signs too
        assert avoidance_dkds(r.tolist(), b.tolist(), p) == got


def test_update_fields_is_update() -> None:
    timed = Track([Waypoint(0.0, 0.0), Waypoint(30.0, 0.0, time_s=60.0), Waypoint(30.0, 30.0)],
                  speed_m_s=U, reached_radius_m=1.0)
    for track in (TRACK, timed):
        f1, f2 = TrackFollower(track), TrackFollower(track)
        for k in range(2000):
            x, y = min(0.1 * k, 30.0), max(0.0, 0.1 * k - 30.0)
            s = f1.update(x, y, 0.1 * k, 0.1)
            assert (s.leg_index, s.waypoints_reached, s.finished, s.speed_m_s,
                    s.speed_rate_m_s2, s.switched) == f2.update_fields(x, y, 0.1 * k, 0.1)
