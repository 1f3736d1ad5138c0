"""Faults from files: each adversarial scenario or minefield file gives a ScenarioError or
MinefieldError naming the field or the limit, fast and without a traceback or a large
allocation (docs/reliability.md, "File limits")."""
from __future__ import annotations

import contextlib
import copy
import os
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from test.support.fuzz_report import tried
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auv_bringup.errors import ScenarioError
from auv_bringup.scenario.overrides import load_scenario_with
from auv_bringup.scenario.loader import MAX_STEPS, MAX_WAYPOINTS, load_scenario, scenario_from_dict
from auv_common.safe_yaml import (MAX_ALIASES, MAX_DEPTH, MAX_FILE_BYTES, YamlLimitError,
                                  load_yaml_text)
from auv_sonar_sim.errors import MinefieldError
from auv_sonar_sim.minefield import MAX_MINES, Minefield, load_minefield
from test.support.paths import REPO

V2_TEXT = (REPO / 'scenarios' / 'V-2_single_mine.yaml').read_text()
V2 = yaml.safe_load(V2_TEXT)

#: An anchor bomb: 9 levels of 9 aliases each expand to 9^9 (387 million) leaves.
BOMB = 'a: &a [x, x, x, x, x, x, x, x, x]\n' + ''.join(
    f'{chr(98 + i)}: &{chr(98 + i)} [' + ', '.join(['*' + chr(97 + i)] * 9) + ']\n'
    for i in range(9))


def _write(tmp_path: Path, text: str | bytes, name: str = 'f.yaml') -> Path:
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return p


@pytest.mark.parametrize(('loader', 'error'), [(load_scenario, ScenarioError),
                                          (load_scenario_with, ScenarioError),  # the CLIs'
                                          (load_minefield, MinefieldError)])
