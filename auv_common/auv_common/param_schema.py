"""Node parameters from frozen dataclasses: names, types, defaults, units, ranges (pure).

One source of truth for a parameter: the dataclass field and its metadata, made with
:func:`meta`, e.g. ``rpm_max: float = field(default=500.0, metadata=meta('propeller rpm
limit', 'rev/min', gt=0.0))``. From it:

- :func:`validate_fields` (called by the dataclass' ``__post_init__``) checks the bounds and
  finiteness, with an error naming the field and the allowed range;
- :func:`param_specs` yields one :class:`ParamSpec` per ROS parameter (``prefix.field``, the
  names of :func:`auv_common.flat_params.to_flat`; nested dataclasses get a nested prefix);
  ``auv_common.ros.params.declare_dataclass`` declares them with a descriptor (description
  with the unit and range, ``FloatingPointRange`` / ``IntegerRange``, read-only);
- :func:`from_flat` builds the dataclass back from the declared values.

Types: bool, int, float, str, Enum (a string parameter holding the value), tuple of floats (a
double array), ``X | None`` (declared by type, unset = None) and nested dataclasses. The
metadata key ``name`` renames a field's parameter (``lambda_`` -> ``lambda``). See
docs/parameters.md.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ['ParamSpec', 'meta', 'param_specs', 'from_flat', 'validate_fields', 'param_name']

Kind = typing.Literal['bool', 'int', 'float', 'str', 'float_array']


def meta(doc: str, unit: str = '', *, gt: float | None = None, ge: float | None = None,
         lt: float | None = None, le: float | None = None, finite: bool = True,
         name: str | None = None) -> dict[str, Any]:
    """Field metadata: description, unit and bounds (``gt`` > , ``ge`` >=, ``lt`` <, ``le`` <=).

    ``finite``: a float must be finite (the default); ``name``: the parameter name of the
    field when it differs from the field name.
    """
    if (gt is not None and ge is not None) or (lt is not None and le is not None):
        raise ValueError('meta: give at most one lower (gt, ge) and one upper (lt, le) bound')
    return {'doc': doc, 'unit': unit, 'gt': gt, 'ge': ge, 'lt': lt, 'le': le,
            'finite': finite, 'name': name}


def param_name(f: dataclasses.Field[Any]) -> str:
    """The parameter name of a dataclass field (metadata ``name`` or the field name)."""
    return str(f.metadata.get('name') or f.name)


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: flat name, type, default (plain value; None = no default) and bounds."""

    name: str
    kind: Kind
    default: Any
    doc: str = ''
    unit: str = ''
    lo: float | None = None
    lo_open: bool = False
    hi: float | None = None
    hi_open: bool = False
    choices: tuple[str, ...] = ()

    def range_text(self) -> str:
        """The allowed values, e.g. ``(0, 1.5708]``, ``>= 0``, ``one of ['rk4', 'cottle1993']``."""
        if self.choices:
            return f'one of {list(self.choices)}'
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            return (('(' if self.lo_open else '[') + f'{lo:g}, {hi:g}'
                    + (')' if self.hi_open else ']'))
        if lo is not None:
            return f"{'>' if self.lo_open else '>='} {lo:g}"
        if hi is not None:
            return f"{'<' if self.hi_open else '<='} {hi:g}"
        return ''

    def description(self) -> str:
        """Descriptor text: meaning, unit, allowed values."""
        text = self.doc + (f' [{self.unit}]' if self.unit else '')
        return text + (f'; {self.range_text()}' if self.range_text() else '')

    def closed_range(self) -> tuple[float, float] | None:
        """Inclusive (from, to) for a ROS range descriptor: an open end is moved to the next
        representable value, so the descriptor accepts exactly what the validation accepts
        (rclpy also accepts values within its relative tolerance of an end). None: unbounded
        or not a number."""
        if self.kind not in ('int', 'float') or (self.lo is None and self.hi is None):
            return None
        lo = -math.inf if self.lo is None else float(self.lo)
        hi = math.inf if self.hi is None else float(self.hi)
        if self.kind == 'int':
            return (lo + 1 if self.lo_open else lo), (hi - 1 if self.hi_open else hi)
        if self.lo_open:
            lo = math.nextafter(lo, math.inf)
        if self.hi_open:
            hi = math.nextafter(hi, -math.inf)
        return lo, hi

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is not allowed (None: it is)."""
        values = value if isinstance(value, list | tuple) else [value]
        for v in values:
            if self.choices:
                if v not in self.choices:
                    return f'must be {self.range_text()}, got {v!r}'
                continue
            if not isinstance(v, int | float) or isinstance(v, bool):
                continue
            if self.kind in ('float', 'float_array') and not math.isfinite(v):
                return f'must be finite{self._bounds_suffix()}, got {v!r}'
            bad = (self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo)) or \
                (self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi))
            if bad:
                return f'must be {self.range_text()}, got {v!r}'
        return None

    def _bounds_suffix(self) -> str:
        text = self.range_text()
        return f' and {text}' if text else ''


def _field_hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _strip_optional(hint: Any) -> tuple[Any, bool]:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(hint)) == 2:
            return args[0], True
    return hint, False


def _default_of(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def _bounds(md: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if md.get('gt') is not None:
        out.update(lo=float(md['gt']), lo_open=True)
    elif md.get('ge') is not None:
        out.update(lo=float(md['ge']), lo_open=False)
    if md.get('lt') is not None:
        out.update(hi=float(md['lt']), hi_open=True)
    elif md.get('le') is not None:
        out.update(hi=float(md['le']), hi_open=False)
    return out


def _leaf(name: str, hint: Any, default: Any, md: Mapping[str, Any]) -> ParamSpec:
    hint, _ = _strip_optional(hint)
    doc, unit = str(md.get('doc', '')), str(md.get('unit', ''))
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return ParamSpec(name, 'str', None if default is None else default.value, doc, unit,
                         choices=tuple(str(m.value) for m in hint))
    kinds: dict[Any, Kind] = {bool: 'bool', int: 'int', float: 'float', str: 'str'}
    if hint in kinds:
        plain = default if default is None or hint is str else hint(default)
        return ParamSpec(name, kinds[hint], plain, doc, unit, **_bounds(md))
    if typing.get_origin(hint) is tuple:
        plain = None if default is None else [float(v) for v in default]
        return ParamSpec(name, 'float_array', plain, doc, unit, **_bounds(md))
    raise TypeError(f'{name}: no parameter type for {hint!r}')


def param_specs(obj: Any, prefix: str = '', *, skip: set[str] | frozenset[str] = frozenset()
                ) -> list[ParamSpec]:
    """The parameters of dataclass ``obj`` (a class: its defaults; an instance: its values),
    ``prefix.name`` for each init field not in ``skip``, nested dataclasses flattened."""
    cls = obj if isinstance(obj, type) else type(obj)
    hints = _field_hints(cls)
    out: list[ParamSpec] = []
    for f in dataclasses.fields(cls):
        if not f.init or f.name == '_' or f.name in skip:
            continue
        name = f'{prefix}.{param_name(f)}' if prefix else param_name(f)
        value = _default_of(f) if isinstance(obj, type) else getattr(obj, f.name)
        hint = hints[f.name]
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            out.extend(param_specs(value if value is not None else hint, name))
        else:
            out.append(_leaf(name, hint, value, f.metadata))
    return out


def _convert(hint: Any, value: Any) -> Any:
    hint, _ = _strip_optional(hint)
    if value is None:
        return None
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return hint(value)
    if hint is float:
        return float(value)
    if hint is int and not isinstance(value, bool):
        return int(value)
    if typing.get_origin(hint) is tuple:
        return tuple(float(v) for v in value)
    return value


def from_flat(cls: type, values: Mapping[str, Any], prefix: str = '', *, base: Any = None,
              **fixed: Any) -> Any:
    """Build dataclass ``cls`` from flat ``values`` (the reverse of ``to_flat``).

    A field missing from ``values`` keeps its value in ``base`` (an instance), else its
    default; ``fixed`` gives fields directly (e.g. waypoints). The dataclass validates.
    """
    hints = _field_hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not f.init or f.name == '_':
            continue
        if f.name in fixed:
            kwargs[f.name] = fixed[f.name]
            continue
        name = f'{prefix}.{param_name(f)}' if prefix else param_name(f)
        hint = hints[f.name]
        current = getattr(base, f.name) if base is not None else dataclasses.MISSING
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            nested_base = current if current is not dataclasses.MISSING else None
            kwargs[f.name] = from_flat(hint, values, name, base=nested_base)
        elif name in values:
            kwargs[f.name] = _convert(hint, values[name])
        elif current is not dataclasses.MISSING:
            kwargs[f.name] = current
    return cls(**kwargs)


def validate_fields(obj: Any, error: type[Exception] = ValueError) -> None:
    """Check every field of dataclass ``obj`` against its :func:`meta` bounds and finiteness;
    raise ``error`` naming ``Class.field``, the allowed range and the value."""
    hints = _field_hints(type(obj))
    for f in dataclasses.fields(obj):
        if not f.metadata or f.name == '_':
            continue
        hint, _ = _strip_optional(hints[f.name])
        if isinstance(hint, type) and (dataclasses.is_dataclass(hint)
                                       or issubclass(hint, enum.Enum)):
            continue
        value = getattr(obj, f.name)
        if value is None:
            continue
        spec = _leaf(f.name, hint, None, f.metadata)
        if not f.metadata.get('finite', True) and spec.kind == 'float' and \
                isinstance(value, float) and math.isinf(value):
            continue
        if hint is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise error(f'{type(obj).__name__}.{f.name} must be an integer'
                        f'{spec._bounds_suffix()}, got {value!r}')
        why = spec.problem(value)
        if why is not None:
            unit = f' ({spec.unit})' if spec.unit else ''
            raise error(f'{type(obj).__name__}.{f.name} {why}{unit}')
