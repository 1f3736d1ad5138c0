"""AUV II horizontal-plane equations of motion (Cottle 1993, III-1 .. III-5, III-17, III-23).

State ``X = [U, V, R, psi, x, y]``: surge and sway speed relative to the water (m/s,
base_link_frd), yaw rate (rad/s, positive clockwise seen from above), heading psi (rad, map_ned,
clockwise from north) and position x north, y east (m, map_ned).
Control ``delta = [n^2, DRb, DRs]``: propeller rpm squared (rpm^2), bow and stern rudder (rad).

Two equivalent implementations:

- numpy matrix forms (:func:`mass_matrix`, :func:`forcing`, :func:`input_matrix`,
  :func:`jacobian`, :func:`derivatives`) in the thesis' notation, for tests and clarity;
- :class:`ScalarModel`, the same equations in plain float math (a numpy call costs ~1 us), used
  by the plant's integrator and the autopilot's hot path. A test checks they agree to 1e-12.
  Its equations are :func:`scalar_derivatives`, compiled by ``auv_common.jit`` (numba)
  so that the plant's RK4 loop (``plant.rk4_hold``) runs compiled.
"""
from __future__ import annotations

import math
from typing import cast
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from auv_common.jit import jit
from auv_dynamics.params import Current, VehicleParams

__all__ = [
    'ScalarModel',
    'derivatives',
    'forcing',
    'free_accelerations',
    'input_matrix',
    'jacobian',
    'mass_matrix',
    'scalar_derivatives',
]

Coefficients = tuple[float, float, float, float, float, float, float, float, float, float,
                     float, float, float, float]

FloatArray = NDArray[np.float64]
_NO_CURRENT = Current()


def mass_matrix(p: VehicleParams) -> FloatArray:
    """M of III-3: diag(m - X_Udot, m - Y_Vdot, Izz - N_Rdot, 1, 1, 1)."""
    return np.diag([p.mass_kg - p.x_udot_kg, p.mass_kg - p.y_vdot_kg,
                    p.izz_kg_m2 - p.n_rdot_kg_m2, 1.0, 1.0, 1.0])


def forcing(x: FloatArray, p: VehicleParams) -> FloatArray:
    """F(X) of III-3 (surge, sway, yaw forces without control; kinematics III-2)."""
    u, v, r, psi = float(x[0]), float(x[1]), float(x[2]), float(x[3])
    m = p.mass_kg
    c, s = math.cos(psi), math.sin(psi)
    return np.array([
        m * v * r - p.x_uu_kg_per_m * u * abs(u),
        -m * r * u + p.y_v_kg_per_m * v * u + p.y_r_kg * r * u,
        p.n_v_kg * v * u + p.n_r_kg_m * r * u,
        r,
        u * c - v * s,
        u * s + v * c,
    ])


def input_matrix(x: FloatArray, p: VehicleParams) -> FloatArray:
    """G(X) of III-23 (independent bow and stern rudders); columns [n^2, DRb, DRs]."""
    u2 = float(x[0]) ** 2
    g = np.zeros((6, 3))
    g[0, 0] = p.x_prop_n_per_rpm2
    g[1, 1], g[1, 2] = u2 * p.y_drb_kg_per_m, u2 * p.y_drs_kg_per_m
    g[2, 1], g[2, 2] = u2 * p.n_drb_kg, u2 * p.n_drs_kg
    return g


def jacobian(x: FloatArray, p: VehicleParams) -> FloatArray:
    """Fx = dF/dX of III-17."""
    u, v, r, psi = float(x[0]), float(x[1]), float(x[2]), float(x[3])
    m = p.mass_kg
    c, s = math.cos(psi), math.sin(psi)
    yv, yr, nv, nr = p.y_v_kg_per_m, p.y_r_kg, p.n_v_kg, p.n_r_kg_m
    fx = np.zeros((6, 6))
    fx[0, :3] = (-2.0 * p.x_uu_kg_per_m * abs(u), m * r, m * v)
    fx[1, :3] = (-m * r + yv * v + yr * r, yv * u, (yr - m) * u)
    fx[2, :3] = (nv * v + nr * r, nv * u, nr * u)
    fx[3, 2] = 1.0
    fx[4, :4] = (c, -s, 0.0, -u * s - v * c)
    fx[5, :4] = (s, c, 0.0, u * c - v * s)
    return fx


