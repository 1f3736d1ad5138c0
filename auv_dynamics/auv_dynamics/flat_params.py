"""Frozen parameter dataclasses <-> flat ``prefix.field`` dictionaries (ROS parameters).

The mission runner writes a node's parameters with :func:`to_flat` from the very objects the
offline simulator uses; the node rebuilds them with :func:`from_flat`. Nested dataclasses get
a nested prefix, enums travel as their value, tuples as lists; ``None`` fields are left out.
Pure: no ROS import.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

__all__ = ['to_flat', 'from_flat', 'flat_defaults']

_T = TypeVar('_T')


def _plain(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, tuple):
        return [float(v) for v in value]
    if isinstance(value, bool | str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    raise TypeError(f'cannot flatten a {type(value).__name__}')


def to_flat(obj: Any, prefix: str, *, skip: set[str] | None = None) -> dict[str, Any]:
    """``{prefix.field: value}`` for every init field of dataclass ``obj`` (recursively),
    except the names in ``skip``."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        if not f.init or f.name == '_' or f.name in (skip or ()):
            continue
        value = getattr(obj, f.name)
        name = f'{prefix}.{f.name}' if prefix else f.name
        if value is None:
            continue
        if dataclasses.is_dataclass(value):
            out.update(to_flat(value, name))
        else:
            out[name] = _plain(value)
    return out


def flat_defaults(cls: type, prefix: str) -> dict[str, Any]:
    """:func:`to_flat` of ``cls()`` (every field must have a default)."""
    return to_flat(cls(), prefix)


def _coerce(value: Any, hint: Any, name: str) -> Any:
    if typing.get_origin(hint) in (typing.Union, __import__('types').UnionType):
        hint = next(a for a in typing.get_args(hint) if a is not type(None))
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        try:
            return hint(value)
        except ValueError:
            allowed = [m.value for m in hint]
            raise ValueError(f'parameter {name} must be one of {allowed}, got {value!r}') \
                from None
    if typing.get_origin(hint) is tuple:
        return tuple(float(v) for v in value)
    if hint is float:
        v = float(value)
        if not math.isfinite(v):
            raise ValueError(f'parameter {name} must be finite, got {value!r}')
        return v
    if hint is int:
        return int(value)
    if hint is bool:
        return bool(value)
    return value


def from_flat(cls: type[_T], flat: Mapping[str, Any], prefix: str, **fixed: Any) -> _T:
    """Rebuild dataclass ``cls`` from ``flat``; missing keys take the field defaults.

    Raises:
        ValueError: a value does not convert, or the dataclass' own validation fails (the
            message names the parameter).
    """
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = dict(fixed)
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if not f.init or f.name == '_' or f.name in fixed:
            continue
        name = f'{prefix}.{f.name}' if prefix else f.name
        hint = hints[f.name]
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            kwargs[f.name] = from_flat(hint, flat, name)
        elif name in flat:
            kwargs[f.name] = _coerce(flat[name], hint, name)
    return cls(**kwargs)
