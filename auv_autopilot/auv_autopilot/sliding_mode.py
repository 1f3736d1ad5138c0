"""MIMO sliding-mode autopilot of Cottle (1993), III-14 .. III-29 with independent rudders.

Outputs Y = H X = [psi, x, y] (III-21, map_ned: x north, y east, psi clockwise from north),
controls delta = [n^2 (rpm^2), DRb, DRs (rad)] (III-23). With S = H M^-1 Fx M^-1 G:

    sigma = (H X - Yd) + lambda (H M^-1 F - Yd_dot)                              (III-14)
    delta = (lambda S)^-1 [(Yd_dot - H M^-1 F) + lambda (Yd_ddot - H M^-1 Fx M^-1 F)
                           - eta tanh(sigma / phi)]                               (III-24)

H M^-1 G = 0, so H X_dot = H M^-1 F and sigma has no control term (Appendix A). The heading
error is wrapped to [-pi, pi); tanh is element-wise (errata). The controller knows no current
(as the thesis), which gives the steady offset of figure III-6.

Low speed: S is singular at U = 0 (its rudder columns scale with U^2, III-28). Below
``min_speed_m_s`` the rudders are held at zero (they have < (0.1/0.6)^2 ~ 3 % of their cruise
authority there and the 1/U^2 law would only slam them between the limits) and only the speed
channel row of III-27, which does not depend on U, is applied; ``low_speed`` is then True.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from auv_autopilot.errors import AutopilotInputError, GainError
from auv_autopilot.gains import TEXT_GAINS, SlidingModeGains
from auv_dynamics.model import ScalarModel, input_matrix, jacobian, mass_matrix
from auv_dynamics.params import ActuatorLimits, VehicleParams
from auv_dynamics.plant import ActuatorCommand

__all__ = ['InverseMode', 'SlidingModeOutput', 'SlidingModeController',
           'transformation_matrix', 'H']

FloatArray = NDArray[np.float64]
_TWO_PI = 2.0 * math.pi
#: Output matrix of III-21.
H: FloatArray = np.eye(6)[3:6]


class InverseMode(Enum):
    """How (lambda H M^-1 Fx M^-1 G)^-1 is applied."""

    CLOSED_FORM = 'closed_form'  # III-27 / III-29 in scalar float math (default, fast)
    SOLVE = 'solve'  # numpy matrix forms and np.linalg.solve (reference)


@dataclass(frozen=True)
class SlidingModeOutput:
    """One evaluation of the law; arrays in channel order [heading, x, y] / [n^2, DRb, DRs].

    ``command`` is saturated: rpm = sqrt(clip(n^2, 0, rpm_max^2)) (sign-keeping if the
    controller allows reverse thrust), rudders clipped to +-rudder_limit_rad; ``saturated``
    flags which of [n^2, DRb, DRs] was clipped.
    """

    sigma: FloatArray
    delta_unsaturated: FloatArray
    command: ActuatorCommand
    saturated: tuple[bool, bool, bool]
    low_speed: bool


def transformation_matrix(x: FloatArray, p: VehicleParams,
                          lambda_: tuple[float, float, float]) -> FloatArray:
    """lambda H M^-1 Fx M^-1 G of III-26 (numpy matrix form)."""
    minv = np.linalg.inv(mass_matrix(p))
    s = np.diag(lambda_) @ H @ minv @ jacobian(x, p) @ minv @ input_matrix(x, p)
    return s


def _vector(name: str, value: FloatArray | tuple[float, ...], n: int) -> list[float]:
    if type(value) is tuple and len(value) == n and \
            all(type(e) is float and math.isfinite(e) for e in value):
        return list(value)  # floats as they are (the offline engine)
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (n,):
        raise AutopilotInputError(f'SlidingModeController.compute: {name} must have shape '
                                  f'({n},), got {a.shape}')
    if not np.all(np.isfinite(a)):
        raise AutopilotInputError(f'SlidingModeController.compute: {name} must be finite, got '
                                  f'{a.tolist()}')
    return a.tolist()  # type: ignore[no-any-return]


class SlidingModeController:
    """Sliding-mode autopilot; stateless, so one ``compute`` per control step."""

    def __init__(self, params: VehicleParams, gains: SlidingModeGains = TEXT_GAINS,
                 limits: ActuatorLimits = ActuatorLimits(), *, min_speed_m_s: float = 0.1,
                 inverse: InverseMode = InverseMode.CLOSED_FORM,
                 allow_reverse_thrust: bool = False) -> None:
        if not (math.isfinite(min_speed_m_s) and min_speed_m_s > 0.0):
            raise GainError(f'SlidingModeController.min_speed_m_s must be finite and > 0, got '
                            f'{min_speed_m_s!r}')
        if not isinstance(inverse, InverseMode):
            raise GainError(f'SlidingModeController.inverse must be an InverseMode, got '
                            f'{inverse!r}')
        self.params = params
        self.gains = gains
        self.limits = limits
        self.min_speed_m_s = float(min_speed_m_s)
        self.inverse = inverse
        self.allow_reverse_thrust = bool(allow_reverse_thrust)
        self._m = ScalarModel.from_params(params)
        m = self._m
        dr = m.ndrs * m.ydrb - m.ndrb * m.ydrs  # N_DRs Y_DRb - N_DRb Y_DRs (III-27)
        iz, my = 1.0 / m.inv_iz, 1.0 / m.inv_my
        # III-28's constants: M, Y_s, Y_b, N_s, N_b (each still to be divided by U^2).
        self._k_speed = 1.0 / (m.xprop * m.inv_mx)
        self._ys, self._yb = m.ydrs * iz / dr, m.ydrb * iz / dr
        self._ns, self._nb = m.ndrs * my / dr, m.ndrb * my / dr

    def compute(self, x: FloatArray | tuple[float, ...], yd: FloatArray | tuple[float, ...],
                yd_dot: FloatArray | tuple[float, ...],
                yd_ddot: FloatArray | tuple[float, ...]) -> SlidingModeOutput:
        """Control for state ``x`` = [U, V, R, psi, x, y] and the reference Yd = [psi, x, y]
        with its first and second time derivatives (map_ned, SI): arrays, or tuples of floats.

        Raises:
            AutopilotInputError: an input is not finite or has the wrong shape, or the law
                overflowed (the caller should then command a safe output).
        """
        u, v, r, psi, px, py = _vector('x', x, 6)
        yd_l, yd1, yd2 = _vector('yd', yd, 3), _vector('yd_dot', yd_dot, 3), \
            _vector('yd_ddot', yd_ddot, 3)
        lam, eta, phi = self.gains.lambda_, self.gains.eta, self.gains.phi
        m = self._m
        c, s = math.cos(psi), math.sin(psi)
        udf, vdf, rdf = m.free_accelerations(u, v, r)  # M^-1 F, rows 1..3
        hf = (r, u * c - v * s, u * s + v * c)  # H M^-1 F
        hff = (rdf,  # H M^-1 Fx M^-1 F (rows 4..6 of Fx, III-17)
               c * udf - s * vdf - (u * s + v * c) * r,
               s * udf + c * vdf + (u * c - v * s) * r)
        err = ((psi - yd_l[0] + math.pi) % _TWO_PI - math.pi, px - yd_l[1], py - yd_l[2])
        sigma = [err[i] + lam[i] * (hf[i] - yd1[i]) for i in range(3)]
        # w_i / lambda_i, where w = jdot + lambda jddot - eta tanh(sigma/phi) (III-25).
        wl = [((yd1[i] - hf[i]) + lam[i] * (yd2[i] - hff[i])
               - eta[i] * math.tanh(sigma[i] / phi[i])) / lam[i] for i in range(3)]
        low = abs(u) < self.min_speed_m_s
        if low:
            n2 = self._k_speed * (c * wl[1] + s * wl[2])
            drb = drs = 0.0
        elif self.inverse is InverseMode.CLOSED_FORM:
            n2 = self._k_speed * (c * wl[1] + s * wl[2])  # III-29 delta_1
            iu2 = 1.0 / (u * u)
            q = -s * wl[1] + c * wl[2]
            drb = (-self._ys * wl[0] + self._ns * q) * iu2  # III-29 delta_2 (errata 1/U^2)
            drs = (self._yb * wl[0] - self._nb * q) * iu2  # III-29 delta_3
        else:
            xa = np.array([u, v, r, psi, px, py])
            w = np.array([wl[i] * lam[i] for i in range(3)])
            n2, drb, drs = np.linalg.solve(transformation_matrix(xa, self.params, lam),
                                           w).tolist()
        if not all(math.isfinite(e) for e in (n2, drb, drs, *sigma)):
            raise AutopilotInputError('SlidingModeController.compute: the law overflowed '
                                      f'(delta={[n2, drb, drs]}) for x={[u, v, r, psi, px, py]}')
        return self._saturate(sigma, n2, drb, drs, low)

    def _saturate(self, sigma: list[float], n2: float, drb: float, drs: float,
                  low: bool) -> SlidingModeOutput:
        lim = self.limits
        n2max = lim.rpm_max * lim.rpm_max
        n2lo = -n2max if self.allow_reverse_thrust else 0.0
        n2c = min(max(n2, n2lo), n2max)
        rpm = math.copysign(math.sqrt(abs(n2c)), n2c) if n2c < 0.0 else math.sqrt(n2c)
        rl = lim.rudder_limit_rad
        cmd = ActuatorCommand(rpm=rpm, bow_rudder_rad=min(max(drb, -rl), rl),
                              stern_rudder_rad=min(max(drs, -rl), rl))
        return SlidingModeOutput(
            sigma=np.array(sigma), delta_unsaturated=np.array([n2, drb, drs]), command=cmd,
            saturated=(n2c != n2, abs(drb) > rl, abs(drs) > rl), low_speed=low)
