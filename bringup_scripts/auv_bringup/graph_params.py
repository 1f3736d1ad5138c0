"""Per-node ROS parameters of a scenario, from the same objects the offline simulator uses.

Written as ``ros__parameters`` YAML files (one per node) that the mission runner passes with
``--params-file``; a user can start the same nodes with ``ros2 run ... --params-file`` too.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from auv_dynamics.flat_params import to_flat

from auv_bringup.scenario import GuidanceKind, Scenario

__all__ = ['node_parameters', 'write_minefield', 'write_parameter_files', 'ODOMETRY_SUBSCRIBERS']

#: Nodes of the graph that subscribe odometry (the plant waits for all of them + runner).
ODOMETRY_SUBSCRIBERS = ('sonar', 'localization', 'autopilot')


def node_parameters(sc: Scenario, *, minefield_file: Path,
                    lockstep: bool = True) -> dict[str, dict[str, Any]]:
    """``{node_name: {parameter: value}}`` for plant, autopilot, path_generator, sonar and
    localization. The sonar reads the simulated minefield from ``minefield_file`` (write it
    with :func:`write_minefield`)."""
    x, y, psi = sc.initial_pose
    plant = {
        'lockstep': lockstep, 'dt_s': sc.dt_s, 'duration_s': sc.duration_s,
        'integrator': sc.integrator.value, 'integration_step_s': sc.integration_step_s,
        'initial.x_m': x, 'initial.y_m': y, 'initial.heading_rad': psi,
        'initial.u_m_s': sc.initial_u_m_s, 'initial.v_m_s': sc.initial.v_m_s,
        'initial.r_rad_s': sc.initial.r_rad_s,
        'current.x_m_s': sc.current.x_m_s, 'current.y_m_s': sc.current.y_m_s,
        **to_flat(sc.limits, 'limits'),
    }
    autopilot = {
        'lockstep': lockstep, 'min_speed_m_s': sc.min_speed_m_s,
        'gains.lambda': list(sc.gains.lambda_), 'gains.eta': list(sc.gains.eta),
        'gains.phi': list(sc.gains.phi),
        'limits.rudder_limit_rad': sc.limits.rudder_limit_rad,
        'limits.rpm_max': sc.limits.rpm_max,
        'open_loop.enabled': sc.open_loop is not None,
    }
    if sc.open_loop is not None:
        autopilot.update(to_flat(sc.open_loop, 'open_loop'))
    guidance: dict[str, Any] = {
        'lockstep': lockstep, 'dt_s': sc.dt_s,
        'start.x_m': sc.start.x_m, 'start.y_m': sc.start.y_m,
        'start.heading_rad': sc.start.theta_rad, 'start.kappa_per_m': sc.start.kappa_per_m,
        **to_flat(sc.path_params, ''),
    }
    if sc.guidance_kind is GuidanceKind.TRACK:
        assert sc.track is not None
        wps = sc.track.waypoints
        guidance.update({
            'mode': 'track', 'step_on': 'estimates',
            'track.waypoints_x_m': [w.x_m for w in wps],
            'track.waypoints_y_m': [w.y_m for w in wps],
            'track.times_s': [w.time_s if w.time_s is not None else -1.0 for w in wps],
            **to_flat(sc.track, 'track', skip={'waypoints'}),
        })
    else:
        assert sc.profile is not None
        guidance.update({'mode': 'profile', 'step_on': 'odometry',
                         'profile.speed_m_s': sc.speed_m_s, **to_flat(sc.profile, 'profile')})
    sonar = {'lockstep': lockstep, 'minefield_file': str(minefield_file),
             **to_flat(sc.sonar, 'sonar')}
    localization = {'lockstep': lockstep, **to_flat(sc.localization, 'localization')}
    return {'plant': plant, 'autopilot': autopilot, 'path_generator': guidance,
            'sonar': sonar, 'localization': localization}


def write_minefield(sc: Scenario, path: Path) -> Path:
    """The scenario's true minefield as an explicit minefield YAML file (SI)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    mines = [{'id': int(i), 'x': float(p[0]), 'y': float(p[1])}
             for i, p in zip(sc.minefield.ids, sc.minefield.positions_m, strict=False)]
    path.write_text(yaml.safe_dump({'minefield': {'units': 'm', 'mines': mines}}))
    return path


def write_parameter_files(params: dict[str, dict[str, Any]], directory: Path) -> dict[str, Path]:
    """One ``<node>.yaml`` in ``ros__parameters`` form per node; returns the paths."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = {}
    for node, values in params.items():
        path = directory / f'{node}.yaml'
        path.write_text(yaml.safe_dump({node: {'ros__parameters': values}}, sort_keys=True))
        paths[node] = path
    return paths
