"""Lint and types as tests: ``ruff check .`` and ``mypy`` (configuration: ruff.toml, mypy.ini).

Both tools are pinned in requirements.txt / requirements.lock; any finding fails the test and
is printed. mypy is strict on the pure cores listed in mypy.ini.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from test.support.paths import REPO

BIN = Path(sys.executable).parent


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=300,
                          check=False)


def test_ruff_reports_nothing() -> None:
    run = _run([str(BIN / 'ruff'), 'check', '--no-cache', '.'])
    assert run.returncode == 0, run.stdout[-6000:] + run.stderr[-2000:]


def test_mypy_reports_nothing() -> None:
    run = _run([str(BIN / 'mypy'), '--cache-dir', str(REPO / '.mypy_cache')])
    assert run.returncode == 0, run.stdout[-6000:] + run.stderr[-2000:]
    assert 'Success: no issues found' in run.stdout
