"""Benchmark of the offline engine and of auv-campaign throughput (prints figures; no asserts).

Run: make bench (or .venv/bin/python bench/bench_campaign.py [--runs N] [--workers N]
[--breakdown]).
Missions are cases of campaigns/thesis_montecarlo.yaml (150 s, ten mines in +-50 ft, kept
25 ft clear of start and goal). The load average is printed beside every figure: other work
on the machine slows every figure down.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import multiprocessing
import os
import resource
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from auv_bringup.campaign.cli import run_campaign
from auv_bringup.campaign.spec import Campaign, load_campaign
from auv_bringup.analysis.metrics import compute_metrics
from auv_bringup.engine.offline import run_offline
from auv_bringup.scenario.loader import Scenario
from auv_common.jit import JIT_AVAILABLE

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / 'campaigns' / 'thesis_montecarlo.yaml'
FAMILY = 'm10_50ft_clear25'


def load() -> str:
    return 'load average ' + ' '.join(f'{x:.2f}' for x in os.getloadavg())


def subset(c: Campaign, n: int, variants: tuple[str, ...]) -> Campaign:
    cases = tuple(k for k in c.cases if k.family == FAMILY and k.variant in variants)[:n]
    return Campaign(c.name, c.description, cases, c.success, c.families, variants)


def breakdown(sc: Scenario, repeats: int = 5) -> None:
    """CPU per control step of each core call of ``run_offline`` (``time.process_time`` around
    the calls; the wrappers add about a microsecond to each), the median of ``repeats`` runs."""
    from auv_autopilot.sliding_mode import SlidingModeController
    from auv_dynamics.plant import Plant
    from auv_guidance.path_generator import PathGenerator
    from auv_sonar_sim.localization import MineLocalizer
    from auv_sonar_sim.sonar import Sonar
    acc: dict[str, float] = {}
    targets = {'sonar': (Sonar, 'scan'), 'localizer': (MineLocalizer, 'update'),
               'path generator': (PathGenerator, 'step'),
               'autopilot': (SlidingModeController, 'compute_floats'),
               'plant': (Plant, 'advance')}
    originals = {name: getattr(cls, attr) for name, (cls, attr) in targets.items()}

    def timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            t = time.process_time()
            out = fn(*args, **kwargs)
            acc[name] += time.process_time() - t
            return out
        return call

    per_step: dict[str, list[float]] = {}
    try:
        for name, (cls, attr) in targets.items():
            setattr(cls, attr, timed(name, originals[name]))
        for _ in range(repeats):
            acc.clear()
            acc.update(dict.fromkeys(targets, 0.0))
            c0 = time.process_time()
            rec = run_offline(sc)
            total = time.process_time() - c0
            c1 = time.process_time()
            compute_metrics(rec)
            metrics = time.process_time() - c1
            n = len(rec.t_s)
            rows = {**acc, 'loop and record': total - sum(acc.values()), 'all': total}
            for name, value in rows.items():
                per_step.setdefault(name, []).append(value / n * 1e6)
            per_step.setdefault('compute_metrics (ms per run)', []).append(metrics * 1e3)
    finally:
        for name, (cls, attr) in targets.items():
            setattr(cls, attr, originals[name])
    print(f'CPU per control step of {sc.name} (median of {repeats}); {load()}')
    for name, values in per_step.items():
        unit = '' if name.startswith('compute_metrics') else ' us'
        print(f'  {name:30s} {statistics.median(values):7.1f}{unit}')


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--runs', type=int, default=200,
                    help='runs of each throughput figure (enough that start-up is a small part)')
    ap.add_argument('--workers', type=int, default=None, help='default: all cores')
    ap.add_argument('--breakdown', action='store_true',
                    help='also the CPU per step of each core call of the one mission')
    ap.add_argument('--mission-only', action='store_true',
                    help='only the one-mission figure (make bench runs it with AUV_NO_JIT=1 '
                         'too, to compare with the interpreted cores under the same load)')
    args = ap.parse_args()
    c = load_campaign(CAMPAIGN)
    print(f'offline engine (numba kernels {"on" if JIT_AVAILABLE else "off"}), {os.cpu_count()} '
          f'cores; {load()}')
    # One mission: the median of 7 runs of one 150 s case that flies its full duration.
    cases = [k for k in c.cases if k.family == FAMILY and k.variant == 'improved']
    sc = None
    for k in cases[:40]:
        sc = k.build()
        run_offline(sc)  # warm-up (compiled kernels loaded from their cache)
        if run_offline(sc).t_s[-1] >= sc.duration_s - 1e-6:
            break
    assert sc is not None
    walls, cpus = [], []
    for _ in range(7):
        t0, c0 = time.perf_counter(), time.process_time()
        rec = run_offline(sc)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    sim = float(rec.t_s[-1])
    w, cp = statistics.median(walls), statistics.median(cpus)
    n_steps = len(rec.t_s)
    print(f'one {sim:.0f} s ten-mine mission ({sc.name}): median wall {w * 1e3:.0f} ms '
          f'({sim / w:.0f}x real time), CPU {cp * 1e3:.0f} ms ({sim / cp:.0f}x; '
          f'{cp / n_steps * 1e6:.0f} us per step; fastest of 7: {min(cpus) * 1e3:.0f} ms, '
          f'{sim / min(cpus):.0f}x); {load()}')
    if args.breakdown:
        breakdown(sc)
    if args.mission_only:
        return
    planned = next((k for k in c.cases if k.family == FAMILY and k.variant == 'planned'), None)
    if planned is not None:  # compile (or load) the planned mode's kernels before timing
        run_offline(planned.build())
    for variants, label in ((('cottle1993', 'improved'), 'reflexive modes'),
                            (('planned',), 'planned mode')):
        if not set(variants) <= set(c.variants):
            print(f'campaign throughput, {label}: not in the campaign file')
            continue
        sub = subset(c, args.runs, variants)
        with tempfile.TemporaryDirectory() as tmp:
            t0, c0 = time.perf_counter(), cpu_with_workers()
            run_campaign(sub, Path(tmp) / 'out', workers=args.workers, figures=False,
                         feasibility=False)
            wall, cpu = time.perf_counter() - t0, cpu_with_workers() - c0
        print(f'campaign throughput, {label}: {len(sub.cases)} runs of 150 s in {wall:.1f} s '
              f'= {len(sub.cases) / wall:.1f} runs/s (pool start-up included, feasibility '
              f'off); {cpu_line(len(sub.cases), cpu)}; {load()}')
        if label == 'reflexive modes':
            start = startup_cpu(sub.cases[0].scenario) * (args.workers or os.cpu_count() or 1)
            runs = len(sub.cases)
            print(f'  of which worker start-up (imports, compiled cache, first run of 1 s) '
                  f'{start:.1f} CPU-s; without it {cpu - start:.1f} CPU-s = '
                  f'{(cpu - start) / runs:.3f} CPU-s per run: '
                  f'{(os.cpu_count() or 1) * runs / (cpu - start):.1f} runs/s on free cores '
                  f'once the workers are up; {load()}')
    with tempfile.TemporaryDirectory() as tmp:
        sub = subset(c, 20, ('improved',))
        t0, c0 = time.perf_counter(), cpu_with_workers()
        run_campaign(sub, Path(tmp) / 'out', workers=args.workers, figures=False)
        wall, cpu = time.perf_counter() - t0, cpu_with_workers() - c0
    print(f'campaign with feasibility checks: {len(sub.cases)} runs + their fields in '
          f'{wall:.1f} s = {len(sub.cases) / wall:.1f} runs/s; {cpu_line(len(sub.cases), cpu)}'
          f'; {load()}')


def _warm(scenario: dict[str, Any]) -> None:
    """What a fresh campaign worker pays once: the imports and a first (1 s) run."""
    from auv_bringup.campaign.execute import run_case
    run_case({**scenario, 'duration_s': 1.0})


def startup_cpu(scenario: dict[str, Any]) -> float:
    """CPU seconds a spawned campaign worker takes to start and make its first short run."""
    c0 = cpu_with_workers()
    with cf.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context('spawn')) as ex:
        ex.submit(_warm, scenario).result()
    return cpu_with_workers() - c0


def cpu_with_workers() -> float:
    """CPU seconds of this process and of its finished children (the pool's workers)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), \
        resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def cpu_line(runs: int, cpu_s: float) -> str:
    """The CPU a campaign took (parent and workers, start-up included) and the rate that
    CPU allows on all cores when nothing else runs (other load slows the wall figure)."""
    cores = os.cpu_count() or 1
    return (f'{cpu_s:.1f} CPU-s: {runs / cpu_s:.1f} runs per CPU-s, {cores * runs / cpu_s:.1f} '
            f'runs/s on {cores} free cores')


if __name__ == '__main__':
    main()