def derivatives(x: FloatArray, delta: FloatArray, p: VehicleParams,
                current: Current = _NO_CURRENT) -> FloatArray:
    """X_dot = M^-1 (F(X) + G(X) delta) (III-5), plus the uniform current on x_dot, y_dot."""
    xdot = np.linalg.solve(mass_matrix(p), forcing(x, p) + input_matrix(x, p) @ delta)
    xdot[4] += current.x_m_s
    xdot[5] += current.y_m_s
    return cast('FloatArray', xdot)


@dataclass(frozen=True)
class ScalarModel:
    """III-1 .. III-5 in plain float math, with M^-1 folded into the coefficients.

    Build with :meth:`from_params`. Every attribute is a coefficient of ``VehicleParams``
    (or its quotient by a diagonal of M); nothing here is a plant constant of its own.
    """

    inv_mx: float
    inv_my: float
    inv_iz: float
    mass: float
    xuu: float
    xprop: float
    yv: float
    yr: float
    nv: float
    nr: float
    ydrb: float
    ydrs: float
    ndrb: float
    ndrs: float

    @classmethod
    def from_params(cls, p: VehicleParams) -> ScalarModel:
        """Coefficients of ``p`` (SI)."""
        return cls(
            inv_mx=1.0 / (p.mass_kg - p.x_udot_kg), inv_my=1.0 / (p.mass_kg - p.y_vdot_kg),
            inv_iz=1.0 / (p.izz_kg_m2 - p.n_rdot_kg_m2), mass=p.mass_kg, xuu=p.x_uu_kg_per_m,
            xprop=p.x_prop_n_per_rpm2, yv=p.y_v_kg_per_m, yr=p.y_r_kg, nv=p.n_v_kg,
            nr=p.n_r_kg_m, ydrb=p.y_drb_kg_per_m, ydrs=p.y_drs_kg_per_m, ndrb=p.n_drb_kg,
            ndrs=p.n_drs_kg)

    def free_accelerations(self, u: float, v: float, r: float) -> tuple[float, float, float]:
        """Rows 1..3 of M^-1 F(X): (U_dot, V_dot, R_dot) with zero control."""
        return free_accelerations(self.coefficients, u, v, r)

    @property
    def coefficients(self) -> Coefficients:
        """The coefficients in field order (the first argument of :func:`scalar_derivatives`)."""
        return (self.inv_mx, self.inv_my, self.inv_iz, self.mass, self.xuu, self.xprop,
                self.yv, self.yr, self.nv, self.nr, self.ydrb, self.ydrs, self.ndrb, self.ndrs)

    def derivatives(self, u: float, v: float, r: float, psi: float, n2: float, drb: float,
                    drs: float, cx: float = 0.0,
                    cy: float = 0.0) -> tuple[float, float, float, float, float, float]:
        """X_dot of III-5 (with current ``cx, cy`` on x_dot, y_dot), as a tuple of floats."""
        return scalar_derivatives(self.coefficients, float(u), float(v), float(r), float(psi),
                                  float(n2), float(drb), float(drs), float(cx), float(cy))


@jit
def free_accelerations(k: tuple[float, ...] | FloatArray, u: float, v: float,
                       r: float) -> tuple[float, float, float]:
    """Rows 1..3 of M^-1 F(X) with zero control; ``k`` starts with
    :attr:`ScalarModel.coefficients` (the autopilot's law passes its constants after them)."""
    inv_mx, inv_my, inv_iz, m, xuu = k[0], k[1], k[2], k[3], k[4]
    yv, yr, nv, nr = k[6], k[7], k[8], k[9]
    return ((m * v * r - xuu * u * abs(u)) * inv_mx,
            (-m * r * u + yv * v * u + yr * r * u) * inv_my,
            (nv * v * u + nr * r * u) * inv_iz)


@jit
def scalar_derivatives(k: Coefficients, u: float, v: float, r: float, psi: float, n2: float,
                       drb: float, drs: float, cx: float,
                       cy: float) -> tuple[float, float, float, float, float, float]:
    """X_dot of III-5 in float math; ``k`` = :attr:`ScalarModel.coefficients`."""
    inv_mx, inv_my, inv_iz, m, xuu, xprop, yv, yr, nv, nr, ydrb, ydrs, ndrb, ndrs = k
    u2 = u * u
    c, s = math.cos(psi), math.sin(psi)
    return ((m * v * r - xuu * u * abs(u) + xprop * n2) * inv_mx,
            (-m * r * u + yv * v * u + yr * r * u + u2 * (ydrb * drb + ydrs * drs)) * inv_my,
            (nv * v * u + nr * r * u + u2 * (ndrb * drb + ndrs * drs)) * inv_iz,
            r,
            u * c - v * s + cx,
            u * s + v * c + cy)
