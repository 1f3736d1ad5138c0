"""Scenario format: every thesis scenario loads; malformed files name the field."""
from __future__ import annotations

import contextlib
import copy
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auv_bringup.errors import ScenarioError
from auv_bringup.scenario.loader import GuidanceKind, load_scenario, scenario_from_dict
from test.support.fuzz_report import tried
from test.support.paths import SCENARIOS as SCENARIO_DIR

SCENARIOS = sorted(SCENARIO_DIR.glob('*.yaml'))
FIGURES = {'III-1', 'III-2', 'III-3', 'III-4', 'III-5', 'III-6', 'IV-2', 'IV-3', 'IV-4', 'IV-5',
           'IV-6', 'IV-7', 'V-1', 'V-2', 'V-3', 'V-4', 'V-5'}
BASE = yaml.safe_load((SCENARIO_DIR / 'V-2_single_mine.yaml').read_text())


def test_one_scenario_per_thesis_figure() -> None:
    figures = {load_scenario(p).figure for p in SCENARIOS} - {''}  # '': not a thesis figure
    assert figures == FIGURES


@pytest.mark.parametrize('path', SCENARIOS, ids=lambda p: p.stem)
def test_scenario_is_consistent(path: Path) -> None:
    sc = load_scenario(path)
    assert sc.steps == round(sc.duration_s / sc.dt_s) > 0
    if sc.guidance_kind is GuidanceKind.TRACK:
        assert sc.track is not None and len(sc.track.waypoints) >= 2
    else:
        assert sc.profile is not None


@pytest.mark.parametrize(('edit', 'field'), [
    (lambda d: d.update(duration_s='long'), 'duration_s'),
    (lambda d: d.update(duration_s=-1.0), 'duration_s'),
    (lambda d: d.update(integrator='euler'), 'integrator'),
    (lambda d: d.update(colour='red'), 'colour'),
    (lambda d: d['guidance'].update(speed_m_s=0.0), 'guidance.speed_m_s'),
    (lambda d: d['guidance']['start'].update(theta_rad=float('nan')), 'guidance.start.theta_rad'),
    (lambda d: d['guidance']['track'].update(waypoints=[[0.0, 0.0]]), 'guidance.track'),
    (lambda d: d['guidance']['track']['waypoints'].__setitem__(0, 'a'),
     'guidance.track.waypoints[0]'),
    (lambda d: d.setdefault('vehicle', {}).update(current={'x_m_s': 'fast'}),
     'vehicle.current.x_m_s'),
    (lambda d: d.setdefault('vehicle', {}).update(limits={'rudder_limit_rad': 3.0}),
     'vehicle.limits'),
    (lambda d: d.update(minefield={'mines': [{'x': 1.0}]}), 'minefield.mines[0]'),
    (lambda d: d.update(sonar={'range_max_m': -5.0}), 'sonar'),
    (lambda d: d.update(autopilot={'gains': 'fast'}), 'autopilot.gains'),
    (lambda d: d['guidance'].update(avoidance={'mode': 'magic'}), 'guidance.avoidance.mode'),
    (lambda d: d['guidance'].update(profile={'kind': 'zero'}), 'guidance.profile'),
])
def test_malformed_scenarios_name_the_field(edit, field: str) -> None:  # type: ignore[no-untyped-def]
    data = copy.deepcopy(BASE)
    edit(data)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert field in str(info.value)


def test_not_yaml_and_missing_file(tmp_path: Path) -> None:
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: [unclosed')
    with pytest.raises(ScenarioError, match='not valid YAML'):
        load_scenario(bad)
    with pytest.raises(ScenarioError, match=r'missing\.yaml'):
        load_scenario(tmp_path / 'missing.yaml')


_leaf = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True),
                  st.text(max_size=5), st.lists(st.floats(-10, 10), max_size=3))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from([('duration_s',), ('guidance', 'speed_m_s'),
                             ('guidance', 'start', 'x_m'), ('guidance', 'track', 'waypoints'),
                             ('guidance', 'track', 'reached_radius_m'), ('minefield',),
                             ('minefield', 'mines'), ('sonar',), ('vehicle',), ('autopilot',),
                             ('guidance', 'avoidance'), ('guidance', 'k_per_m')]),
       value=_leaf)
def test_fuzzed_scenarios_raise_only_scenario_errors(path: tuple[str, ...], value) -> None:  # type: ignore[no-untyped-def]
    tried('malformed scenarios')
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node.setdefault(key, {})
    node[path[-1]] = value
    with contextlib.suppress(ScenarioError):
        scenario_from_dict(data)

