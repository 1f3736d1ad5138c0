"""Parameters tell the truth: one schema from the dataclasses, for the nodes and the runner.

- the schema's names are ``to_flat``'s, and building back gives the same object;
- descriptor ranges match the dataclass validation (outside: refused naming the field);
- for every node, the parameters the runner writes (graph_params) are declared by the node
  with the same types, and every scenario key reaches the node it configures;
- parameters are read-only: setting one at run time is refused with a reason;
- an unknown parameter in a params file makes the node exit with code 2, naming it;
- every key of a shipped config file is declared by its node, at the node's default.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import rclpy
import rclpy.context
import yaml
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_autopilot.autopilot_node import AutopilotNode
from auv_autopilot.gains import SlidingModeGains
from auv_autopilot.node_params import AutopilotNodeParams
from auv_bridge.bridge_node import VehicleBridge
from auv_bridge.bridge_params import BridgeParams
from auv_bridge.protocol import free_udp_ports
from auv_bringup.scenario.graph_params import (BRIDGE_SKIPS, bridge_parameters, emulator_arguments,
                                      node_parameters)
from auv_bringup.scenario.param_tables import DOCS, blocks, tables
from auv_bringup.scenario.loader import scenario_from_dict
from auv_common.flat_params import to_flat
from auv_common.param_schema import ParamSpec, from_flat, param_specs
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import Current
from auv_dynamics.plant_node import PlantNode
from auv_dynamics.plant_node_params import PlantNodeParams
from auv_common.ros.params import unknown_parameters
from auv_guidance.avoidance import AvoidanceParams
from auv_guidance.kinematics import PathState
from auv_guidance.path_generator import PathGeneratorParams
from auv_guidance.path_generator_node import PathGeneratorNode
from auv_guidance.profiles import CurvatureProfile, ProfileKind
from auv_guidance.waypoints import Track, Waypoint
from auv_sonar_sim.localization import LocalizationParams
from auv_sonar_sim.localization_node import LocalizationNode
from auv_sonar_sim.sonar import SonarParams
from auv_sonar_sim.sonar_node import SonarNode
from test.support.ros2_run import ros2_run_path
from test.support.bridge import make_key
from test.support.paths import REPO
from test.support.ros_env import ros_environment

TRACK = Track([Waypoint(0.0, 0.0), Waypoint(10.0, 0.0)], speed_m_s=0.6, reached_radius_m=1.0)

# (dataclass instance, prefix, skipped fields)
SCHEMAS: list[tuple[Any, str, set[str]]] = [
    (ActuatorLimits(), 'limits', set()), (Current(), 'current', set()),
    (SonarParams(), 'sonar', set()), (LocalizationParams(), 'localization', set()),
    (AvoidanceParams(), 'avoidance', set()), (PathGeneratorParams(), '', set()),
    (TRACK, 'track', {'waypoints'}), (CurvatureProfile(ProfileKind.SINUSOID, 0.1, 20.0), 'profile',
                                      set()),
    (PathState(1.0, 2.0, 0.5), 'start', {'s_m', 't_s'}), (SlidingModeGains(), 'gains', set()),
    (PlantNodeParams(), '', set()), (AutopilotNodeParams(), '', set()),
    (BridgeParams(), '', set()),
]
# Fields whose validation also depends on another field (the descriptor holds the field's
# own bounds; the dataclass refuses the combination, naming the field).
CROSS_FIELD = {'avoidance.sensor_range_m', 'avoidance.avoid_range_m', 'all_stop_range_m',
               'track.speed_min_m_s', 'track.speed_max_m_s', 'track.speed_m_s',
               'stale.safe_after_s', 'sensor_range_m', 'avoidance.plan_margin_m',
               'avoidance.plan_rollout_margin_m'}


def _ids(case: tuple[Any, str, set[str]]) -> str:
    return f'{type(case[0]).__name__}'


@pytest.mark.parametrize('case', SCHEMAS, ids=_ids)
def test_schema_names_defaults_and_round_trip_are_to_flats(case: tuple[Any, str, set[str]]
                                                           ) -> None:
    obj, prefix, skip = case
    specs = param_specs(obj, prefix, skip=skip)
    flat = to_flat(obj, prefix, skip=skip)
    assert [s.name for s in specs] == list(flat)
    assert {s.name: s.default for s in specs} == flat
    fixed = {name: getattr(obj, name) for name in skip}
    assert from_flat(type(obj), flat, prefix, **fixed) == obj


def _leaf_cases() -> Iterator[tuple[Any, str, ParamSpec]]:
    for obj, prefix, skip in SCHEMAS:
        for spec in param_specs(obj, prefix, skip=skip):
            if spec.kind in ('int', 'float', 'float_array') and (spec.lo is not None
                                                                 or spec.hi is not None):
                yield obj, prefix, spec


def _with(obj: Any, prefix: str, spec: ParamSpec, value: float) -> Any:
    flat = to_flat(obj, prefix, skip={'waypoints', 's_m', 't_s'})
    flat[spec.name] = [value] * len(flat[spec.name]) if spec.kind == 'float_array' else value
    fixed = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)
             if f.name in ('waypoints', 's_m', 't_s')}
    return from_flat(type(obj), flat, prefix, **fixed)


@pytest.mark.parametrize(('obj', 'prefix', 'spec'), list(_leaf_cases()),
                         ids=lambda v: v.name if isinstance(v, ParamSpec) else '')
def test_descriptor_range_matches_the_dataclass_validation(obj: Any, prefix: str,
                                                           spec: ParamSpec) -> None:
    field = spec.name.rsplit('.', 1)[-1]
    # A double array has no range descriptor: declare_specs checks each element.
    rng = spec.closed_range() or dataclasses.replace(spec, kind='float').closed_range()
    assert rng is not None
    step = 1 if spec.kind == 'int' else 1e-9
    outside = [v for v in ((spec.lo if spec.lo_open else (spec.lo or 0) - step)
                           if spec.lo is not None else None,
                           (spec.hi if spec.hi_open else (spec.hi or 0) + step)
                           if spec.hi is not None else None) if v is not None]
    for value in outside if spec.kind == 'int' else [*outside, math.nan]:
        assert spec.problem(value) is not None  # the node refuses it ...
        assert spec.kind == 'float_array' or not rng[0] <= value <= rng[1]
        with pytest.raises(ValueError, match=field):  # ... and so does the dataclass
            _with(obj, prefix, spec, int(value) if spec.kind == 'int' and
                  math.isfinite(value) else value)
    if spec.name in CROSS_FIELD:
        return
    for edge in rng:  # the inside edges are accepted by both
        if math.isfinite(edge):
            _with(obj, prefix, spec, int(edge) if spec.kind == 'int' else edge)


# --- nodes ---------------------------------------------------------------------------------


@pytest.fixture
def bridge_overrides(tmp_path: Path) -> dict[str, Any]:
    bind, peer = free_udp_ports(2)
    return {'key_file': str(make_key(tmp_path / 'key')), 'link.bind': f'127.0.0.1:{bind}',
            'link.peer': f'127.0.0.1:{peer}'}


FACTORIES = {'plant': PlantNode, 'autopilot': AutopilotNode,
             'path_generator': PathGeneratorNode, 'sonar': SonarNode,
             'localization': LocalizationNode, 'vehicle_bridge': VehicleBridge}


def _build(name: str, params: dict[str, Any]) -> Node:
    return FACTORIES[name](parameter_overrides=[Parameter(k, value=v)  # type: ignore[abstract]
                                                for k, v in params.items()])


def _scenario(path: str, **changes: Any) -> dict[str, Any]:
    d = yaml.safe_load((REPO / 'scenarios' / path).read_text())
    for key, value in changes.items():
        node = d
        *parents, leaf = key.split('.')
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return d


# Every scenario key that configures a node, a changed (valid) value, the node and parameter.
_MOVED: dict[str, Any] = {
    'duration_s': 12.3, 'dt_s': 0.05, 'integrator': 'cottle1993', 'integration_step_s': 0.005,
    'vehicle.initial.offset_x_m': 0.7, 'vehicle.initial.offset_y_m': -0.4,
    'vehicle.initial.offset_heading_rad': 0.1, 'vehicle.initial.u_m_s': 0.5,
    'vehicle.initial.v_m_s': 0.01, 'vehicle.initial.r_rad_s': -0.02,
    'vehicle.current.x_m_s': 0.05, 'vehicle.current.y_m_s': -0.03,
    'vehicle.limits.rudder_limit_rad': 0.4, 'vehicle.limits.rpm_max': 450.0,
    'vehicle.limits.rudder_time_constant_s': 0.2, 'vehicle.limits.rpm_time_constant_s': 0.3,
    'autopilot.lambda': [0.1, 4.0, 4.5], 'autopilot.eta': [1.5, 3.0, 2.5],
    'autopilot.phi': [0.9, 3.1, 3.2], 'autopilot.min_speed_m_s': 0.15,
    'guidance.start.x_m': -14.0, 'guidance.start.y_m': -13.0, 'guidance.start.theta_rad': 0.7,
    'guidance.start.kappa_per_m': 0.01, 'guidance.speed_m_s': 0.55,
    'guidance.k_per_m': 0.3, 'guidance.kappa_max_per_m': 0.15, 'guidance.dkds_max_per_m2': 0.05,
    'guidance.kinematics': 'cottle1993', 'guidance.steering': 'linear',
    'guidance.all_stop_range_m': 2.5, 'guidance.approach_angle_max_rad': 1.0,
    'guidance.stall_timeout_s': 200.0, 'guidance.stall_progress_m': 1.0,
    'guidance.avoidance.sensor_range_m': 14.0, 'guidance.avoidance.avoid_range_m': 5.5,
    'guidance.avoidance.k_scale_per_m2': 0.5, 'guidance.avoidance.mode': 'cottle1993',
    'guidance.avoidance.saturation_margin_m': 0.25, 'guidance.avoidance.closing_only': False,
    'guidance.track.reached_radius_m': 1.2, 'guidance.track.speed_min_m_s': 0.25,
    'guidance.track.speed_max_m_s': 0.65, 'guidance.track.speed_rate_max_m_s2': 0.05,
    'guidance.track.criterion': 'radius',
    'sonar.range_max_m': 14.5, 'sonar.fov_rad': 3.0, 'sonar.closing_only': False,
    'sonar.range_noise_std_m': 0.1, 'sonar.bearing_noise_std_rad': 0.01,
    'sonar.detection_probability': 0.9, 'sonar.false_alarm_rate_per_scan': 0.2, 'sonar.seed': 7,
    'localization.gate_m': 2.5, 'localization.range_noise_std_m': 0.1,
    'localization.bearing_noise_std_rad': 0.01, 'localization.min_detections_to_report': 2,
    'localization.gate_mode': 'mahalanobis', 'localization.position_noise_floor_m': 0.02,
    'localization.gate_chi2': 10.0,
}
_START = (-14.0, -13.0, 0.7)
# scenario key -> [(node, parameter, expected value)]
_REACHES: dict[str, list[tuple[str, str, Any]]] = {
    'duration_s': [('plant', 'duration_s', 12.3)], 'dt_s': [('plant', 'dt_s', 0.05),
                                                            ('path_generator', 'dt_s', 0.05)],
    'integrator': [('plant', 'integrator', 'cottle1993')],
    'integration_step_s': [('plant', 'integration_step_s', 0.005)],
    'vehicle.initial.offset_x_m': [('plant', 'initial.x_m', _START[0] + 0.7)],
    'vehicle.initial.offset_y_m': [('plant', 'initial.y_m', _START[1] - 0.4)],
    'vehicle.initial.offset_heading_rad': [('plant', 'initial.heading_rad', _START[2] + 0.1)],
    'vehicle.initial.u_m_s': [('plant', 'initial.u_m_s', 0.5)],
    'vehicle.initial.v_m_s': [('plant', 'initial.v_m_s', 0.01)],
    'vehicle.initial.r_rad_s': [('plant', 'initial.r_rad_s', -0.02)],
    'autopilot.lambda': [('autopilot', 'gains.lambda', [0.1, 4.0, 4.5])],
    'autopilot.eta': [('autopilot', 'gains.eta', [1.5, 3.0, 2.5])],
    'autopilot.phi': [('autopilot', 'gains.phi', [0.9, 3.1, 3.2])],
    'autopilot.min_speed_m_s': [('autopilot', 'min_speed_m_s', 0.15)],
    'guidance.start.x_m': [('path_generator', 'start.x_m', -14.0)],
    'guidance.start.y_m': [('path_generator', 'start.y_m', -13.0)],
    'guidance.start.theta_rad': [('path_generator', 'start.heading_rad', 0.7)],
    'guidance.start.kappa_per_m': [('path_generator', 'start.kappa_per_m', 0.01)],
    'guidance.speed_m_s': [('path_generator', 'track.speed_m_s', 0.55)],
}
for _key, _value in _MOVED.items():
    _block, _, _name = _key.rpartition('.')
    if _key in _REACHES:
        continue
    if _block == 'vehicle.current':
        _REACHES[_key] = [('plant', f'current.{_name}', _value)]
    elif _block == 'vehicle.limits':
        _REACHES[_key] = [('plant', f'limits.{_name}', _value),
                          ('autopilot', f'limits.{_name}', _value)]
        if _name not in BRIDGE_SKIPS:
            _REACHES[_key].append(('vehicle_bridge', f'limits.{_name}', _value))
    elif _block in ('sonar', 'localization'):
        _REACHES[_key] = [(_block, _key, _value)]
    elif _block.startswith('guidance'):
        _REACHES[_key] = [('path_generator', _key.split('.', 1)[1], _value)]


def test_every_scenario_key_reaches_its_node(tmp_path: Path, bridge_overrides: dict[str, Any],
                                             rclpy_context: None) -> None:
    """Each moved scenario value arrives, as the node's declared value, at the nodes it
    configures; the runner writes only declared parameters, with the declared types."""
    assert set(_REACHES) == set(_MOVED)
    sc = scenario_from_dict(_scenario('V-5_ten_random_mines.yaml', **_MOVED))
    params = node_parameters(sc, minefield_file=tmp_path / 'mines.yaml')
    (tmp_path / 'mines.yaml').write_text('minefield: {units: m, mines: []}\n')
    params['vehicle_bridge'] = {**bridge_parameters(sc), **bridge_overrides}
    nodes = {name: _build(name, values) for name, values in params.items()}
    try:
        for name, node in nodes.items():
            assert unknown_parameters(node, given=params[name]) == [], name
            for key, value in params[name].items():
                declared = node.get_parameter(key)
                assert declared.type_ == Parameter(key, value=value).type_, (name, key)
        for key, targets in _REACHES.items():
            for name, param, expected in targets:
                got = nodes[name].get_parameter(param).value
                default = _build_default(name, param)
                if isinstance(expected, float):
                    assert got == pytest.approx(expected, rel=1e-12, abs=1e-12), (key, name)
                else:
                    assert list(got) == expected if isinstance(expected, list) \
                        else got == expected, (key, name, got)
                assert got != default, (key, name, 'not moved from the default')
    finally:
        for node in nodes.values():
            node.destroy_node()
    args = emulator_arguments(sc)
    assert args[args.index('--limits.rpm_max') + 1] == '450.0'


_DEFAULT_CACHE: dict[tuple[str, str], Any] = {}
_DEFAULTS = {'plant': PlantNodeParams(), 'autopilot': AutopilotNodeParams()}


def _build_default(name: str, param: str) -> Any:
    """The node's default of ``param`` (from the schema of the dataclass it declares)."""
    flat: dict[str, Any] = {}
    if name in _DEFAULTS:
        flat = to_flat(_DEFAULTS[name], '')
    elif name == 'path_generator':
        flat = {**to_flat(PathGeneratorParams(), ''),
                **{s.name: s.default for s in param_specs(
                    PathState(-15.24, -15.24, math.pi / 4), 'start', skip={'s_m', 't_s'})},
                **to_flat(Track([Waypoint(0, 0), Waypoint(1, 0)], speed_m_s=0.6096,
                                reached_radius_m=1.524), 'track', skip={'waypoints'})}
    elif name == 'sonar':
        flat = to_flat(SonarParams(), 'sonar')
    elif name == 'localization':
        flat = to_flat(LocalizationParams(), 'localization')
    elif name == 'vehicle_bridge':
        flat = to_flat(ActuatorLimits(), 'limits')
    return flat[param]


