"""Scenario overrides by dotted keys (``--set guidance.avoidance.mode=cottle1993``, ``--seed``).

Shared by ``auv-sim``, ``auv-mission`` and ``auv-campaign``: an override writes one value into
the parsed scenario mapping before it is validated, so a bad key or value gets the scenario's
own error naming the field.
"""
from __future__ import annotations

import argparse
import copy
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from auv_bringup.errors import ScenarioError
from auv_bringup.scenario.loader import Scenario, read_yaml_mapping, scenario_from_dict

__all__ = [
    'add_override_arguments',
    'apply_override',
    'apply_overrides',
    'load_scenario_with',
    'parse_set',
    'read_scenario_dict',
    'set_minefield_seed',
]


def parse_set(text: str) -> tuple[str, Any]:
    """``'a.b=value'`` -> ``('a.b', value)``; the value is YAML-typed (``1`` int, ``x`` str)."""
    key, sep, raw = text.partition('=')
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(f'--set {text!r}: must be KEY=VALUE with a dotted scenario key')
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as err:
        raise ScenarioError(f'--set {key}: value {raw!r} is not valid YAML ({err})') from err
    return key, value


def apply_override(d: dict[str, Any], key: str, value: Any) -> None:
    """Write ``value`` at dotted ``key`` of ``d`` in place (missing mappings are created).

    A part that is an integer indexes a list (``guidance.track.waypoints.1``).
    """
    parts = key.split('.')
    if not all(parts):
        raise ScenarioError(f'{key}: empty part in dotted key')
    node: Any = d
    for i, part in enumerate(parts):
        where = '.'.join(parts[:i + 1])
        last = i == len(parts) - 1
        if isinstance(node, list):
            try:
                idx = int(part)
                node[idx]
            except (ValueError, IndexError) as err:
                raise ScenarioError(f'{where}: not an index of a list of {len(node)}') from err
            if last:
                node[idx] = value
            else:
                node = node[idx]
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"{where}: '{'.'.join(parts[:i])}' is not a mapping")
        if last:
            node[part] = value
        else:
            if node.get(part) is None:
                node[part] = {}
            node = node[part]


def apply_overrides(d: Mapping[str, Any], overrides: Iterable[tuple[str, Any]]
                    ) -> dict[str, Any]:
    """A deep copy of ``d`` with every ``(key, value)`` applied in order."""
    out = copy.deepcopy(dict(d))
    for key, value in overrides:
        apply_override(out, key, copy.deepcopy(value))
    return out


def set_minefield_seed(d: dict[str, Any], seed: int) -> None:
    """Set the seed of the scenario's random minefield (in place)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f'--seed: must be an integer >= 0, got {seed!r}')
    mf = d.get('minefield')
    inner = mf.get('minefield', mf) if isinstance(mf, dict) else None
    if not isinstance(inner, dict) or not isinstance(inner.get('random_uniform'), dict):
        raise ScenarioError('--seed: the scenario has no minefield.random_uniform to seed')
    inner['random_uniform']['seed'] = seed


def read_scenario_dict(path: str | Path) -> dict[str, Any]:
    """The parsed (not yet validated) mapping of a scenario file."""
    return read_yaml_mapping(path)


def load_scenario_with(path: str | Path, sets: Iterable[str] = (),
                       seed: int | None = None) -> Scenario:
    """Read a scenario file, apply ``--set`` texts and ``--seed``, validate."""
    d = apply_overrides(read_scenario_dict(path), [parse_set(s) for s in sets])
    if seed is not None:
        set_minefield_seed(d, seed)
    return scenario_from_dict(d, source_name=Path(path).stem)


def add_override_arguments(ap: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE`` (repeatable) and ``--seed N`` on a command line."""
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='override a scenario field by its dotted key, e.g. '
                         'guidance.avoidance.mode=cottle1993 (YAML-typed value; repeatable)')
    ap.add_argument('--seed', type=int, default=None,
                    help="seed of the scenario's random minefield (minefield.random_uniform)")
