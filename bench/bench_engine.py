"""CPU per control step of the offline engine's own part (prints figures; no asserts).

The engine's own part is what ``run_offline`` does besides the sonar, the localizer and the
path generator: the sliding-mode law, the plant's hold, the loop and its record. To measure it
without them, each mission is flown once recording what ``Sonar.scan``,
``MineLocalizer.update`` and ``PathGenerator.step`` returned, then flown again with those three
replaced by the recording (the same trajectory, checked): the CPU of the replayed run is the
engine's own (plus three list lookups per step). The law and the plant are also timed alone
on the recorded states, references and commands (a plain loop around each call, whose own
cost is included). ``time.process_time`` around whole runs, the fastest of ``--repeat``; first,
the CPU of one pass of the whole runs (nothing replayed).

Run: .venv/bin/python bench/bench_engine.py [--runs 40] [--repeat 7]
It also runs on an older source tree (``compute``/``step`` instead of ``compute_floats``/
``advance``), e.g. main from a source copy on ``PYTHONPATH``, for a before/after comparison.
"""
from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import auv_bringup.engine.offline as off
from auv_bringup.campaign.spec import load_campaign
from auv_bringup.analysis.mission_record import MissionRecord
from auv_bringup.scenario.loader import Scenario
from auv_dynamics.plant import ActuatorCommand

ROOT = Path(__file__).resolve().parents[1]
Tape = dict[str, list[Any]]


def _swap(sonar: Any, localizer: Any, generator: Any) -> tuple[Any, Any, Any]:
    old = off.Sonar, off.MineLocalizer, off.PathGenerator
    off.Sonar, off.MineLocalizer, off.PathGenerator = sonar, localizer, generator
    return old


def record(sc: Scenario) -> tuple[Tape, MissionRecord]:
    """Fly ``sc``, keeping what the sonar, the localizer and the path generator returned."""
    tape: Tape = {'scan': [], 'update': [], 'step': []}
    sonar, localizer, generator = off.Sonar, off.MineLocalizer, off.PathGenerator

    class Son(sonar):  # type: ignore[misc, valid-type]
        def scan(self, *a: Any) -> Any:
            tape['scan'].append(out := super().scan(*a))
            return out

    class Loc(localizer):  # type: ignore[misc, valid-type]
        def update(self, *a: Any) -> Any:
            tape['update'].append(out := super().update(*a))
            return out

    class Gen(generator):  # type: ignore[misc, valid-type]
        def step(self, *a: Any) -> Any:
            out = super().step(*a)
            tape['step'].append((out, self.route_version, self.route))
            return out

    old = _swap(Son, Loc, Gen)
    try:
        return tape, off.run_offline(sc)
    finally:
        _swap(*old)


def replay(sc: Scenario, tape: Tape) -> MissionRecord:
    """Fly ``sc`` with the sonar, the localizer and the path generator replayed."""
    scans, updates, steps = iter(tape['scan']), iter(tape['update']), iter(tape['step'])

    class Son:
        def __init__(self, *a: Any) -> None: ...
        def scan(self, *a: Any) -> Any:
            return next(scans)

    class Loc:
        def __init__(self, *a: Any) -> None: ...
        def update(self, *a: Any) -> Any:
            return next(updates)

    class Gen:
        planner, route_version, route = None, 0, None

        def __init__(self, *a: Any, **kw: Any) -> None: ...
        def step(self, *a: Any) -> Any:
            out, self.route_version, self.route = next(steps)
            return out

    old = _swap(Son, Loc, Gen)
    try:
        return off.run_offline(sc)
    finally:
        _swap(*old)


def fastest(fn: Callable[[], None], repeat: int) -> float:
    """Fastest CPU time of ``repeat`` calls (s)."""
    best = float('inf')
    for _ in range(repeat):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return best


def law_loop(sc: Scenario, tape: Tape, rec: MissionRecord) -> Callable[[], None]:
    """A loop of the law's calls of a recorded mission."""
    ctrl = off.build_controller(sc)
    xs = np.column_stack([rec.u_m_s, rec.v_m_s, rec.r_rad_s, rec.psi_rad, rec.x_m,
                          rec.y_m]).tolist()
    refs = [out.reference for out, _, _ in tape['step']]
    args = [(*x, r.heading_rad, r.x_m, r.y_m, r.heading_rate_rad_s, r.x_rate_m_s, r.y_rate_m_s,
             r.heading_accel_rad_s2, r.x_accel_m_s2, r.y_accel_m_s2)
            for x, r in zip(xs, refs, strict=True)]
    if hasattr(ctrl, 'compute_floats'):
        law = ctrl.compute_floats

        def run() -> None:
            for a in args:
                law(*a)
        return run

    def run_compute() -> None:  # (a tree before compute_floats)
        for a in args:
            ctrl.compute(a[:6], a[6:9], a[9:12], a[12:])
    return run_compute


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--runs', type=int, default=40)
    ap.add_argument('--repeat', type=int, default=7)
    args = ap.parse_args()
    c = load_campaign(ROOT / 'campaigns' / 'thesis_montecarlo.yaml')
    cases = [k for k in c.cases if k.family == 'm10_50ft_clear25'
             and k.variant in ('cottle1993', 'improved')][:args.runs]
    scs = [k.build() for k in cases]
    off.run_offline(scs[0])  # compiled kernels loaded
    whole = fastest(lambda: [off.run_offline(sc) for sc in scs], 1)
    tapes = [record(sc) for sc in scs]
    for sc, (tape, rec) in zip(scs, tapes, strict=True):  # the replay flies the same mission
        again = replay(sc, tape)
        assert np.array_equal(again.x_m, rec.x_m)
        assert np.array_equal(again.rpm, rec.rpm)
    n = sum(len(rec.t_s) for _, rec in tapes)
    runs = list(zip(scs, tapes, strict=True))
    own = fastest(lambda: [replay(sc, t) for sc, (t, _) in runs], args.repeat)
    laws = [law_loop(sc, t, rec) for sc, (t, rec) in runs]
    law = fastest(lambda: [run() for run in laws], args.repeat)
    plants = [(sc, list(zip(rec.rpm.tolist(), rec.bow_rudder_rad.tolist(),
                            rec.stern_rudder_rad.tolist(), strict=True))[:-1])
              for sc, (_, rec) in runs]

    def fly_plants() -> None:  # (the plant's construction included: once per run)
        for sc, cmds in plants:
            plant = off.build_plant(sc)
            if hasattr(plant, 'advance'):
                for cmd in cmds:
                    plant.advance(*cmd, sc.dt_s)
            else:
                for cmd in cmds:
                    plant.step(ActuatorCommand(*cmd), sc.dt_s)
    plant = fastest(fly_plants, args.repeat)
    us = 1e6 / n
    print(f'{len(scs)} whole runs: {whole:.2f} CPU-s ({whole / len(scs):.3f} per run, '
          f'{whole * us:.1f} us per step)')
    print(f'engine own part (law, plant, loop, record; sonar, localizer and path generator '
          f'replayed), {len(scs)} runs, {n} steps, fastest of {args.repeat}: '
          f'{own * us:.1f} us per step; law alone {law * us:.1f} us, plant alone '
          f'{plant * us:.1f} us; load average '
          + ' '.join(f'{x:.2f}' for x in os.getloadavg()))


if __name__ == '__main__':
    main()
