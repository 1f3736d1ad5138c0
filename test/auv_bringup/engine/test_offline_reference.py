"""The offline engine flies the missions recorded in test/data/offline_reference*.

Two promises, kept apart:

- **On one machine, bit for bit**: the compiled engine against the interpreted one
  (``AUV_NO_JIT=1``, in a subprocess), a run against its repeat. Without fastmath the compiled
  float math is the interpreted one, so nothing may differ.
- **Against the recorded reference, within stated tolerances**: the reference was recorded
  by test/support/make_offline_reference.py on one machine and is checked on every machine
  that runs the suite. The per-step math is fixed-order float arithmetic (no BLAS,
  docs/performance.md
  "Determinism and portability"), but libm's ``sin``/``cos``/``atan2`` and numpy's
  SIMD-dispatched loops (``np.arctan2`` has an AVX-512 loop) may round a last bit differently
  on another CPU. The closed loop is stable, so such differences stay small: references
  recorded on a CPU with AVX-512 and runs on one without (AVX2) differed by at most 7e-15 m,
  4e-15 rad and 3e-12 rpm over 60-150 s missions.
  The tolerances are 1e-9 in SI units (m, rad, m/s, rad/s, 1/m, 1/m^2) and 1e-7 rpm: at
  least 10^4 times that drift, and about 10 times below the change of the smallest real
  modification we tried (the heading channel's lambda moved by one part in 10^6 moves y by
  9.7e-9 m, psi by 5e-9 rad and the rpm by 7e-7 in IV-4;
  ``test_tolerance_catches_a_gain_change_of_one_part_in_a_million``).

test_portability.py (beside this file) runs this file once more under another OpenBLAS kernel.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test.support.make_offline_reference import CASES, COLUMNS, record
from test.support.paths import DATA, REPO

REF = np.load(DATA / 'offline_reference.npz')
REF_METRICS = json.loads((DATA / 'offline_reference_metrics.json').read_text())

#: absolute tolerance per column against the recorded reference (module docstring)
ATOL = {'x_m': 1e-9, 'y_m': 1e-9, 'ref_x_m': 1e-9, 'ref_y_m': 1e-9, 'psi_rad': 1e-9,
        'bow_rudder_rad': 1e-9, 'stern_rudder_rad': 1e-9, 'u_m_s': 1e-9, 'v_m_s': 1e-9,
        'r_rad_s': 1e-9, 'rpm': 1e-7, 'curvature_per_m': 1e-9, 'dkds_per_m2': 1e-9}
METRIC_TOL = 1e-9  # float metrics: absolute and relative (m, rad, 1/m, fractions, s)


def reference_mismatches(name: str, cols: dict[str, np.ndarray],
                         metrics: dict[str, object]) -> list[str]:
    """What differs from the recorded reference of case ``name`` beyond the tolerances
    (empty: the run matches); floats within ATOL / METRIC_TOL, everything else exactly."""
    out = []
    for c in COLUMNS:
        ref = REF[f'{name}/{c}']
        got = cols[c]
        if got.shape != ref.shape:
            out.append(f'{name} {c}: {got.shape} samples, recorded {ref.shape}')
            continue
        diff = np.abs(got - ref)
        same_inf = (got == ref) | (np.isnan(got) & np.isnan(ref))
        bad = ~same_inf & ~(diff <= ATOL[c])
        if bad.any():
            i = int(np.argmax(np.where(bad, np.nan_to_num(diff, nan=np.inf), -1.0)))
            out.append(f'{name} {c}: {int(bad.sum())} of {got.size} samples beyond {ATOL[c]}, '
                       f'e.g. [{i}] {got[i]!r} against {ref[i]!r}')
    for k, want in REF_METRICS[name].items():
        got_m = metrics[k]
        if isinstance(want, float) and isinstance(got_m, float) and not isinstance(want, bool):
            ok = math.isclose(got_m, want, rel_tol=METRIC_TOL, abs_tol=METRIC_TOL) or \
                (math.isnan(got_m) and math.isnan(want))
        else:
            ok = got_m == want
        if not ok:
            out.append(f'{name} metric {k}: {got_m!r}, recorded {want!r}')
    return out


@pytest.mark.parametrize('name', sorted(CASES))
def test_engine_matches_reference(name: str) -> None:
    cols, metrics = record(name)
    assert not reference_mismatches(name, cols, metrics)


def test_tolerance_catches_a_gain_change_of_one_part_in_a_million() -> None:
    """The comparison is tight enough to see a real change: the heading channel's lambda
    moved by one part in 10^6 (0.075 s -> 0.075000075 s) fails it, position, heading and rpm
    each off by more than 4 times their tolerance."""
    import test.support.make_offline_reference as m
    file, sets, seed = CASES['IV-4']
    lam = 0.075 * (1.0 + 1e-6)
    m.CASES['IV-4_lambda'] = (file, [*sets, f'autopilot.lambda=[{lam!r}, 5.0, 5.0]'], seed)
    try:
        cols, metrics = record('IV-4_lambda')
    finally:
        del m.CASES['IV-4_lambda']
    problems = reference_mismatches('IV-4', cols, metrics)
    for c in ('y_m', 'psi_rad', 'rpm'):
        assert any(p.startswith(f'IV-4 {c}:') for p in problems), problems
        assert np.max(np.abs(cols[c] - REF[f'IV-4/{c}'])) > 4 * ATOL[c], c


def test_a_run_equals_its_repeat() -> None:
    """Two runs of one case in one process: bit for bit."""
    a, ma = record('V-5_s7_lags_noise')
    b, mb = record('V-5_s7_lags_noise')
    for c in COLUMNS:
        assert a[c].tobytes() == b[c].tobytes(), c
    assert ma == mb


def test_interpreted_path_equals_compiled(tmp_path: Path) -> None:
    """The interpreted cores (AUV_NO_JIT=1, a subprocess) give the compiled engine's
    trajectories bit for bit, on this machine (reflexive IMPROVED and COTTLE1993 cases)."""
    names = ('V-5', 'V-5_s3_cottle1993_150s')
    out = tmp_path / 'interpreted.npz'
    code = ('import sys, numpy as np, test.support.make_offline_reference as m\n'
            'import auv_common.jit as j; assert not j.JIT_AVAILABLE\n'
            'arrays = {}\n'
            f'for name in {names!r}:\n'
            '    cols, _ = m.record(name)\n'
            '    arrays.update({name + "/" + c: v for c, v in cols.items()})\n'
            'np.savez(sys.argv[1], **arrays)\n')
    env = {**os.environ, 'AUV_NO_JIT': '1',
           'PYTHONPATH': str(REPO)}
    res = subprocess.run([sys.executable, '-c', code, str(out)], env=env, capture_output=True,
                         text=True, timeout=300, check=False)
    assert res.returncode == 0, res.stderr
    interpreted = np.load(out)
    for name in names:
        cols, _ = record(name)
        for c in COLUMNS:
            assert cols[c].tobytes() == interpreted[f'{name}/{c}'].tobytes(), f'{name} {c}'


def test_offline_engine_runs_compiled() -> None:
    import auv_dynamics.plant as plant_mod
    from auv_common.jit import JIT_AVAILABLE, jit_active
    record('III-6')
    assert JIT_AVAILABLE
    assert jit_active()
    assert type(plant_mod.rk4_hold).__name__ == 'CPUDispatcher'  # rebound to the compiled one


def test_nodes_do_not_import_numba() -> None:
    """A plant stepped without enable_jit (as in the nodes) stays plain Python: no numba
    import at node start-up."""
    code = ('import sys\n'
            'from auv_dynamics.params import VehicleParams\n'
            'from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState\n'
            'import auv_autopilot.sliding_mode, auv_guidance.path_generator\n'
            'p = Plant(VehicleParams.from_thesis(), state0=VehicleState(0, 0.6, 0, 0, 0, 0, 0))\n'
            'p.step(ActuatorCommand(400.0, 0.1, 0.0), 0.1)\n'
            'assert "numba" not in sys.modules, "numba imported"\n')
    res = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60, check=False)
    assert res.returncode == 0, res.stderr
