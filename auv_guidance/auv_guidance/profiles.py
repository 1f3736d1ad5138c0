"""Prescribed-curvature reference paths (Cottle 1993, figures III-1 .. III-6).

A profile gives the path curvature kappa(s) as a function of arc length s (from the start of
the path); the path itself is dead-reckoned by :func:`auv_guidance.kinematics.advance` and the
references come from :func:`auv_guidance.kinematics.reference` (map_ned: x north, y east,
heading clockwise from north).

Kinds: ZERO (straight, III-1/III-6), CONSTANT (circle, III-5), SINUSOID (III-2/III-3) and
SAWTOOTH (III-4). "Sawtooth" is read as a triangle wave of curvature: continuous kappa with a
piecewise-constant, discontinuous dkappa/ds, which is what the text says figure III-4 tests
(a path generator that integrates dkappa/ds cannot produce a jump in kappa itself).

Each step advances the path with the secant slope (kappa(s+ds) - kappa(s))/ds and then sets
kappa to kappa(s+ds) exactly, so the curvature never drifts from the profile; the reference
carries the analytic dkappa/ds(s) for its heading acceleration (IV-20).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum

from auv_common.param_schema import meta
from auv_guidance.kinematics import KinematicsMode, PathState, Reference, advance, reference

__all__ = ['ProfileKind', 'CurvatureProfile', 'ProfileReferenceGenerator',
           'generate_references', 'ProfileError']


class ProfileError(ValueError):
    """A curvature profile or generator option is out of range."""


class ProfileKind(Enum):
    """Shape of kappa(s)."""

    ZERO = 'zero'
    CONSTANT = 'constant'
    SINUSOID = 'sinusoid'
    SAWTOOTH = 'sawtooth'


@dataclass(frozen=True)
class CurvatureProfile:
    """kappa(s) (1/m) over arc length s (m).

    ZERO: 0. CONSTANT: ``amplitude_per_m`` (signed; > 0 turns to starboard).
    SINUSOID: A sin(2 pi s / wavelength + phase). SAWTOOTH: triangle wave of amplitude A and
    period ``wavelength_m`` with the same phase convention (0 at s = 0, rising).
    """

    kind: ProfileKind = field(metadata=meta('curvature profile kind'))
    amplitude_per_m: float = field(default=0.0, metadata=meta(
        'curvature amplitude A (> 0: starboard)', '1/m'))
    wavelength_m: float = field(default=1.0, metadata=meta(
        'sinusoid / sawtooth period in arc length', 'm', gt=0.0))
    phase_rad: float = field(default=0.0, metadata=meta(
        'sinusoid / sawtooth phase at s = 0', 'rad'))

    def __post_init__(self) -> None:
        if not isinstance(self.kind, ProfileKind):
            raise ProfileError(f'CurvatureProfile.kind must be a ProfileKind, got {self.kind!r}')
        for name in ('amplitude_per_m', 'phase_rad'):
            if not math.isfinite(getattr(self, name)):
                raise ProfileError(f'CurvatureProfile.{name} must be finite, got '
                                   f'{getattr(self, name)!r}')
        if not (math.isfinite(self.wavelength_m) and self.wavelength_m > 0.0):
            raise ProfileError('CurvatureProfile.wavelength_m must be finite and > 0, got '
                               f'{self.wavelength_m!r}')

    def _frac(self, s_m: float) -> float:
        return (s_m / self.wavelength_m + self.phase_rad / (2.0 * math.pi)) % 1.0

    def kappa(self, s_m: float) -> float:
        """Curvature (1/m) at arc length ``s_m``."""
        a = self.amplitude_per_m
        if self.kind is ProfileKind.ZERO:
            return 0.0
        if self.kind is ProfileKind.CONSTANT:
            return a
        if self.kind is ProfileKind.SINUSOID:
            return a * math.sin(2.0 * math.pi * s_m / self.wavelength_m + self.phase_rad)
        p = self._frac(s_m)
        if p < 0.25:
            return a * 4.0 * p
        if p < 0.75:
            return a * (2.0 - 4.0 * p)
        return a * (4.0 * p - 4.0)

    def dkds(self, s_m: float) -> float:
        """dkappa/ds (1/m^2) at ``s_m`` (right-hand derivative at the sawtooth's corners)."""
        a = self.amplitude_per_m
        if self.kind in (ProfileKind.ZERO, ProfileKind.CONSTANT):
            return 0.0
        k = 2.0 * math.pi / self.wavelength_m
        if self.kind is ProfileKind.SINUSOID:
            return a * k * math.cos(k * s_m + self.phase_rad)
        p = self._frac(s_m)
        slope = 4.0 * a / self.wavelength_m
        return -slope if 0.25 <= p < 0.75 else slope


class ProfileReferenceGenerator:
    """Streaming references along a prescribed-curvature path at constant speed.

    ``step()`` returns the reference at the current path state (time t_k) and then advances
    the path by ``dt_s``. The start's curvature is replaced by ``profile.kappa(0)``; arc
    length for the profile is measured from ``start.s_m``.
    """

    def __init__(self, profile: CurvatureProfile, *, start: PathState, speed_m_s: float,
                 dt_s: float = 0.1, mode: KinematicsMode = KinematicsMode.EXACT) -> None:
        if not (math.isfinite(speed_m_s) and speed_m_s > 0.0):
            raise ProfileError(f'speed_m_s must be finite and > 0, got {speed_m_s!r}')
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ProfileError(f'dt_s must be finite and > 0, got {dt_s!r}')
        self.profile = profile
        self.speed_m_s = float(speed_m_s)
        self.dt_s = float(dt_s)
        self.mode = mode
        self._s0 = start.s_m
        self._state = replace(start, kappa_per_m=profile.kappa(0.0))
        self._previous: Reference | None = None

    @property
    def state(self) -> PathState:
        """The path state whose reference the next ``step()`` returns."""
        return self._state

    def step(self) -> Reference:
        """Reference at the current state; then advance one ``dt_s``."""
        st = self._state
        s_rel = st.s_m - self._s0
        ds = self.speed_m_s * self.dt_s
        ref = reference(st, speed_m_s=self.speed_m_s, speed_rate_m_s2=0.0,
                        dkds_per_m2=self.profile.dkds(s_rel), dt_s=self.dt_s, mode=self.mode,
                        previous=self._previous)
        k_next = self.profile.kappa(s_rel + ds)
        nxt = advance(st, speed_m_s=self.speed_m_s, dkds_per_m2=(k_next - st.kappa_per_m) / ds,
                      dt_s=self.dt_s, mode=self.mode)
        self._state = PathState.of(nxt.x_m, nxt.y_m, nxt.theta_rad, k_next, nxt.s_m, nxt.t_s)
        self._previous = ref
        return ref


def generate_references(profile: CurvatureProfile, *, start: PathState, speed_m_s: float,
                        dt_s: float = 0.1, duration_s: float,
                        mode: KinematicsMode = KinematicsMode.EXACT) -> list[Reference]:
    """round(duration_s / dt_s) references at t = start.t_s + k dt_s (one per control step)."""
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ProfileError(f'duration_s must be finite and > 0, got {duration_s!r}')
    gen = ProfileReferenceGenerator(profile, start=start, speed_m_s=speed_m_s, dt_s=dt_s,
                                    mode=mode)
    return [gen.step() for _ in range(max(1, round(duration_s / dt_s)))]