def test_profile_scenario_reaches_the_path_generator(tmp_path: Path, rclpy_context: None
                                                     ) -> None:
    sc = scenario_from_dict(_scenario('III-2_sinusoid_shallow.yaml', **{
        'guidance.profile.amplitude_per_m': 0.1, 'guidance.profile.wavelength_m': 50.0,
        'guidance.profile.phase_rad': 0.3, 'guidance.speed_m_s': 0.5}))
    params = node_parameters(sc, minefield_file=tmp_path / 'mines.yaml')['path_generator']
    node = _build('path_generator', params)
    try:
        assert unknown_parameters(node, given=params) == []
        got = {k: node.get_parameter(k).value for k in (
            'profile.amplitude_per_m', 'profile.wavelength_m', 'profile.phase_rad',
            'profile.speed_m_s', 'mode')}
        assert got == {'profile.amplitude_per_m': 0.1, 'profile.wavelength_m': 50.0,
                       'profile.phase_rad': 0.3, 'profile.speed_m_s': 0.5, 'mode': 'profile'}
    finally:
        node.destroy_node()


@pytest.mark.parametrize(('name', 'param', 'value'), [
    ('plant', 'limits.rpm_max', -5.0), ('autopilot', 'gains', 'appendix_a'),
    ('path_generator', 'avoidance.avoid_range_m', 1.0), ('sonar', 'sonar.seed', 3),
    ('localization', 'localization.gate_m', 1.0), ('vehicle_bridge', 'limits.rpm_max', 100.0)])
