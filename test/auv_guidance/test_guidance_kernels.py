"""The compiled guidance kernels (route rollout, route step, clearances, node expansion) give the
floats of the interpreted functions, bit for bit (docs/performance.md).

The interpreted side runs in a subprocess with ``AUV_NO_JIT=1`` (the plain functions, as the
nodes run them); the compiled side in this process after ``enable_jit``. The float operations
moved into numba (sin, cos, the wrap's ``%``, sqrt, ``np.hypot``) are checked on 10^6 inputs.
"""
from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

from auv_common.jit import JIT_AVAILABLE, enable_jit
from auv_common.units import wrap_angle
from test.support.paths import REPO

# the cases: a field of mines, rollouts along loiter circles, lead-ins and Hybrid A* routes
_CASES = r"""
import math, pickle, sys
import numpy as np
from auv_guidance.kinematics import KinematicsMode, PathState
from auv_guidance.planned_step import _changed_near
from auv_guidance.planner import (FollowLimits, Route, RoutePurpose, follow_route, loiter_route,
                                  plan_loiter, rollout)
from auv_guidance.route_search import (RouteQuery, SearchSpec, clothoid_resolution,
                                       path_clearance, point_clearance, search_route)

rng = np.random.default_rng(11)
out = {'rollouts': [], 'follow': [], 'clear': [], 'search': [], 'changed': []}
for mode in (KinematicsMode.EXACT, KinematicsMode.COTTLE1993):
    lim = FollowLimits(k_per_m=0.33, kappa_max_per_m=0.16, dkds_max_per_m2=0.054, dt_s=0.1,
                       approach_angle_max_rad=1.0, kinematics=mode, speed_nominal_m_s=0.61,
                       speed_rate_m_s2=0.05)
    for i in range(12):
        st = PathState(*rng.uniform(-20, 20, 2), rng.uniform(-4, 4), rng.uniform(-0.16, 0.16),
                       0.0, 0.0)
        r = loiter_route(st, float(rng.choice([-1.0, 1.0])), float(rng.uniform(6.5, 12.0)),
                         ahead_m=float(rng.choice([0.0, 2.0, 6.0])))
        start = PathState(st.x_m + rng.normal(0, 2), st.y_m + rng.normal(0, 2),
                          st.theta_rad + rng.normal(0, 0.8), st.kappa_per_m, 1.0, 2.0)
        out['rollouts'].append(rollout(start, r, float(rng.uniform(0.0, 0.7)),
                                       float(rng.uniform(0.2, 0.7)), lim, 400))
        seg, s = 0, start
        for _ in range(50):
            dkp, seg, total, s = follow_route(s, r, seg, float(rng.normal(0, 0.01)), 0.6, lim)
            out['follow'].append((dkp, seg, total, s.x_m, s.y_m, s.theta_rad, s.kappa_per_m,
                                  s.s_m, s.t_s))
    mines = rng.uniform(-30, 30, (10, 2))
    bins, turn = clothoid_resolution(0.16, 0.054)
    spec = SearchSpec(kappa_max_per_m=0.16, clothoid=True, heading_bins=bins, turn_bins=turn,
                      curvature_fractions=(-1.0, -0.5, 0.0, 0.5, 1.0), max_expansions=1500)
    for hold in (0.0, 9.4):
        res = search_route(mines, RouteQuery(
            (-40.0, -40.0), 0.8, 6.5, goal_xy_m=(40.0, 40.0), goal_radius_m=2.0,
            bounds=(-60.0, 60.0, -60.0, 60.0), hold_radius_m=hold, escape_slack_m=0.5,
            start_kappa_per_m=0.05), spec)
        out['search'].append((res.found, res.expansions, res.points_xy_m, res.curvatures_per_m,
                              res.dkds_per_m2))
        if res.found:
            r = Route(res.points_xy_m, res.curvatures_per_m, RoutePurpose.GOAL,
                      dkds_per_m2=res.dkds_per_m2)
            out['rollouts'].append(rollout(PathState(-40.0, -40.0, 0.8, 0.05), r, 0.6, 0.3, lim,
                                           3000))
    loiter, exp = plan_loiter(PathState(0.0, 0.0, 0.3, 0.1), mines, clear_m=7.0, radius_m=9.4,
                              spec=spec, bounds=(-60.0, 60.0, -60.0, 60.0))
    out['search'].append((loiter is None, exp, None if loiter is None else loiter.points_xy_m))
pts = rng.uniform(-50, 50, (3000, 2))
mines = rng.uniform(-50, 50, (13, 2))
out['clear'] = [path_clearance(pts, mines), path_clearance(pts[:1], mines),
                path_clearance(pts, np.zeros((0, 2))),
                [point_clearance(float(x), float(y), mines) for x, y in pts[:500]]]
old = rng.uniform(-50, 50, (8, 2))
for n in (0, 4, 8):
    known = np.vstack([old[:n] + rng.normal(0, 0.3, (n, 2)), rng.uniform(-50, 50, (8 - n, 2))])
    for near in (1.0, 10.0, 40.0):
        out['changed'].append(_changed_near(known, old, 0.5, pts[:40], 1.0, 2.0, near, True))
pickle.dump(out, sys.stdout.buffer)
"""


