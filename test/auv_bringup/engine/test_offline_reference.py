"""The compiled engine flies the missions recorded before it (test/data/offline_reference*).

The reference was recorded by test/support/make_offline_reference.py with the interpreted cores,
before the numba kernels (auv_common.jit). Without fastmath the compiled float math is the
interpreted one, so trajectories and metrics must be equal bit for bit; the test also runs
with AUV_NO_JIT=1 (the interpreted path) in a subprocess.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from test.support.make_offline_reference import CASES, COLUMNS, record
from test.support.paths import DATA, REPO

REF = np.load(DATA / 'offline_reference.npz')
REF_METRICS = json.loads((DATA / 'offline_reference_metrics.json').read_text())


@pytest.mark.parametrize('name', sorted(CASES))
def test_engine_equals_reference(name: str) -> None:
    cols, metrics = record(name)
    for c in COLUMNS:
        np.testing.assert_array_equal(cols[c], REF[f'{name}/{c}'], err_msg=f'{name} {c}')
    assert {k: metrics[k] for k in REF_METRICS[name]} == REF_METRICS[name]


def test_interpreted_path_equals_reference() -> None:
    code = ('import numpy as np, test.support.make_offline_reference as m\n'
            'import auv_common.jit as j; assert not j.JIT_AVAILABLE\n'
            'ref = np.load(m.DATA / "offline_reference.npz")\n'
            'cols, _ = m.record("V-5")\n'
            'for c in m.COLUMNS: np.testing.assert_array_equal(cols[c], ref["V-5/" + c])\n')
    env = {**os.environ, 'AUV_NO_JIT': '1', 'PYTHONPATH': str(REPO)}
    res = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         timeout=120, check=False)
    assert res.returncode == 0, res.stderr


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