def test_a_parameter_set_at_run_time_is_refused_with_a_reason(
        name: str, param: str, value: Any, bridge_overrides: dict[str, Any],
        rclpy_context: None) -> None:
    node = _build(name, bridge_overrides if name == 'vehicle_bridge' else {})
    try:
        before = node.get_parameter(param).value
        result = node.set_parameters([Parameter(param, value=value)])[0]
        assert not result.successful and 'read-only' in result.reason, result.reason
        assert node.get_parameter(param).value == before
        descriptor = node.describe_parameter(param)
        assert descriptor.read_only
    finally:
        node.destroy_node()


def test_descriptors_carry_unit_and_range(rclpy_context: None) -> None:
    node = _build('plant', {})
    try:
        d = node.describe_parameter('limits.rudder_limit_rad')
        assert '[rad]' in d.description and '(0, 1.5708]' in d.description
        r = d.floating_point_range[0]
        assert r.from_value == math.nextafter(0.0, 1.0) and r.to_value == math.pi / 2
        i = node.describe_parameter('lockstep.min_subscribers').integer_range[0]
        assert i.from_value == 0
        with pytest.raises(ValueError, match=r'limits\.rpm_max must be > 0'):
            _build('plant', {'limits.rpm_max': -5.0})
        with pytest.raises(ValueError, match=r"integrator must be one of \['rk4', 'cottle1993'\]"):
            _build('plant', {'integrator': 'euler'})
    finally:
        node.destroy_node()


