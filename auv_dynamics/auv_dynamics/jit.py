"""``@jit``: compile a pure-core function with numba when it is importable, else leave it as is.

The decorated function stays the one implementation: nodes, ``auv-sim`` and campaigns all call
it, compiled or not. Compilation is ``numba.njit(cache=True)`` without fastmath (IEEE
semantics, no reassociation or fused multiply-add), so compiled and interpreted calls give
the same floats. The compiled code is cached beside the module (in the installed package);
when that directory is not writable, under ``$XDG_CACHE_HOME/auv_numba`` (``NUMBA_CACHE_DIR``).
``AUV_NO_JIT=1`` disables compilation (for profiling or comparison).
"""
from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

__all__ = ['jit', 'JIT_ENABLED']

F = TypeVar('F', bound=Callable[..., Any])


def _cache_dir_ok() -> None:
    """Point NUMBA_CACHE_DIR at the user cache when the package directory is read-only."""
    if 'NUMBA_CACHE_DIR' in os.environ:
        return
    here = Path(__file__).resolve().parent
    if not os.access(here, os.W_OK):
        base = Path(os.environ.get('XDG_CACHE_HOME', Path.home() / '.cache'))
        os.environ['NUMBA_CACHE_DIR'] = str(base / 'auv_numba')


_njit: Callable[..., Any] | None = None
if os.environ.get('AUV_NO_JIT', '') in ('', '0'):
    _cache_dir_ok()
    try:
        from numba import njit as _numba_njit
        _njit = _numba_njit
    except ImportError:  # pragma: no cover - numba is pinned; plain Python still works
        _njit = None

JIT_ENABLED = _njit is not None


def jit(fn: F) -> F:
    """``fn`` compiled (nopython, cached, no fastmath) when numba is available."""
    if _njit is None:
        return fn
    return _njit(cache=True, fastmath=False)(fn)  # type: ignore[no-any-return]
