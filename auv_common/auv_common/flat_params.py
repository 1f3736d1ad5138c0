"""Frozen parameter dataclasses -> flat ``prefix.field`` dictionaries (ROS parameters).

The mission runner writes a node's parameters with :func:`to_flat` from the very objects the
offline simulator uses; the nodes declare the same names. Nested dataclasses get a nested
prefix, enums travel as their value, tuples as lists; ``None`` fields are left out. The
names are :mod:`auv_common.param_schema`'s (a field's metadata ``name`` renames it).
Pure: no ROS import.
"""
from __future__ import annotations

import dataclasses
import enum
from typing import Any

from auv_common.param_schema import param_name

__all__ = ['to_flat']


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
        name = f'{prefix}.{param_name(f)}' if prefix else param_name(f)
        if value is None:
            continue
        if dataclasses.is_dataclass(value):
            out.update(to_flat(value, name))
        else:
            out[name] = _plain(value)
    return out