def _results(no_jit: bool) -> dict[str, Any]:
    env = {**os.environ, 'PYTHONPATH': str(REPO)}
    if no_jit:
        env['AUV_NO_JIT'] = '1'
    else:
        env.pop('AUV_NO_JIT', None)
    code = ('import auv_common.jit as j\n'
            + ('assert not j.JIT_AVAILABLE\n' if no_jit else 'assert j.enable_jit()\n')
            + _CASES)
    res = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         timeout=300, check=False)
    assert res.returncode == 0, res.stderr.decode()
    out: dict[str, Any] = pickle.loads(res.stdout)
    return out


def _equal(a: Any, b: Any, where: str) -> None:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
        assert np.asarray(a).shape == np.asarray(b).shape, where
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _equal(x, y, f'{where}[{i}]')
    else:
        assert a == b or (a != a and b != b), f'{where}: {a!r} != {b!r}'


def test_compiled_kernels_give_the_interpreted_floats() -> None:
    assert JIT_AVAILABLE, 'numba is pinned in requirements.txt'
    plain, compiled = _results(no_jit=True), _results(no_jit=False)
    assert len(plain['rollouts']) >= 24 and len(plain['follow']) == 1200
    assert sum(1 for s in plain['search'] if s[0] is True) >= 1  # a route was found
    for key in plain:
        _equal(plain[key], compiled[key], key)


def test_compiled_math_equals_python_math_on_a_million_inputs() -> None:
    """The functions the kernels call: libm's sin and cos, the wrap's ``%``, sqrt, and
    ``np.hypot`` (numpy's; CPython's ``math.hypot`` is never compiled)."""
    assert enable_jit()
    from numba import njit

    import auv_guidance.kinematics as km
    km.advance_floats(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.1, True)  # compiles, rebinds
    wrap_compiled = km._wrap
    assert type(wrap_compiled).__name__ == 'CPUDispatcher'

    @njit(cache=False)
    def many(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = np.empty((5, len(a)))
        for i in range(len(a)):
            out[0, i] = math.sin(a[i])
            out[1, i] = math.cos(a[i])
            out[2, i] = wrap_compiled(a[i] * 7.0)
            out[3, i] = math.sqrt(abs(b[i]))
        out[4] = np.hypot(a, b)
        return out

    rng = np.random.default_rng(5)
    a = np.concatenate([rng.uniform(-7.0, 7.0, 500_000), rng.normal(0.0, 0.3, 500_000)])
    b = rng.uniform(-100.0, 100.0, len(a))
    got = many(a, b)
    al, bl = a.tolist(), b.tolist()
    np.testing.assert_array_equal(got[0], [math.sin(x) for x in al])
    np.testing.assert_array_equal(got[1], [math.cos(x) for x in al])
    np.testing.assert_array_equal(got[2], [wrap_angle(x * 7.0) for x in al])
    np.testing.assert_array_equal(got[3], [math.sqrt(abs(y)) for y in bl])
    np.testing.assert_array_equal(got[4], np.hypot(a, b))


@pytest.mark.parametrize('n_mines', [1, 10])
def test_clearance_kernels_equal_min_clearance(n_mines: int) -> None:
    from auv_guidance.route_search import (_clearances, min_clearance, path_clearance,
                                           point_clearance)
    rng = np.random.default_rng(n_mines)
    pts = rng.uniform(-80, 80, (2000, 2))
    mines = rng.uniform(-80, 80, (n_mines, 2))
    ref = min_clearance(pts, mines)
    for fn in (_clearances, getattr(_clearances, 'py_func', _clearances)):
        np.testing.assert_array_equal(fn(pts[:, 0].copy(), pts[:, 1].copy(), mines), ref)
    assert path_clearance(pts, mines) == float(np.min(ref))
    assert [point_clearance(float(x), float(y), mines) for x, y in pts[:200]] == \
        ref[:200].tolist()
