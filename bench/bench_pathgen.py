"""CPU of the path generator's own per-step work in the 40 reflexive bench runs (prints figures).

Run: .venv/bin/python bench/bench_pathgen.py [--runs 40] [--repeats 3]
The runs are the bench campaign's (campaigns/thesis_montecarlo.yaml, family m10_50ft_clear25,
``cottle1993`` and ``improved``, the first ``--runs``), each ``run_offline``. Printed, per
repeat (``time.process_time`` around the calls; the wrappers add about 1 us to each):

- in the engine: the CPU of ``PathGenerator.step`` and of its ``_all_stop`` (the ALL_STOP
  hold), and the rest per step (the generator's own work: the mines, ranges, waypoints,
  steering, avoidance, the step along the path, the reference and the output);
- alone: the same generators stepped again on the estimates each step was given (recorded in
  the engine runs), the same split, and whether every output equals the engine's (repr).
The load average is printed beside the figures: other work on the machine slows them down.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import time
from collections.abc import Callable
from typing import Any

from auv_bringup.campaign.spec import load_campaign
from auv_bringup.engine.offline import run_offline
from auv_guidance.path_generator import PathGenerator

CAMPAIGN = os.path.join(os.path.dirname(__file__), '..', 'campaigns', 'thesis_montecarlo.yaml')


def load() -> str:
    return 'load average ' + ' '.join(f'{x:.2f}' for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--runs', type=int, default=40)
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args()
    cases = [k for k in load_campaign(CAMPAIGN).cases if k.family == 'm10_50ft_clear25'
             and k.variant in ('cottle1993', 'improved')][:args.runs]
    scenarios = [k.build() for k in cases]
    run_offline(scenarios[0])  # warm-up: the compiled kernels loaded from their cache
    acc = {'step': 0.0, 'hold': 0.0}
    recorded: list[list[tuple[Any, str]]] = []
    step, hold = PathGenerator.step, PathGenerator._all_stop

    def timed(name: str, fn: Callable[..., Any], record: bool) -> Callable[..., Any]:
        def call(self: PathGenerator, *a: Any, **kw: Any) -> Any:
            t = time.process_time()
            out = fn(self, *a, **kw)
            acc[name] += time.process_time() - t
            if record:
                recorded[-1].append((a[0] if a else None, repr(out)))
            return out
        return call

    try:
        PathGenerator._all_stop = timed('hold', hold, False)  # type: ignore[method-assign]
        for rep in range(args.repeats):
            PathGenerator.step = timed('step', step, rep == 0)  # type: ignore[method-assign]
            acc.update(step=0.0, hold=0.0)
            n = 0
            for sc in scenarios:
                recorded.append([])
                n += len(run_offline(sc).t_s)
            PathGenerator.step = step  # type: ignore[method-assign]
            print(f'in the engine: {len(scenarios)} runs, {n} steps: PathGenerator.step '
                  f'{acc["step"]:.3f} CPU-s, of which ALL_STOP hold {acc["hold"]:.3f}; own '
                  f'{(acc["step"] - acc["hold"]) / n * 1e6:.1f} us per step; {load()}')
        runs = recorded[:len(scenarios)]
        for _ in range(args.repeats):
            acc.update(step=0.0, hold=0.0)
            same = n = 0
            for sc, steps in zip(scenarios, runs, strict=True):
                assert sc.track is not None
                gen = PathGenerator(dataclasses.replace(sc.track), sc.path_params,
                                    start=sc.start)
                t = time.process_time()
                outs = [gen.step(m) for m, _ in steps]
                acc['step'] += time.process_time() - t
                same += sum(repr(o) == r for o, (_, r) in zip(outs, steps, strict=True))
                n += len(steps)
            print(f'alone: {n} steps: {acc["step"]:.3f} CPU-s, of which ALL_STOP hold '
                  f'{acc["hold"]:.3f}; own {(acc["step"] - acc["hold"]) / n * 1e6:.1f} us per '
                  f'step; outputs equal to those in the engine: {same} of {n}; {load()}')
    finally:
        PathGenerator.step, PathGenerator._all_stop = step, hold  # type: ignore[method-assign]


if __name__ == '__main__':
    main()
