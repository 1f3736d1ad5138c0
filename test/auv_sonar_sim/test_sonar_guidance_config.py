"""The shipped YAML files (ros__parameters form) hold the dataclass defaults (SI)."""
from __future__ import annotations

import math
from typing import Any

import pytest
import yaml

from auv_guidance.path_generator import PathGeneratorParams
from auv_sonar_sim.localization import LocalizationParams
from auv_sonar_sim.sonar import SonarParams
from test.support.paths import REPO


def _check(obj: Any, params: dict[str, Any]) -> None:
    for key, val in params.items():
        if isinstance(val, dict):
            if hasattr(obj, key):
                _check(getattr(obj, key), val)
            continue
        ref = getattr(obj, key)
        ref = getattr(ref, 'value', ref)  # Enum -> its string
        if isinstance(val, float):
            assert math.isclose(ref, val, rel_tol=1e-12), key  # printed with full precision
        else:
            assert ref == val, key


@pytest.mark.parametrize(('path', 'node', 'prefix', 'params'), [
    ('auv_guidance/config/path_generator.yaml', 'path_generator', '', PathGeneratorParams()),
    ('auv_sonar_sim/config/sonar.yaml', 'sonar', 'sonar', SonarParams()),
    ('auv_sonar_sim/config/localization.yaml', 'localization', 'localization',
     LocalizationParams()),
])
def test_yaml_matches_defaults(path: str, node: str, prefix: str, params: Any) -> None:
    """Every scalar in the file equals the corresponding dataclass default."""
    data = yaml.safe_load((REPO / path).read_text())
    values = data[node]['ros__parameters']
    _check(params, values[prefix] if prefix else values)