@pytest.mark.parametrize(('content', 'match'), [
    (BOMB, 'aliases expand'),
    ('a: &a [1]\n' + 'b: [' + ', '.join(['*a'] * (MAX_ALIASES + 1)) + ']\n', 'aliases'),
    ('a: &a [*a]\n', 'recursive'),
    ('[' * 100_000 + ']' * 100_000, 'nested deeper'),
    (b'\x89PNG\r\n\x1a\n' + bytes(range(256)) * 8, 'not UTF-8'),
    ('a: "\x00\x07"\n', 'not valid YAML'),
    ('# padding\n' * (MAX_FILE_BYTES // 10 + 1), 'larger than'),
])
def test_hostile_files_give_a_clear_error_fast(tmp_path: Path, loader, error, content,  # type: ignore[no-untyped-def]
                                               match: str) -> None:
    tried('hostile files')
    path = _write(tmp_path, content)
    t0 = time.process_time()
    with pytest.raises(error, match=match) as info:
        loader(path)
    # A limit, not the recursion or memory limit, stopped it; and it took CPU seconds, not
    # the 43-78 s of the unbounded loader (a loose bound: the file limit is the point).
    assert 'f.yaml' in str(info.value)
    assert time.process_time() - t0 < 20.0


def test_yaml_1_2_floats_and_depth_limit_allow_normal_files() -> None:
    doc = load_yaml_text('a: 1.0e12\nb: 1e12\nc: -2.5E-3\nd: 12\ne: "1e12"\nf: .inf\n')
    assert doc == {'a': 1e12, 'b': 1e12, 'c': -2.5e-3, 'd': 12, 'e': '1e12', 'f': float('inf')}
    assert isinstance(doc['d'], int)
    deep = '[' * (MAX_DEPTH - 1) + ']' * (MAX_DEPTH - 1)
    assert load_yaml_text(deep) is not None
    with pytest.raises(YamlLimitError, match='nested'):
        load_yaml_text('[' * (MAX_DEPTH + 1) + ']' * (MAX_DEPTH + 1))
    # every scenario file of the repository reads the same as with PyYAML
    for p in sorted((REPO / 'scenarios').glob('*.yaml')):
        assert load_yaml_text(p.read_text()) == yaml.safe_load(p.read_text()), p.name


def test_exponent_floats_are_read_as_numbers_in_a_scenario(tmp_path: Path) -> None:
    path = _write(tmp_path, V2_TEXT.replace('duration_s: 100.0', 'duration_s: 1.0e2'))
    assert load_scenario(path).duration_s == 100.0
    path = _write(tmp_path, V2_TEXT.replace('duration_s: 100.0', 'duration_s: 1.0e12'))
    with pytest.raises(ScenarioError, match='duration_s / dt_s: at most'):
        load_scenario(path)


@pytest.mark.parametrize(('edit', 'field'), [
    (lambda d: d.update(dt_s=1e-7), 'dt_s'),
    (lambda d: d.update(duration_s=1.0e12), 'duration_s / dt_s'),
    (lambda d: d.update(integration_step_s=1e-6), 'dt_s / integration_step_s'),
    (lambda d: d.setdefault('vehicle', {}).update(initial={'u_m_s': 1e6}),
     'vehicle.initial.u_m_s'),
    (lambda d: d.setdefault('vehicle', {}).update(initial={'r_rad_s': -30.0}),
     'vehicle.initial.r_rad_s'),
    (lambda d: d.setdefault('vehicle', {}).update(current={'x_m_s': 50.0}),
     'vehicle.current.x_m_s'),
    (lambda d: d.update(autopilot={'min_speed_m_s': -1}), 'autopilot.min_speed_m_s'),
    (lambda d: d['guidance'].update(speed_m_s=1e5), 'guidance.speed_m_s'),
    (lambda d: d.update(sonar={'false_alarm_rate_per_scan': 1e9}),
     'sonar.false_alarm_rate_per_scan'),
    (lambda d: d['guidance']['track'].update(
        waypoints=[[float(i), 0.0] for i in range(MAX_WAYPOINTS + 1)]),
     'guidance.track.waypoints'),
    (lambda d: d.update(minefield={'random_uniform': {
        'n': 10_000_000, 'x_range': [0, 1], 'y_range': [0, 1], 'seed': 1}}),
     'random_uniform: n'),
    (lambda d: d.update(minefield={'grid': {'origin': [0, 0], 'spacing': 1.0, 'rows': 10_000,
                                            'cols': 10_000}}), 'rows * cols'),
    (lambda d: d.update(minefield={'mines': [{'x': 0.0, 'y': 1.0}], 'colour': 'red'}),
     'colour'),
    (lambda d: d.update(minefield={'grid': {'origin': [0, 0], 'spacing': 1.0, 'rows': 1,
                                            'cols': 1, 'size': 3}}), 'size'),
    (lambda d: d.update(minefield={'mines': [{'x': 0.0, 'y': 1.0, 'depth': 3}]}), 'depth'),
    (lambda d: d.update(minefield={'mines': [{'x': -15.24, 'y': -15.24}]}), 'minefield: mine 0'),
])
def test_out_of_bounds_scenarios_name_the_field(edit, field: str) -> None:  # type: ignore[no-untyped-def]
    tried('out-of-bounds scenarios')
    data = copy.deepcopy(V2)
    edit(data)
    t0 = time.process_time()
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert field in str(info.value)
    assert time.process_time() - t0 < 10.0


def test_every_limit_is_just_allowed_at_its_bound() -> None:
    data = copy.deepcopy(V2)
    data.update(duration_s=MAX_STEPS * 0.1 * 0.999, sonar={'false_alarm_rate_per_scan': 100.0},
                autopilot={'min_speed_m_s': 0.0})
    data.setdefault('vehicle', {}).update(initial={'u_m_s': 5.0})
    sc = scenario_from_dict(data)
    assert sc.steps <= MAX_STEPS
    assert sc.initial_u_m_s == 5.0


def test_random_placement_is_bounded_and_unchanged() -> None:
    # The largest field places in well under a second of CPU (the quadratic placement took
    # minutes for far fewer mines); spacing respected.
    t0 = time.process_time()
    mf = Minefield.random_uniform(n=MAX_MINES, x_range_m=(0.0, 2000.0), y_range_m=(0.0, 2000.0),
                                  seed=3, min_spacing_m=5.0, clearance_m=10.0,
                                  keep_clear=[[0.0, 0.0], [2000.0, 2000.0]])
    cpu = time.process_time() - t0
    assert len(mf) == MAX_MINES
    assert cpu < 30.0
    p = mf.positions_m
    order = np.argsort(p[:, 0])
    q = p[order]
    for i in range(len(q)):  # sweep: neighbours within 5 m in x only
        j = i + 1
        while j < len(q) and q[j, 0] - q[i, 0] < 5.0:
            assert np.hypot(*(q[j] - q[i])) >= 5.0
            j += 1
    # the grid of cells makes the same decisions as the all-pairs check it replaced
    kw = {'n': 300, 'x_range_m': (-50.0, 50.0), 'y_range_m': (0.0, 80.0), 'seed': 7,
          'clearance_m': 6.0, 'keep_clear': [[0.0, 0.0]], 'min_spacing_m': 3.0}
    np.testing.assert_array_equal(Minefield.random_uniform(**kw).positions_m,  # type: ignore[arg-type]
                                  _all_pairs_placement(**kw))  # type: ignore[arg-type]
    with pytest.raises(MinefieldError, match='in 1000 draws'):
        Minefield.random_uniform(n=MAX_MINES, x_range_m=(0, 10), y_range_m=(0, 10), seed=0,
                                 min_spacing_m=1.0, max_tries=1000)


def _all_pairs_placement(*, n: int, x_range_m: tuple[float, float],
                         y_range_m: tuple[float, float], seed: int, clearance_m: float,
                         keep_clear: list[list[float]], min_spacing_m: float) -> np.ndarray:
    """The placement before the cell grid (quadratic), as reference."""
    kc = np.asarray(keep_clear, dtype=np.float64).reshape(-1, 2)
    gen = np.random.default_rng(seed)
    pts: list[np.ndarray] = []
    while len(pts) < n:
        p = np.array([gen.uniform(*x_range_m), gen.uniform(*y_range_m)])
        if np.min(np.hypot(*(kc - p).T)) < clearance_m:
            continue
        if pts and np.min(np.hypot(*(np.array(pts) - p).T)) < min_spacing_m:
            continue
        pts.append(p)
    return np.array(pts)


def test_mine_on_the_start_point_is_an_error_and_just_outside_is_not() -> None:
    data = copy.deepcopy(V2)
    start = data['guidance']['start']
    data['minefield'] = {'mines': [{'x': start['x_m'] + 0.5, 'y': start['y_m']}]}
    with pytest.raises(ScenarioError, match='from the vehicle start'):
        scenario_from_dict(data)
    data['minefield'] = {'mines': [{'x': start['x_m'] + 1.35, 'y': start['y_m']}]}
    assert len(scenario_from_dict(data).minefield) == 1  # inside R_avoid: allowed, reported
    data['minefield'] = {'random_uniform': {'n': 1, 'x_range': [start['x_m'], start['x_m'] + 0.1],
                                            'y_range': [start['y_m'], start['y_m'] + 0.1],
                                            'seed': 0}}
    assert len(scenario_from_dict(data).minefield) == 1  # a random draw is data, classified


_junk = st.one_of(st.binary(max_size=300), st.text(max_size=200).map(str.encode),
                  st.lists(st.sampled_from(['[', ']', '{', '}', '&a ', '*a', ': ', '- ', '\n',
                                            '!!', 'x', '1e5', '"', "'", '|', '>', '? ']),
                           max_size=80).map(lambda t: ''.join(t).encode()))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(content=_junk)
def test_fuzzed_files_raise_only_the_loaders_errors(tmp_path: Path, content: bytes) -> None:
    tried('fuzzed scenario/minefield files')
    path = tmp_path / 'fuzz.yaml'
    path.write_bytes(content)
    for loader, error in ((load_scenario, ScenarioError), (load_minefield, MinefieldError)):
        with contextlib.suppress(error):
            loader(path)
    os.unlink(path)
