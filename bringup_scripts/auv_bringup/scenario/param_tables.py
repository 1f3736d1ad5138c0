"""Markdown tables of the node parameters, generated from the dataclass schema.

The docs (docs/nodes_plant_autopilot.md, docs/nodes_guidance_sonar.md, docs/bridge.md) hold
each table between ``<!-- params:<table> -->`` and ``<!-- /params:<table> -->``;
``test/auv_common/test_params_schema.py`` checks that they equal :func:`tables`, and
``python -m auv_bringup.scenario.param_tables --write`` rewrites them. Parameters a node declares
itself (topics, input checks, the path generator's mode and waypoint arrays, ...) are in
hand-written tables next to these.
"""
from __future__ import annotations

import argparse
import re
from functools import partial
from pathlib import Path

from auv_autopilot.node_params import AutopilotNodeParams
from auv_common.param_schema import ParamSpec, param_specs
from auv_bridge.bridge_params import BridgeParams
from auv_dynamics.plant_node_params import PlantNodeParams
from auv_guidance.path_generator import PathGeneratorParams
from auv_guidance.path_generator_node import NODE_DEFAULTS as GUIDANCE_DEFAULTS
from auv_sonar_sim.localization import LocalizationParams
from auv_sonar_sim.sonar import SonarParams

__all__ = ['tables', 'render', 'DOCS', 'main']

DOCS = ('docs/nodes_plant_autopilot.md', 'docs/nodes_guidance_sonar.md', 'docs/bridge.md')
_TYPE = {'bool': 'bool', 'int': 'int', 'float': 'double', 'str': 'string',
         'float_array': 'double[]'}


def _float(v: float) -> str:
    text = f'{v:.6g}'
    return text if any(c in text for c in '.ein') else text + '.0'


def _value(value: object) -> str:
    if isinstance(value, bool):
        return f'`{str(value).lower()}`'
    if isinstance(value, float):
        return f'`{_float(value)}`'
    if isinstance(value, list):
        return '`[' + ', '.join(_float(v) for v in value) + ']`'
    return f'`{value!r}`' if isinstance(value, str) else f'`{value}`'


def render(specs: list[ParamSpec]) -> str:
    """One markdown table: name, type, default, unit, allowed values, meaning."""
    rows = ['| name | type | default | unit | allowed | meaning |', '|---|---|---|---|---|---|']
    for s in specs:
        allowed = s.range_text().replace('|', '\\|') or '–'
        rows.append(f'| `{s.name}` | {_TYPE[s.kind]} | '
                    f'{"unset" if s.default is None else _value(s.default)} | '
                    f'{s.unit or "–"} | {allowed} | {s.doc} |')
    return '\n'.join(rows)


def tables() -> dict[str, str]:
    """``{table name: markdown}`` for every node's schema parameters."""
    g = GUIDANCE_DEFAULTS
    return {
        'plant': render(param_specs(PlantNodeParams)),
        'autopilot': render(param_specs(AutopilotNodeParams)),
        'path_generator': render(param_specs(PathGeneratorParams)
                                 + param_specs(g['start'], 'start', skip={'s_m', 't_s'})
                                 + param_specs(g['track'], 'track', skip={'waypoints'})
                                 + param_specs(g['profile'], 'profile')),
        'sonar': render(param_specs(SonarParams, 'sonar')),
        'localization': render(param_specs(LocalizationParams, 'localization')),
        'vehicle_bridge': render(param_specs(BridgeParams)),
    }


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(rf'(<!-- params:{name} -->\n)(.*?)(<!-- /params:{name} -->)', re.S)


def blocks(text: str) -> dict[str, str]:
    """The generated blocks found in a document."""
    return {name: m.group(2).rstrip('\n') for name in tables()
            if (m := _pattern(name).search(text))}


def _block(table: str, m: re.Match[str]) -> str:
    """A generated block with ``table`` between its markers."""
    return m.group(1) + table + '\n' + m.group(3)


def main(argv: list[str] | None = None) -> int:
    """Print the tables, or rewrite them in the docs with ``--write``."""
    ap = argparse.ArgumentParser(prog='python -m auv_bringup.scenario.param_tables')
    ap.add_argument('--write', action='store_true', help='rewrite the blocks in the docs')
    ap.add_argument('--root', type=Path, default=Path.cwd())
    args = ap.parse_args(argv)
    if not args.write:
        for name, table in tables().items():
            print(f'<!-- params:{name} -->\n{table}\n<!-- /params:{name} -->\n')
        return 0
    for doc in DOCS:
        path = args.root / doc
        text = path.read_text()
        for name, table in tables().items():
            text = _pattern(name).sub(partial(_block, table), text)
        path.write_text(text)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
