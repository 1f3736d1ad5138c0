"""CPU of the ALL_STOP hold and of the planned mode's route machinery in the bench campaign runs
(prints figures; no asserts).

Run: .venv/bin/python bench/bench_hold.py [--variants cottle1993,improved | planned] [--runs 40]
The runs are the first cases of the family ``m10_50ft_clear25`` of
campaigns/thesis_montecarlo.yaml of those variants, flown in this process by ``run_offline``
(compiled kernels). Each call below is wrapped with ``time.process_time`` (the wrappers add
about a microsecond to each call; the outer calls include the inner ones). The load average is
printed: other work on the machine slows every figure down.
"""
from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import auv_guidance.all_stop as all_stop
import auv_guidance.path_generator as path_generator
import auv_guidance.planned_step as planned_step
import auv_guidance.planner as planner
from auv_bringup.campaign.spec import load_campaign
from auv_bringup.engine.offline import run_offline

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / 'campaigns' / 'thesis_montecarlo.yaml'
FAMILY = 'm10_50ft_clear25'

# (owner, attribute, label): what is timed
TIMED = (
    (path_generator.PathGenerator, '_all_stop', 'PathGenerator._all_stop (the hold step)'),
    (all_stop.AllStopHold, 'step', 'AllStopHold.step'),
    (all_stop.AllStopHold, 'plan', 'AllStopHold.plan'),
    (planned_step.PlannerCore, 'step', 'PlannerCore.step (planned mode)'),
    (planned_step.PlannerCore, 'follow', 'PlannerCore.follow'),
    (planned_step.PlannerCore, 'changed_near_route', 'PlannerCore.changed_near_route'),
    (planned_step.PlannerCore, 'best_effort', 'PlannerCore.best_effort'),
    (planned_step.PlannerCore, '_replan', 'PlannerCore._replan'),
    (planned_step, 'plan_route', 'plan_route'),
    (planner, 'search_route', 'search_route (plan_route, plan_loiter)'),
    (planned_step, 'rollout', 'rollout (planned_step)'),
    (planner, 'rollout', 'rollout (plan_route)'),
)


def load() -> str:
    return 'load average ' + ' '.join(f'{x:.2f}' for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--variants', default='cottle1993,improved')
    ap.add_argument('--runs', type=int, default=40)
    args = ap.parse_args()
    variants = tuple(args.variants.split(','))
    c = load_campaign(CAMPAIGN)
    cases = [k for k in c.cases if k.family == FAMILY and k.variant in variants][:args.runs]
    scenarios = [k.build() for k in cases]
    run_offline(scenarios[0])  # warm-up: compiled kernels loaded from their cache
    acc: dict[str, list[float]] = {}

    def timed(fn: Callable[..., Any], label: str) -> Callable[..., Any]:
        def call(*a: Any, **kw: Any) -> Any:
            t = time.process_time()
            out = fn(*a, **kw)
            v = acc.setdefault(label, [0.0, 0])
            v[0] += time.process_time() - t
            v[1] += 1
            return out
        return call

    originals = [(owner, attr, getattr(owner, attr)) for owner, attr, _ in TIMED]
    try:
        for (owner, attr, label), (_, _, fn) in zip(TIMED, originals, strict=True):
            setattr(owner, attr, timed(fn, label))
        c0 = time.process_time()
        steps = sum(len(run_offline(sc).t_s) for sc in scenarios)
        cpu = time.process_time() - c0
    finally:
        for owner, attr, fn in originals:
            setattr(owner, attr, fn)
    print(f'{len(scenarios)} runs of {",".join(variants)} ({FAMILY}): {cpu:.2f} CPU-s, '
          f'{cpu / len(scenarios):.3f} CPU-s per run, {steps} steps, '
          f'{cpu / steps * 1e6:.0f} us per step; {load()}')
    for _, _, label in TIMED:
        if label in acc:
            t, n = acc[label]
            print(f'  {label:42s} {t:7.3f} CPU-s {n:7d} calls {t / n * 1e6:9.1f} us/call '
                  f'{t / steps * 1e6:7.2f} us per step of all')


if __name__ == '__main__':
    main()
