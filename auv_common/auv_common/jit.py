"""``@jit``: compile a pure-core function with numba when it is importable, else leave it as is.

The decorated function stays the one implementation: nodes, ``auv-sim`` and campaigns all call
it, compiled or not. Compilation is ``numba.njit(cache=True)`` without fastmath (IEEE
semantics, no reassociation or fused multiply-add), so compiled and interpreted calls give
the same floats (test/auv_bringup/engine/test_offline_reference.py).

Compilation is opt-in and lazy: :func:`enable_jit` (called by the offline engine,
``auv_bringup.engine.offline.run_offline``) allows it; numba is then imported (about 0.4 s) and the
decorated functions are compiled, or loaded from their cache, at the first call of any of
them. Nodes never enable it: a node spends its time in DDS, not in these functions, and its
start-up would grow by numba's import; the plain functions give the same floats. At that
first call every decorated function is compiled and the module globals that name one are
rebound to the compiled dispatcher, so compiled functions call each other compiled.
``.py_func`` is the plain Python function. The cache lives beside the module (in the
installed package); when that directory is not writable, under
``$XDG_CACHE_HOME/auv_numba`` (``NUMBA_CACHE_DIR``). ``AUV_NO_JIT=1`` keeps compilation off
even when enabled.
"""
from __future__ import annotations

import functools
import importlib.util
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

__all__ = ['JIT_AVAILABLE', 'enable_jit', 'jit', 'jit_active']

F = TypeVar('F', bound=Callable[..., Any])

JIT_AVAILABLE = os.environ.get('AUV_NO_JIT', '') in ('', '0') and \
    importlib.util.find_spec('numba') is not None
_STATE = {'enabled': False}


def enable_jit() -> bool:
    """Allow compilation in this process (no-op without numba or with AUV_NO_JIT=1)."""
    _STATE['enabled'] = JIT_AVAILABLE
    return JIT_AVAILABLE


def jit_active() -> bool:
    """Whether decorated functions run compiled in this process."""
    return _STATE['enabled']


class _Lazy:
    """A decorated function: its plain version until the first call, then compiled."""

    def __init__(self, fn: Callable[..., Any]) -> None:
        functools.update_wrapper(self, fn)
        self.py_func = fn
        self.compiled: Callable[..., Any] | None = None
        _REGISTRY.append(self)

    def __call__(self, *args: Any) -> Any:
        if self.compiled is not None:
            return self.compiled(*args)
        return _activate(self)(*args) if _STATE['enabled'] else self.py_func(*args)


_REGISTRY: list[_Lazy] = []


def _set_cache_dir() -> None:
    """Point NUMBA_CACHE_DIR at the user cache when the package directory is read-only."""
    if 'NUMBA_CACHE_DIR' in os.environ:
        return
    if not os.access(Path(__file__).resolve().parent, os.W_OK):
        base = Path(os.environ.get('XDG_CACHE_HOME', Path.home() / '.cache'))
        os.environ['NUMBA_CACHE_DIR'] = str(base / 'auv_numba')


def _activate(target: _Lazy) -> Callable[..., Any]:
    """Compile every decorated function not yet compiled; rebind their modules' globals."""
    _set_cache_dir()
    from numba import njit
    for lazy in _REGISTRY:
        if lazy.compiled is None:
            lazy.compiled = njit(cache=True, fastmath=False)(lazy.py_func)
    for lazy in _REGISTRY:
        g = lazy.py_func.__globals__
        for name, value in list(g.items()):
            if isinstance(value, _Lazy) and value.compiled is not None:
                g[name] = value.compiled
    assert target.compiled is not None
    return target.compiled


def jit(fn: F) -> F:
    """``fn``, compiled (nopython, cached, no fastmath) once :func:`enable_jit` was called."""
    if not JIT_AVAILABLE:
        return fn
    return cast(F, _Lazy(fn))
