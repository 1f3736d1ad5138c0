"""Minefields: constructors, seeded random fields, YAML loader errors naming the field."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from auv_common.units import FT_TO_M
from auv_sonar_sim.errors import MinefieldError
from auv_sonar_sim.minefield import Minefield, load_minefield, minefield_from_dict


def test_explicit_and_grid() -> None:
    """Explicit keeps the points; grid steps +x by row and +y by column."""
    mf = Minefield.explicit([[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(mf.positions_m, [[1.0, 2.0], [3.0, 4.0]])
    assert mf.ids == (0, 1)
    g = Minefield.grid((-1.0, 5.0), 2.0, 2, 3)
    np.testing.assert_array_equal(g.positions_m, [[-1, 5], [-1, 7], [-1, 9], [1, 5], [1, 7],
                                                  [1, 9]])
    with pytest.raises(ValueError):
        g.positions_m[0, 0] = 9.0  # read-only


def test_random_uniform_seeded_and_constraints() -> None:
    """Same seed -> same field; box, clearance and spacing respected."""
    kw = {'n': 30, 'x_range_m': (-50.0, 50.0), 'y_range_m': (0.0, 80.0), 'clearance_m': 12.0,
              'keep_clear': [[0.0, 40.0]], 'min_spacing_m': 6.0}
    a = Minefield.random_uniform(seed=4, **kw)  # type: ignore[arg-type]
    b = Minefield.random_uniform(seed=4, **kw)  # type: ignore[arg-type]
    c = Minefield.random_uniform(seed=5, **kw)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.positions_m, b.positions_m)
    assert not np.array_equal(a.positions_m, c.positions_m)
    p = a.positions_m
    assert np.all((p[:, 0] >= -50) & (p[:, 0] <= 50) & (p[:, 1] >= 0) & (p[:, 1] <= 80))
    assert np.min(np.hypot(p[:, 0], p[:, 1] - 40.0)) >= 12.0
    d = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
    assert np.min(d[np.triu_indices(len(p), 1)]) >= 6.0
    with pytest.raises(MinefieldError, match='could not place'):
        Minefield.random_uniform(n=50, x_range_m=(0, 1), y_range_m=(0, 1), seed=0,
                                 min_spacing_m=1.0, max_tries=2000)


def test_yaml_round_trip(tmp_path: Path) -> None:
    """Explicit, grid (in feet) and random sources load from files."""
    f = tmp_path / 'mf.yaml'
    f.write_text(yaml.safe_dump({'minefield': {'mines': [{'x': 1.0, 'y': 2.0, 'id': 7},
                                                         {'x': -3, 'y': 4}]}}))
    mf = load_minefield(f)
    assert mf.ids == (7, 1)
    np.testing.assert_array_equal(mf.positions_m, [[1.0, 2.0], [-3.0, 4.0]])
    g = minefield_from_dict({'units': 'ft', 'grid': {'origin': [0, 0], 'spacing': 10,
                                                     'rows': 1, 'cols': 2}})
    np.testing.assert_allclose(g.positions_m, [[0.0, 0.0], [0.0, 10 * FT_TO_M]], atol=1e-12)
    r = minefield_from_dict({'random_uniform': {'n': 5, 'x_range': [0, 10],
                                                'y_range': [0, 10], 'seed': 3}})
    np.testing.assert_array_equal(r.positions_m, Minefield.random_uniform(
        n=5, x_range_m=(0, 10), y_range_m=(0, 10), seed=3).positions_m)


@pytest.mark.parametrize(('doc', 'field'), [
    ({'mines': [{'x': 1.0, 'y': 2.0}, {'y': 1.0}]}, r'mines\[1\]\.x'),
    ({'mines': [{'x': 'a', 'y': 2.0}]}, r'mines\[0\]\.x'),
    ({'mines': [{'x': 1.0, 'y': 2.0, 'id': 0}, {'x': 1.0, 'y': 2.0, 'id': 0}]}, 'id'),
    ({'mines': {'x': 1}}, 'mines'),
    ({'grid': {'origin': [0, 0], 'spacing': 1.0, 'rows': 2.5, 'cols': 1}}, r'grid\.rows'),
    ({'grid': {'origin': [0], 'spacing': 1.0, 'rows': 2, 'cols': 1}}, r'grid\.origin'),
    ({'grid': {'origin': [0, 0], 'spacing': -1.0, 'rows': 2, 'cols': 1}}, r'grid\.spacing'),
    ({'random_uniform': {'n': 3, 'x_range': [0, 1], 'y_range': [0, 1]}}, 'seed'),
    ({'random_uniform': {'n': 3, 'x_range': [1, 0], 'y_range': [0, 1], 'seed': 1}},
     'x_range'),
    ({'random_uniform': {'n': 3, 'x_range': [0, 1], 'y_range': [0, 1], 'seed': 1,
                         'keep_clear': [[0, 'b']]}}, r'keep_clear\[0\]'),
    ({'units': 'yd', 'mines': []}, 'units'),
    ({'mines': [], 'grid': {}}, 'exactly one'),
    ({}, 'exactly one'),
])
def test_malformed_names_field(doc: dict, field: str) -> None:  # type: ignore[type-arg]
    """Malformed definitions raise MinefieldError whose message names the field."""
    with pytest.raises(MinefieldError, match=field):
        minefield_from_dict(doc)


def test_bad_files(tmp_path: Path) -> None:
    """Unreadable or non-YAML files and non-mapping documents: MinefieldError with the path."""
    with pytest.raises(MinefieldError, match='cannot read'):
        load_minefield(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('mines: [1, 2\n')
    with pytest.raises(MinefieldError, match=r'bad\.yaml'):
        load_minefield(bad)
    lst = tmp_path / 'list.yaml'
    lst.write_text('- 1\n- 2\n')
    with pytest.raises(MinefieldError, match='mapping'):
        load_minefield(lst)
    assert issubclass(MinefieldError, ValueError)
