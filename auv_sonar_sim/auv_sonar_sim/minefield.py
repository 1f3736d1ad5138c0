"""Minefields: explicit, grid, seeded random, and YAML files (thesis IV-2 .. IV-7).

Positions are in ``map_ned`` (x north, y east), metres. YAML layout (one of three sources)::

    minefield:                 # optional wrapper
      units: m                 # 'm' (default) or 'ft' (thesis figures)
      mines:                   # explicit
        - {x: 0.0, y: 0.0, id: 7}     # id optional (defaults to the list index)
      # or grid: {origin: [x, y], spacing: 5.0, rows: 3, cols: 3}
      # or random_uniform: {n: 20, x_range: [a, b], y_range: [a, b], seed: 1,
      #                     clearance: 0.0, min_spacing: 0.0, keep_clear: [[x, y], ...]}

Lengths in the file are in ``units``. Malformed input raises ``MinefieldError`` naming the field;
unknown keys are refused. At most :data:`MAX_MINES` mines (every source) and
:data:`MAX_KEEP_CLEAR` keep-clear points; random placement makes at most ``max_tries`` draws and
checks the spacing against a grid of cells (O(1) per draw), so its cost is bounded.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from auv_common.units import FT_TO_M
from auv_sonar_sim.errors import MinefieldError

__all__ = ['MAX_KEEP_CLEAR', 'MAX_MINES', 'Minefield', 'load_minefield', 'minefield_from_dict']

FloatArray = NDArray[np.float64]

#: Most mines a minefield may hold (the sonar checks every mine each scan).
MAX_MINES = 10_000
#: Most keep-clear points of a random field (each is checked for every draw).
MAX_KEEP_CLEAR = 1000
_KEYS = {'units', 'mines', 'grid', 'random_uniform'}
_SOURCE_KEYS = {'mines': {'x', 'y', 'id'}, 'grid': {'origin', 'spacing', 'rows', 'cols'},
                'random_uniform': {'n', 'x_range', 'y_range', 'seed', 'clearance',
                                   'min_spacing', 'keep_clear'}}


def _check_count(n: int, where: str) -> None:
    if n > MAX_MINES:
        raise MinefieldError(f'{where}: at most {MAX_MINES} mines, got {n}')


def _unknown(d: Mapping[str, Any], allowed: set[str], where: str) -> None:
    unknown = set(d) - allowed
    if unknown:
        raise MinefieldError(f'{where}: unknown key(s) {sorted(map(str, unknown))}; allowed: '
                             f'{sorted(allowed)}')


@dataclass(frozen=True)
class Minefield:
    """Ground-truth mine positions ``positions_m`` (N, 2) in ``map_ned`` and their ``ids``."""

    positions_m: FloatArray
    ids: tuple[int, ...]

    def __post_init__(self) -> None:
        pos = np.array(self.positions_m, dtype=np.float64).reshape(-1, 2) \
            if np.size(self.positions_m) else np.zeros((0, 2))
        if not np.all(np.isfinite(pos)):
            raise MinefieldError('Minefield.positions_m must be finite')
        ids = tuple(int(i) for i in self.ids)
        if len(ids) != pos.shape[0]:
            raise MinefieldError(f'Minefield.ids: {len(ids)} ids for {pos.shape[0]} mines')
        if len(set(ids)) != len(ids):
            raise MinefieldError('Minefield.ids must be unique')
        pos.setflags(write=False)
        object.__setattr__(self, 'positions_m', pos)
        object.__setattr__(self, 'ids', ids)

    def __len__(self) -> int:
        return len(self.ids)

    @classmethod
    def explicit(cls, points: ArrayLike, *, ids: Sequence[int] | None = None) -> Minefield:
        """Mines at the given (N, 2) points (m, ``map_ned``)."""
        pos = np.array(points, dtype=np.float64)
        if pos.size and (pos.ndim != 2 or pos.shape[1] != 2):
            raise MinefieldError(f'Minefield.explicit: points must be (N, 2), got {pos.shape}')
        pos = pos.reshape(-1, 2)
        return cls(pos, tuple(ids) if ids is not None else tuple(range(pos.shape[0])))

    @classmethod
    def grid(cls, origin: ArrayLike, spacing_m: float, rows: int, cols: int) -> Minefield:
        """rows x cols mines from ``origin`` (x, y) stepping +x by row and +y by column."""
        o = np.asarray(origin, dtype=np.float64).reshape(-1)
        if o.shape != (2,) or not np.all(np.isfinite(o)):
            raise MinefieldError('Minefield.grid: origin must be a finite (x, y)')
        if not (math.isfinite(spacing_m) and spacing_m > 0.0):
            raise MinefieldError(f'Minefield.grid: spacing_m must be > 0, got {spacing_m}')
        if int(rows) != rows or int(cols) != cols or rows < 1 or cols < 1:
            raise MinefieldError(f'Minefield.grid: rows, cols must be integers >= 1, '
                                 f'got {rows}, {cols}')
        _check_count(int(rows) * int(cols), 'Minefield.grid: rows * cols')
        r, c = np.meshgrid(np.arange(int(rows)), np.arange(int(cols)), indexing='ij')
        pos = o + spacing_m * np.column_stack([r.ravel(), c.ravel()]).astype(np.float64)
        return cls.explicit(pos)

    @classmethod
    def random_uniform(cls, *, n: int, x_range_m: tuple[float, float],
                       y_range_m: tuple[float, float], seed: int, clearance_m: float = 0.0,
                       keep_clear: ArrayLike | None = None, min_spacing_m: float = 0.0,
                       max_tries: int = 100_000) -> Minefield:
        """n mines uniform in the box (seeded ``numpy.random.Generator``), rejection sampled.

        Mines are at least ``clearance_m`` from every ``keep_clear`` point (e.g. track start and
        end) and at least ``min_spacing_m`` apart.
        """
        if int(n) != n or n < 0:
            raise MinefieldError(f'Minefield.random_uniform: n must be an integer >= 0, got {n}')
        _check_count(int(n), 'Minefield.random_uniform: n')
        for name, rng_ in (('x_range_m', x_range_m), ('y_range_m', y_range_m)):
            if len(rng_) != 2 or not (math.isfinite(rng_[0]) and math.isfinite(rng_[1])
                                      and rng_[1] > rng_[0]):
                raise MinefieldError(f'Minefield.random_uniform: {name} must be (lo, hi) with '
                                     f'hi > lo, got {rng_}')
        if not (math.isfinite(clearance_m) and math.isfinite(min_spacing_m)
                and clearance_m >= 0.0 and min_spacing_m >= 0.0):
            raise MinefieldError('Minefield.random_uniform: clearance_m and min_spacing_m '
                                 'must be finite and >= 0')
        kc = np.zeros((0, 2)) if keep_clear is None else \
            np.asarray(keep_clear, dtype=np.float64).reshape(-1, 2)
        if kc.shape[0] > MAX_KEEP_CLEAR:
            raise MinefieldError(f'Minefield.random_uniform: keep_clear: at most '
                                 f'{MAX_KEEP_CLEAR} points, got {kc.shape[0]}')
        gen = np.random.default_rng(seed)
        pts: list[FloatArray] = []
        cells = _Cells(min_spacing_m)
        tries = 0
        while len(pts) < n:
            tries += 1
            if tries > max_tries:
                raise MinefieldError(f'Minefield.random_uniform: could not place {n} mines '
                                     f'with clearance_m={clearance_m}, '
                                     f'min_spacing_m={min_spacing_m} in {max_tries} draws')
            p = np.array([gen.uniform(*x_range_m), gen.uniform(*y_range_m)])
            if kc.size and np.min(np.hypot(*(kc - p).T)) < clearance_m:
                continue
            if cells.too_close(p):
                continue
            pts.append(p)
            cells.add(p)
        return cls.explicit(np.array(pts).reshape(-1, 2))


class _Cells:
    """Placed points in square cells of side ``spacing``: a spacing check looks at 3 x 3 cells
    (same accept/reject decisions as comparing with every point, in O(1) per draw)."""

    def __init__(self, spacing_m: float) -> None:
        self.spacing_m = spacing_m
        self._cells: dict[tuple[int, int], list[FloatArray]] = {}

    def _key(self, p: FloatArray) -> tuple[int, int]:
        return (math.floor(p[0] / self.spacing_m), math.floor(p[1] / self.spacing_m))

    def add(self, p: FloatArray) -> None:
        if self.spacing_m > 0.0:
            self._cells.setdefault(self._key(p), []).append(p)

    def too_close(self, p: FloatArray) -> bool:
        if self.spacing_m <= 0.0:
            return False
        cx, cy = self._key(p)
        near = [q for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                for q in self._cells.get((cx + dx, cy + dy), ())]
        return bool(near) and bool(np.min(np.hypot(*(np.array(near) - p).T)) < self.spacing_m)


def _num(d: Mapping[str, Any], key: str, where: str) -> float:
    if key not in d:
        raise MinefieldError(f'{where}.{key}: missing')
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise MinefieldError(f'{where}.{key}: must be a finite number, got {v!r}')
    return float(v)


def _int(d: Mapping[str, Any], key: str, where: str, lo: int) -> int:
    if key not in d:
        raise MinefieldError(f'{where}.{key}: missing')
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise MinefieldError(f'{where}.{key}: must be an integer >= {lo}, got {v!r}')
    return v


def _pair_v(v: Any, where: str) -> tuple[float, float]:
    ok = isinstance(v, (list, tuple)) and len(v) == 2 and all(
        isinstance(e, (int, float)) and not isinstance(e, bool) and math.isfinite(e) for e in v)
    if not ok:
        raise MinefieldError(f'{where}: must be a list of two finite numbers, got {v!r}')
    return float(v[0]), float(v[1])


def _pair(d: Mapping[str, Any], key: str, where: str) -> tuple[float, float]:
    if key not in d:
        raise MinefieldError(f'{where}.{key}: missing')
    return _pair_v(d[key], f'{where}.{key}')


def minefield_from_dict(d: Mapping[str, Any]) -> Minefield:
    """Build a minefield from a parsed YAML mapping (module docstring): its units, then the
    one source of mines (``_SOURCES``: explicit mines, a grid or a random field)."""
    if not isinstance(d, Mapping):
        raise MinefieldError(f'minefield: must be a mapping, got {type(d).__name__}')
    if 'minefield' in d:
        _unknown(d, {'minefield'}, 'minefield file')
        d = d['minefield']
        if not isinstance(d, Mapping):
            raise MinefieldError('minefield: must be a mapping')
    _unknown(d, _KEYS, 'minefield')
    units = d.get('units', 'm')
    if units not in ('m', 'ft'):
        raise MinefieldError(f"minefield.units: must be 'm' or 'ft', got {units!r}")
    s = FT_TO_M if units == 'ft' else 1.0
    sources = [k for k in _SOURCES if k in d]
    if len(sources) != 1:
        raise MinefieldError('minefield: exactly one of mines, grid, random_uniform is required,'
                             f' got {sources}')
    src = sources[0]
    where = f'minefield.{src}'
    if src != 'mines' and not isinstance(d[src], Mapping):
        raise MinefieldError(f'{where}: must be a mapping')
    return _SOURCES[src](d[src], where, s)


def _explicit_from(mines: Any, where: str, s: float) -> Minefield:
    """``mines:`` a list of {x, y[, id]} (ids unique; default: the index)."""
    if not isinstance(mines, list):
        raise MinefieldError(f'{where}: must be a list')
    _check_count(len(mines), where)
    pts, ids = [], []
    for i, m in enumerate(mines):
        at = f'{where}[{i}]'
        if not isinstance(m, Mapping):
            raise MinefieldError(f'{at}: must be a mapping with x, y')
        _unknown(m, _SOURCE_KEYS['mines'], at)
        pts.append((s * _num(m, 'x', at), s * _num(m, 'y', at)))
        ids.append(_int(m, 'id', at, 0) if 'id' in m else i)
    if len(set(ids)) != len(ids):
        raise MinefieldError(f'{where}[].id: ids must be unique')
    return Minefield.explicit(np.array(pts).reshape(-1, 2), ids=ids)


def _grid_from(g: Mapping[str, Any], where: str, s: float) -> Minefield:
    """``grid:`` {origin, spacing, rows, cols}."""
    _unknown(g, _SOURCE_KEYS['grid'], where)
    ox, oy = _pair(g, 'origin', where)
    spacing = _num(g, 'spacing', where)
    if spacing <= 0.0:
        raise MinefieldError(f'{where}.spacing: must be > 0, got {spacing}')
    return Minefield.grid((s * ox, s * oy), s * spacing, _int(g, 'rows', where, 1),
                          _int(g, 'cols', where, 1))


def _random_from(g: Mapping[str, Any], where: str, s: float) -> Minefield:
    """``random_uniform:`` {n, x_range, y_range, seed[, clearance, min_spacing, keep_clear]}."""
    _unknown(g, _SOURCE_KEYS['random_uniform'], where)
    xr, yr = _pair(g, 'x_range', where), _pair(g, 'y_range', where)
    kc = g.get('keep_clear', [])
    if not isinstance(kc, list):
        raise MinefieldError(f'{where}.keep_clear: must be a list of [x, y]')
    if len(kc) > MAX_KEEP_CLEAR:
        raise MinefieldError(f'{where}.keep_clear: at most {MAX_KEEP_CLEAR} points, got '
                             f'{len(kc)}')
    kcp = [_pair_v(p, f'{where}.keep_clear[{i}]') for i, p in enumerate(kc)]
    clearance = _num(g, 'clearance', where) if 'clearance' in g else 0.0
    spacing = _num(g, 'min_spacing', where) if 'min_spacing' in g else 0.0
    return Minefield.random_uniform(
        n=_int(g, 'n', where, 0), x_range_m=(s * xr[0], s * xr[1]),
        y_range_m=(s * yr[0], s * yr[1]), seed=_int(g, 'seed', where, 0),
        clearance_m=s * clearance, min_spacing_m=s * spacing,
        keep_clear=s * np.array(kcp).reshape(-1, 2))


# the sources of mines of a minefield mapping, by key (exactly one per minefield)
_SOURCES: dict[str, Callable[[Any, str, float], Minefield]] = {
    'mines': _explicit_from, 'grid': _grid_from, 'random_uniform': _random_from}


def load_minefield(path: str | Path) -> Minefield:
    """Load a minefield YAML file (module docstring); errors name the file and field."""
    from auv_common.safe_yaml import YamlLimitError, read_yaml_file

    try:
        data = read_yaml_file(Path(path))
    except (OSError, YamlLimitError) as exc:
        raise MinefieldError(f'{path}: cannot read minefield: {exc}') from exc
    try:
        return minefield_from_dict(data)
    except MinefieldError as exc:
        raise MinefieldError(f'{path}: {exc}') from exc
