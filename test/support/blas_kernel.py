"""numpy's OpenBLAS kernel: which one this process uses, which others this CPU can run.

numpy's bundled OpenBLAS (DYNAMIC_ARCH) picks its kernel per CPU at load time;
``OPENBLAS_CORETYPE`` forces another one. test_portability.py reruns the reference and kernel
tests under another kernel to show that no result depends on it.
"""
from __future__ import annotations

import ctypes
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

#: kernels to force (OPENBLAS_CORETYPE) and the /proc/cpuinfo flag each needs (Linux lists
#: SSE3 as ``pni``)
CANDIDATES = (('Sandybridge', 'avx'), ('Prescott', 'pni'))


def openblas_corename() -> str:
    """The OpenBLAS kernel numpy uses in this process (its ``openblas_get_corename``)."""
    libs = sorted((Path(np.__file__).resolve().parent.parent / 'numpy.libs')
                  .glob('libscipy_openblas*'))
    assert libs, 'numpy without its bundled scipy-openblas'
    lib = ctypes.CDLL(str(libs[0]))
    for name in ('scipy_openblas_get_corename64_', 'scipy_openblas_get_corename',
                 'openblas_get_corename64_', 'openblas_get_corename'):
        fn = getattr(lib, name, None)
        if fn is not None:
            fn.restype = ctypes.c_char_p
            return str(fn().decode())
    raise AssertionError(f'no openblas_get_corename in {libs[0]}')


def cpu_flags() -> set[str]:
    """The CPU's feature flags (the first processor's ``flags`` line of /proc/cpuinfo)."""
    for line in Path('/proc/cpuinfo').read_text().splitlines():
        if line.startswith('flags'):
            return set(line.split(':', 1)[1].split())
    return set()


def corename_under(kernel: str) -> str:
    """The kernel OpenBLAS loads in a fresh process with ``OPENBLAS_CORETYPE=kernel`` (its
    name may differ from the one asked for: ``Prescott`` reports ``Katmai`` here)."""
    code = (f'import sys; sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})\n'
            'from blas_kernel import openblas_corename; print(openblas_corename())\n')
    res = subprocess.run([sys.executable, '-c', code], env={**os.environ,
                         'OPENBLAS_CORETYPE': kernel}, capture_output=True, text=True,
                         timeout=60, check=True)
    return res.stdout.strip()


def other_kernels() -> list[str]:
    """The CANDIDATES this CPU can run whose kernel is not this process' one."""
    here, flags = openblas_corename().lower(), cpu_flags()
    return [k for k, flag in CANDIDATES if flag in flags and corename_under(k).lower() != here]
