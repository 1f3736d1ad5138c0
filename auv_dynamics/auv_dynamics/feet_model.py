"""Reference model in the thesis' feet / slugs / lbf, written as Appendix A does (tests only).

The same equations as :mod:`auv_dynamics.model` (III-3 with the independent-rudder G of III-23),
built independently from Appendix A's coefficients in feet, so that a test can check the SI
conversion by comparing motions. State X_ft = [U ft/s, V ft/s, R rad/s, psi rad, x ft, y ft].
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from auv_dynamics.integrator import rk4_step
from auv_dynamics.params import thesis_feet_coefficients

__all__ = ['derivatives_ft', 'simulate_ft']

FloatArray = NDArray[np.float64]


def derivatives_ft(x: FloatArray, delta: FloatArray, *,
                   current_ft_s: tuple[float, float] = (0.0, 0.0)) -> FloatArray:
    """X_dot = inv(M) (F + G delta) in feet, Appendix A's matrices (delta = [n^2, DRb, DRs])."""
    k = thesis_feet_coefficients()
    mass = k['mass']
    u, v, r, psi = x[0], x[1], x[2], x[3]
    m = np.diag([mass - k['xudot'], mass - k['yvdot'], k['izz'] - k['nrdot'], 1.0, 1.0, 1.0])
    f = np.array([mass * v * r - k['xuu'] * u * abs(u),
                  -mass * r * u + k['yv'] * v * u + k['yr'] * r * u,
                  k['nv'] * v * u + k['nr'] * r * u,
                  r,
                  u * math.cos(psi) - v * math.sin(psi),
                  u * math.sin(psi) + v * math.cos(psi)])
    g = np.array([[k['xprop'], 0.0, 0.0],
                  [0.0, k['ydrb'] * u**2, k['ydrs'] * u**2],
                  [0.0, k['ndrb'] * u**2, k['ndrs'] * u**2],
                  [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    xdot = np.linalg.inv(m) @ (f + g @ np.asarray(delta, dtype=np.float64))
    cur = np.array([0.0, 0.0, 0.0, 0.0, current_ft_s[0], current_ft_s[1]])
    return xdot + cur  # type: ignore[no-any-return]


def simulate_ft(x0: FloatArray, commands: Sequence[tuple[float, float, float]], *,
                dt_control_s: float, dt_s: float,
                current_ft_s: tuple[float, float] = (0.0, 0.0)) -> FloatArray:
    """RK4 in feet under a zero-order hold of (rpm, DRb, DRs); returns states (len+1, 6)."""
    n_sub = round(dt_control_s / dt_s)
    h = dt_control_s / n_sub
    out = [np.asarray(x0, dtype=np.float64)]
    for rpm, drb, drs in commands:
        delta = np.array([rpm * abs(rpm), drb, drs])
        x = out[-1]

        def f(s: FloatArray, d: FloatArray = delta) -> FloatArray:
            return derivatives_ft(s, d, current_ft_s=current_ft_s)
        for _ in range(n_sub):
            x = rk4_step(f, x, h)
        out.append(x)
    return np.array(out)