@pytest.mark.parametrize(('package', 'name'), [('auv_dynamics', 'plant'),
                                             ('auv_sonar_sim', 'sonar'),
                                             ('auv_bridge', 'vehicle_bridge')])
def test_an_unknown_params_file_key_exits_2_naming_it(
        tmp_path: Path, package: str, name: str, bridge_overrides: dict[str, Any]) -> None:
    params = tmp_path / f'{name}.yaml'
    known = bridge_overrides if name == 'vehicle_bridge' else {}
    params.write_text(yaml.safe_dump({name: {'ros__parameters': {
        'vehicle.mass_kg': 9999.0, 'lockstep': True, **known}}}))
    run = subprocess.run([str(ros2_run_path(package, name)), '--ros-args',
                          '--params-file', str(params)], env=ros_environment(),
                         capture_output=True, text=True, timeout=60, check=False)
    assert run.returncode == 2, run.stdout + run.stderr
    assert "invalid configuration: unknown parameter(s) ['vehicle.mass_kg']" in run.stderr


@pytest.mark.parametrize('given', [['-p', 'vehicle.mass_kg:=9999.0'],
                                   ['-p', 'plant:vehicle.mass_kg:=9999.0']])
def test_an_unknown_command_line_parameter_exits_2_naming_it(given: list[str]) -> None:
    run = subprocess.run([str(ros2_run_path('auv_dynamics', 'plant')), '--ros-args',
                          '-p', 'lockstep:=true', *given], env=ros_environment(),
                         capture_output=True,
                         text=True, timeout=60, check=False)
    assert run.returncode == 2, run.stdout + run.stderr
    assert "invalid configuration: unknown parameter(s) ['vehicle.mass_kg']" in run.stderr


