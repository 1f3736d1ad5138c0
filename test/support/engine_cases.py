"""Seeded random cases of the engine's float paths, run compiled (test_engine_kernels.py) and
interpreted (the same module in an ``AUV_NO_JIT=1`` subprocess); floats as hex strings."""
from __future__ import annotations

import math

import numpy as np

from auv_autopilot.gains import APPENDIX_A_GAINS
from auv_autopilot.sliding_mode import SlidingModeController
from auv_dynamics.integrator import IntegratorMode
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import Current, VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState

P = VehicleParams.from_thesis()
Row = list[str | int]


def hexes(values: tuple[float | bool | int, ...]) -> Row:
    """Floats as hex (exact, signed zeros kept), flags and status as ints."""
    return [v.hex() if isinstance(v, float) else int(v) for v in values]


def law_cases(n: int) -> list[Row]:
    """``compute_floats`` of two controllers on ``n`` random inputs."""
    rng = np.random.default_rng(5)
    ctrls = [SlidingModeController(P), SlidingModeController(
        P, APPENDIX_A_GAINS, ActuatorLimits(rpm_max=300.0, rudder_limit_rad=0.2),
        allow_reverse_thrust=True)]
    out: list[Row] = []
    for i in range(n):
        x = rng.normal(0.0, 1.0, 15) * rng.choice([0.01, 1.0, 30.0, 1e3])
        x[0] = rng.choice([rng.uniform(-0.2, 1.5), 0.0, -0.0, 0.1, rng.normal(0.0, 1e-3)])
        x[3] = rng.uniform(-4.0, 4.0) if i % 3 else rng.choice([math.pi, -math.pi, -0.0])
        if i % 5 == 0:
            x[rng.integers(1, 15)] = rng.choice([0.0, -0.0])
        out.append(hexes(ctrls[i % 2].compute_floats(*(float(e) for e in x))))
    return out


def plant_cases(n: int) -> list[Row]:
    """Three ``Plant.advance`` holds from each of ``n`` random states, five configurations."""
    rng = np.random.default_rng(6)
    configs: list[dict[str, object]] = [
        {}, {'limits': ActuatorLimits(rudder_time_constant_s=0.3, rpm_time_constant_s=0.5)},
        {'current': Current(0.1, -0.05), 'dt_s': 0.03}, {'integrator': IntegratorMode.COTTLE1993},
        {'integrator': IntegratorMode.COTTLE1993,
         'limits': ActuatorLimits(rudder_time_constant_s=0.2, rpm_time_constant_s=0.4)}]
    out: list[Row] = []
    for cfg in configs:
        plant = Plant(P, state0=VehicleState(0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0),
                      **cfg)  # type: ignore[arg-type]
        for _ in range(n):
            s = rng.normal(0.0, 1.0, 6) * [0.5, 0.1, 0.1, 3.0, 50.0, 50.0]
            plant.reset(VehicleState(0.0, *(float(e) for e in s)), actuators=ActuatorCommand(
                float(rng.uniform(-600, 600)), float(rng.normal(0, 0.5)), 0.0))
            for _ in range(3):
                plant.advance(float(rng.choice([rng.uniform(-700, 700), -0.0, 500.0])),
                              float(rng.normal(0.0, 0.6)), float(rng.normal(0.0, 0.6)),
                              float(rng.choice([0.1, 0.05, 0.37])))
                a = plant.commanded_actuators
                out.append(hexes((plant.t_s, *plant.x, a.rpm, a.bow_rudder_rad,
                                  a.stern_rudder_rad)))
    return out
