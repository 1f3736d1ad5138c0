"""The offline engine's float paths: the sliding-mode law (``compute_floats``) and the plant's
hold (``Plant.advance``) give the floats of ``compute`` and ``Plant.step``, compiled equal to
interpreted bit for bit, and still reject bad input naming the field.

Compiled (numba, this process) against interpreted (``AUV_NO_JIT=1``, a subprocess) on the same
seeded random cases: every float is compared by its hex form (signed zeros included).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import auv_autopilot.sliding_mode as sliding_mode
import auv_dynamics.plant as plant_module
from auv_autopilot.errors import AutopilotInputError
from auv_autopilot.gains import APPENDIX_A_GAINS
from auv_autopilot.sliding_mode import SlidingModeController
from auv_dynamics.errors import CommandError, ParameterError
from auv_dynamics.integrator import IntegratorMode
from auv_common.jit import JIT_AVAILABLE, enable_jit, jit_active
from auv_common.limits import ActuatorLimits
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from test.support import engine_cases
from test.support.paths import REPO

P = VehicleParams.from_thesis()
N_LAW, N_PLANT = 4000, 400

def _interpreted(fn: str, n: int) -> list[list[object]]:
    code = ('import json, sys\nimport auv_common.jit as j, test.support.engine_cases as c\n'
            f'assert not j.JIT_AVAILABLE\njson.dump(c.{fn}({n}), sys.stdout)\n')
    env = {**os.environ, 'AUV_NO_JIT': '1', 'PYTHONPATH': str(REPO)}
    res = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         timeout=120, check=False)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)  # type: ignore[no-any-return]


def _compiled(fn: str, n: int) -> list[list[object]]:
    assert JIT_AVAILABLE and enable_jit() and jit_active()
    rows = json.loads(json.dumps(getattr(engine_cases, fn)(n)))
    for kernel in (sliding_mode.sliding_mode_law, plant_module.hold_step):
        assert type(kernel).__name__ == 'CPUDispatcher'  # they ran compiled
    return rows  # type: ignore[no-any-return]


def test_law_compiled_equals_interpreted_bit_for_bit() -> None:
    compiled, interpreted = _compiled('law_cases', N_LAW), _interpreted('law_cases', N_LAW)
    assert len(compiled) == N_LAW
    assert sum(1 for c in compiled if c[9] or c[10] or c[11]) > N_LAW // 10  # clipping seen
    assert sum(1 for c in compiled if c[12]) > N_LAW // 20  # and low speed
    for i, (a, b) in enumerate(zip(compiled, interpreted, strict=True)):
        assert a == b, f'case {i}'


def test_plant_hold_compiled_equals_interpreted_bit_for_bit() -> None:
    compiled = _compiled('plant_cases', N_PLANT)
    interpreted = _interpreted('plant_cases', N_PLANT)
    assert len(compiled) == 5 * 3 * N_PLANT
    for i, (a, b) in enumerate(zip(compiled, interpreted, strict=True)):
        assert a == b, f'case {i}'


def test_compute_floats_are_compute() -> None:
    rng = np.random.default_rng(7)
    ctrl = SlidingModeController(P, APPENDIX_A_GAINS)
    for _ in range(200):
        x = [float(e) for e in rng.normal(0.0, 1.0, 15)]
        x[0] = float(rng.uniform(0.2, 1.5))
        out = ctrl.compute(np.array(x[:6]), np.array(x[6:9]), np.array(x[9:12]),
                           np.array(x[12:]))
        f = ctrl.compute_floats(*x)
        assert out.sigma.tolist() == list(f[0:3])
        assert out.delta_unsaturated.tolist() == list(f[3:6])
        assert (out.command.rpm, out.command.bow_rudder_rad, out.command.stern_rudder_rad) \
            == f[6:9]
        assert out.saturated == f[9:12] and out.low_speed == f[12] and f[13] == 0


def test_compute_floats_reject_bad_input_naming_it() -> None:
    ctrl = SlidingModeController(P)
    good = [0.6, 0.0, 0.0, 0.1, 1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 0.6, 0.0, 0.0, 0.0, 0.0]
    for i, name in [(0, 'x'), (5, 'x'), (7, 'yd'), (10, 'yd_dot'), (14, 'yd_ddot')]:
        for bad in (math.nan, math.inf):
            args = list(good)
            args[i] = bad
            with pytest.raises(AutopilotInputError, match=f'{name} must be finite'):
                ctrl.compute_floats(*args)
    args = list(good)
    args[1] = 1e200  # finite, but V * R * m overflows to inf: no NaN reaches an actuator
    args[2] = 1e200
    with pytest.raises(AutopilotInputError, match='overflowed'):
        ctrl.compute_floats(*args)


def test_advance_is_step() -> None:
    lim = ActuatorLimits(rudder_time_constant_s=0.2)
    a = Plant(P, limits=lim, state0=VehicleState(0.0, 0.6, 0.0, 0.0, 0.1, 0.0, 0.0))
    b = Plant(P, limits=lim, state0=VehicleState(0.0, 0.6, 0.0, 0.0, 0.1, 0.0, 0.0))
    for k in range(50):
        cmd = (400.0 + k, 0.3 * math.sin(k), -0.5)
        s = a.step(ActuatorCommand(*cmd), 0.1)
        b.advance(*cmd, 0.1)
        assert (s.t_s, s.u_m_s, s.v_m_s, s.r_rad_s, s.psi_rad, s.x_m, s.y_m) == (b.t_s, *b.x)
        assert a.commanded_actuators == b.commanded_actuators
    # other number types take the checked path and give the same floats
    b.advance(np.float64(400.0), 0, np.float32(0.25), 0.1)  # type: ignore[arg-type]
    a.step(ActuatorCommand(400.0, 0.0, float(np.float32(0.25))), 0.1)
    assert a.x == b.x


def test_advance_rejects_bad_command_and_duration() -> None:
    plant = Plant(P, state0=VehicleState(0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0))
    plant.advance(400.0, 0.1, 0.0, 0.1)
    before = (plant.t_s, plant.x)
    for cmd, name in [((math.nan, 0.0, 0.0), 'rpm'), ((400.0, math.inf, 0.0), 'bow_rudder_rad'),
                      ((400.0, 0.0, -math.inf), 'stern_rudder_rad'),
                      ((400.0, 'x', 0.0), 'bow_rudder_rad')]:
        with pytest.raises(CommandError, match=f'ActuatorCommand.{name} must be a finite'):
            plant.advance(*cmd, 0.1)  # type: ignore[arg-type]
    for duration in (0.0, -0.1, math.nan, math.inf):
        with pytest.raises(ParameterError, match='duration_s must be finite and > 0'):
            plant.advance(400.0, 0.0, 0.0, duration)
    assert (plant.t_s, plant.x) == before  # state untouched
    plant.advance(400.0, 0.1, 0.0, 0.1)  # and still usable
    assert plant.t_s == pytest.approx(0.2)


def test_plant_configuration_is_fixed() -> None:
    # The hold constants are cached from it: a changed limit would be silently ignored.
    plant = Plant(P, integrator=IntegratorMode.RK4,
                  state0=VehicleState(0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0))
    for name in ('params', 'limits', 'current', 'integrator', 'dt_s'):
        with pytest.raises(AttributeError):
            setattr(plant, name, getattr(plant, name))
