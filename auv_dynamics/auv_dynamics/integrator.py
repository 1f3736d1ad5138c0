"""Fixed-step integrators for X_dot = f(X) (pure; inputs are never modified in place).

``IntegratorMode.RK4`` is the default of the plant (classic 4th-order Runge-Kutta substeps);
``IntegratorMode.COTTLE1993`` reproduces Appendix A: one explicit Euler step per control step,
``X(i+1) = X(i) + X_dot(X(i)) * delt``.
"""
from __future__ import annotations

from collections.abc import Callable
from enum import Enum

import numpy as np
from numpy.typing import NDArray

__all__ = ['IntegratorMode', 'rk4_step', 'euler_step']

FloatArray = NDArray[np.float64]


class IntegratorMode(Enum):
    """How the plant integrates between two commands."""

    RK4 = 'rk4'
    COTTLE1993 = 'cottle1993'


def rk4_step(f: Callable[[FloatArray], FloatArray], x: FloatArray, dt: float) -> FloatArray:
    """One classic RK4 step of length ``dt``; returns a new array."""
    x = np.asarray(x, dtype=np.float64)
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(f: Callable[[FloatArray], FloatArray], x: FloatArray, dt: float) -> FloatArray:
    """One explicit Euler step of length ``dt`` (Appendix A); returns a new array."""
    x = np.asarray(x, dtype=np.float64)
    return x + dt * f(x)
