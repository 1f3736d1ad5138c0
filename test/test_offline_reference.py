"""The compiled engine flies the missions recorded before it (test/data/offline_reference*).

The reference was recorded by test/make_offline_reference.py with the interpreted cores,
before the numba kernels (auv_dynamics.jit). Without fastmath the compiled float math is the
interpreted one, so trajectories and metrics must be equal bit for bit; the test also runs
with AUV_NO_JIT=1 (the interpreted path) in a subprocess.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from make_offline_reference import CASES, COLUMNS, record

DATA = Path(__file__).resolve().parent / 'data'
REF = np.load(DATA / 'offline_reference.npz')
REF_METRICS = json.loads((DATA / 'offline_reference_metrics.json').read_text())


@pytest.mark.parametrize('name', sorted(CASES))
def test_engine_equals_reference(name: str) -> None:
    cols, metrics = record(name)
    for c in COLUMNS:
        np.testing.assert_array_equal(cols[c], REF[f'{name}/{c}'], err_msg=f'{name} {c}')
    assert {k: metrics[k] for k in REF_METRICS[name]} == REF_METRICS[name]


def test_interpreted_path_equals_reference() -> None:
    code = ('import numpy as np, make_offline_reference as m\n'
            'import auv_dynamics.jit as j; assert not j.JIT_ENABLED\n'
            'ref = np.load(m.DATA / "offline_reference.npz")\n'
            'cols, _ = m.record("V-5")\n'
            'for c in m.COLUMNS: np.testing.assert_array_equal(cols[c], ref["V-5/" + c])\n')
    env = {**os.environ, 'AUV_NO_JIT': '1',
           'PYTHONPATH': str(Path(__file__).resolve().parent)}
    res = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         timeout=120, check=False)
    assert res.returncode == 0, res.stderr