def test_unknown_parameters_reads_the_context_of_the_node() -> None:
    context = rclpy.context.Context()
    rclpy.init(context=context, args=['--ros-args', '-p', 'extra:=1', '-p',
                                      'limits.rpm_max:=400.0', '-p', 'other_node:ignored:=2'])
    try:
        node = PlantNode(context=context)
        try:
            assert unknown_parameters(node) == ['extra']
            assert node.get_parameter('limits.rpm_max').value == 400.0
            assert unknown_parameters(node, given=['limits.rpm_max', 'b', 'a']) == ['a', 'b']
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def _flatten(d: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = f'{prefix}.{k}' if prefix else k
        if isinstance(v, dict):
            out.update(_flatten(v, name))
        else:
            out[name] = v
    return out


@pytest.mark.parametrize(('path', 'name'), [
    ('auv_dynamics/config/plant.yaml', 'plant'),
    ('auv_autopilot/config/autopilot.yaml', 'autopilot'),
    ('auv_guidance/config/path_generator.yaml', 'path_generator'),
    ('auv_sonar_sim/config/sonar.yaml', 'sonar'),
    ('auv_sonar_sim/config/localization.yaml', 'localization'),
    ('auv_bridge/config/bridge.yaml', 'vehicle_bridge')])
def test_shipped_config_keys_are_declared_at_their_defaults(
        path: str, name: str, bridge_overrides: dict[str, Any], rclpy_context: None) -> None:
    values = _flatten(yaml.safe_load((REPO / path).read_text())[name]['ros__parameters'])
    node = _build(name, bridge_overrides if name == 'vehicle_bridge' else {})
    try:
        for key, value in values.items():
            assert node.has_parameter(key), f'{path}: {key} is not a parameter of {name}'
            if key in bridge_overrides:
                continue
            got = node.get_parameter(key).value
            got = list(got) if isinstance(value, list) else got
            assert got == (pytest.approx(value, rel=1e-12) if isinstance(value, float)
                           else value), f'{path}: {key} = {value!r}, node default {got!r}'
    finally:
        node.destroy_node()


def test_scenario_error_names_the_missing_field() -> None:
    d = _scenario('V-2_single_mine.yaml')
    del d['guidance']['track']['reached_radius_m']
    with pytest.raises(ValueError, match=r"guidance\.track: missing required key\(s\) "
                                         r"\['reached_radius_m'\]"):
        scenario_from_dict(copy.deepcopy(d))


def test_doc_parameter_tables_are_the_schema() -> None:
    """The generated blocks of the docs equal the schema (regenerate them with
    ``python -m auv_bringup.scenario.param_tables --write``)."""
    found: dict[str, str] = {}
    for doc in DOCS:
        found.update(blocks((REPO / doc).read_text()))
    assert found == tables()
