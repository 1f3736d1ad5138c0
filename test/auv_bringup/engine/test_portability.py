"""Portability guard: no result depends on numpy's OpenBLAS kernel.

numpy's bundled OpenBLAS picks its kernel per CPU (FMA or not, vector width), so a result
computed through numpy's BLAS may differ in its last bits from one machine to another. The
per-step math is written out in fixed-order floats instead (docs/performance.md,
"Determinism and portability"); this guard checks it on this machine by forcing another
kernel that the CPU can run (``OPENBLAS_CORETYPE=Sandybridge`` needs AVX, ``Prescott`` SSE3,
``pni`` in /proc/cpuinfo):

- the reference, kalman2 and kernel tests run once more under it, in a subprocess, and pass;
- trajectories recorded under every such kernel equal this process' bit for bit.

Each subprocess first asserts that its kernel really is another one than this process'.

Besides, the recorded references hold within their tolerances on an emulated older CPU: that
kernel together with glibc's libm variants for a CPU without AVX2 and FMA
(``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA``) and numpy's baseline loops instead of its
AVX2/AVX-512 ones (``NPY_DISABLE_CPU_FEATURES=X86_V3``). There the last bits do differ
(``sin``, ``cos``, ``atan2``, ``exp``, ``log`` round differently), so only the tolerances are
asserted.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test.support.blas_kernel import cpu_flags, openblas_corename, other_kernels
from test.support.make_offline_reference import COLUMNS, record
from test.support.paths import REPO

HERE = openblas_corename()
#: the kernels this CPU can run besides this process' (each checked again in its subprocess)
OTHERS = other_kernels()
#: the recorded-reference and kalman2 tests, and the path generator's compiled step against its
#: float oracle (the compiled-against-interpreted kernel tests compute nothing through BLAS;
#: whole missions under every other kernel are compared below)
RERUN = ('test/auv_bringup/engine/test_offline_reference.py',
         'test/auv_sonar_sim/test_sonar_fast_paths.py',
         'test/auv_guidance/test_guidance_path_generator_fast.py')
CASES = ('IV-4', 'V-5_s3_cottle1993_150s', 'V-5_s7_lags_noise', 'V-1_cottle1993_euler')
PLANNED = 'planned_ten_random_mines.yaml'

# run first in every subprocess: the forced kernel is in effect, and it is not this process'
_SWITCHED = ('import sys; sys.path.insert(0, {test!r})\n'
             'from test.support.blas_kernel import openblas_corename\n'
             'name = openblas_corename()\n'
             'assert name.lower() != {here!r}.lower(), f"OpenBLAS kernel not switched: {{name}}"\n'
             'print("OpenBLAS kernel:", name, flush=True)\n')


def _env(kernel: str) -> dict[str, str]:
    return {**os.environ, 'OPENBLAS_CORETYPE': kernel, 'PYTHONPATH': str(REPO)}


def _planned() -> dict[str, np.ndarray]:
    from auv_bringup.engine.offline import run_offline
    from auv_bringup.scenario.overrides import load_scenario_with
    rec = run_offline(load_scenario_with(REPO / 'scenarios' / PLANNED, [], None))
    return {c: np.asarray(getattr(rec, c)) for c in COLUMNS}


def test_another_kernel_is_available() -> None:
    """This CPU can run at least one other kernel (else the guard would check nothing)."""
    assert OTHERS, (HERE, sorted(cpu_flags() & {'avx', 'pni'}))


@pytest.mark.parametrize('kernel', OTHERS[:1])
def test_reference_and_kernel_tests_pass_under_another_kernel(kernel: str) -> None:
    """The recorded-reference, kalman2 and path-generator kernel tests, once more under another
    OpenBLAS kernel (one subprocess, the kernel checked first)."""
    code = _SWITCHED.format(test=str(REPO), here=HERE) + (
        'import pytest\n'
        f'sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *{list(RERUN)!r}]))\n')
    res = subprocess.run([sys.executable, '-c', code], cwd=REPO, env=_env(kernel),
                         capture_output=True, text=True, timeout=900, check=False)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]
    assert 'OpenBLAS kernel: ' in res.stdout and ' passed' in res.stdout
    assert ' failed' not in res.stdout and ' skipped' not in res.stdout, res.stdout[-2000:]


@pytest.mark.parametrize('kernel', OTHERS)
def test_trajectories_are_bit_identical_under_another_kernel(kernel: str,
                                                             tmp_path: Path) -> None:
    """Reflexive (IMPROVED, COTTLE1993 with its dot products, a noisy sonar with the general
    Kalman path, Euler) and planned missions: every column bit for bit this process' (the same
    machine, another BLAS kernel)."""
    out = tmp_path / 'records.npz'
    code = _SWITCHED.format(test=str(REPO), here=HERE) + (
        'import numpy as np, test.support.make_offline_reference as m\n'
        'import test.auv_bringup.engine.test_portability as t\n'
        'arrays = {}\n'
        f'for name in {CASES!r}:\n'
        '    cols, _ = m.record(name)\n'
        '    arrays.update({name + "/" + c: v for c, v in cols.items()})\n'
        'arrays.update({"planned/" + c: v for c, v in t._planned().items()})\n'
        'np.savez(sys.argv[1], **arrays)\n')
    res = subprocess.run([sys.executable, '-c', code, str(out)], cwd=REPO, env=_env(kernel),
                         capture_output=True, text=True, timeout=600, check=False)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    other = np.load(out)
    here = {name: record(name)[0] for name in CASES}
    here['planned'] = _planned()
    for name, cols in here.items():
        for c in COLUMNS:
            assert cols[c].tobytes() == other[f'{name}/{c}'].tobytes(), f'{name} {c} ({kernel})'


_LIBM = ('import math, hashlib\n'
         'print("libm:", hashlib.sha256(repr([f(0.001 * i + 0.3) for i in range(20000) '
         'for f in (math.sin, math.cos, math.exp)]).encode()).hexdigest())\n')


def _libm_digest(env: dict[str, str]) -> str:
    res = subprocess.run([sys.executable, '-c', _LIBM], env=env, capture_output=True,
                         text=True, timeout=60, check=True)
    return res.stdout.split('libm:')[1].strip()


def test_references_hold_on_an_emulated_older_cpu() -> None:
    """test_offline_reference.py's reference comparisons under another OpenBLAS kernel, libm's
    variants for a CPU without AVX2/FMA and numpy's baseline SIMD loops, in a subprocess that
    first checks that numpy's float64 ``sin`` loop is the baseline one (and, on a CPU with FMA,
    that libm's results changed)."""
    env = {**_env(OTHERS[0]), 'NPY_DISABLE_CPU_FEATURES': 'X86_V3',
           'GLIBC_TUNABLES': 'glibc.cpu.hwcaps=-AVX2,-FMA'}
    if 'fma' in cpu_flags():
        assert _libm_digest(env) != _libm_digest({**os.environ, 'PYTHONPATH': str(REPO)})
    code = _SWITCHED.format(test=str(REPO), here=HERE) + (
        'import numpy as np, pytest\n'
        'info = np._core._multiarray_umath.__cpu_targets_info__\n'
        'assert info["sin"]["dd"]["current"].startswith("baseline"), info["sin"]\n'
        'sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", '
        '"test/auv_bringup/engine/test_offline_reference.py", '
        '"-k", "matches_reference or catches"]))\n')
    res = subprocess.run([sys.executable, '-c', code], cwd=REPO, env=env, capture_output=True,
                         text=True, timeout=600, check=False)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]
    assert ' passed' in res.stdout and ' failed' not in res.stdout, res.stdout[-2000:]
