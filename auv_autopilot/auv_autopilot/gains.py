"""Sliding-mode design parameters lambda, eta, phi (Cottle 1993, III-30 .. III-32), SI.

Channel order is [heading, x, y] everywhere (Y = [psi, x, y], III-21).
Units: lambda in s; eta in (rad/s, m/s, m/s); phi in (rad, m, m).
The thesis gives eta and phi of the x, y channels in feet (10 ft/s, 10 ft); here they are
converted once through :mod:`auv_common.units` (10 ft = 3.048 m). Only tanh(sigma/phi) and
eta/phi matter in the linear region, so the behaviour equals the thesis'.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from auv_autopilot.errors import GainError
from auv_common.param_schema import meta
from auv_common.units import ft

__all__ = ['SlidingModeGains', 'TEXT_GAINS', 'APPENDIX_A_GAINS']

_FT10 = ft(10.0)


def _triple(name: str, value: Sequence[float]) -> tuple[float, float, float]:
    try:
        t = tuple(float(e) for e in value)
    except (TypeError, ValueError) as exc:
        raise GainError(f'SlidingModeGains.{name} must be 3 numbers, got {value!r}') from exc
    if len(t) != 3 or not all(math.isfinite(e) and e > 0.0 for e in t):
        raise GainError(f'SlidingModeGains.{name} must be 3 finite numbers > 0 '
                        f'([heading, x, y]), got {value!r}')
    return t[0], t[1], t[2]


@dataclass(frozen=True)
class SlidingModeGains:
    """Diagonals of lambda (s), eta (rad/s, m/s, m/s) and phi (rad, m, m); [heading, x, y].

    The defaults are the text's III-30 .. III-32 in SI (:data:`TEXT_GAINS`).
    """

    lambda_: tuple[float, float, float] = field(default=(0.075, 5.0, 5.0), metadata=meta(
        'lambda diagonal [heading, x, y]', 's', gt=0.0, name='lambda'))
    eta: tuple[float, float, float] = field(default=(1.0, _FT10, _FT10), metadata=meta(
        'eta diagonal [heading, x, y]', 'rad/s, m/s, m/s', gt=0.0))
    phi: tuple[float, float, float] = field(default=(1.0, _FT10, _FT10), metadata=meta(
        'phi diagonal [heading, x, y]', 'rad, m, m', gt=0.0))

    def __post_init__(self) -> None:
        for name in ('lambda_', 'eta', 'phi'):
            object.__setattr__(self, name, _triple(name, getattr(self, name)))

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> SlidingModeGains:
        """From a mapping with keys ``lambda_``, ``eta``, ``phi`` (missing ones default)."""
        return cls(**{k: tuple(data[k]) for k in ('lambda_', 'eta', 'phi') if k in data})


#: III-30 .. III-32 (the text; smooth tracking at 10 Hz). The default.
TEXT_GAINS = SlidingModeGains()
#: Appendix A's EQNX3O2M.M values (chatter on the heading channel at 10 Hz, see errata).
APPENDIX_A_GAINS = SlidingModeGains(lambda_=(0.5, 5.0, 5.0), eta=(20.0, _FT10, _FT10),
                                    phi=(1.0, _FT10, _FT10))
