"""CPU of the sonar scan and the localizer update alone, replayed over recorded poses.

Run: .venv/bin/python bench/bench_sense.py [--runs 40] [--repeats 5]
The poses are those of the reflexive bench runs of bench_campaign.py (the first 40
``m10_50ft_clear25`` cases, ``cottle1993`` and ``improved``), flown once by ``run_offline``;
each repeat replays every run's poses through a new ``Sonar`` and ``MineLocalizer`` (the run's
scans, then the localizer's updates over them) and prints the CPU per call, best of the
repeats, with the load average. In a tight loop these calls run warmer than inside the engine
(``bench_campaign.py --breakdown`` measures them there). No asserts.
"""
from __future__ import annotations

import argparse
import os
import time

from auv_bringup.campaign.spec import load_campaign
from auv_bringup.engine.offline import run_offline
from auv_common.jit import enable_jit
from auv_sonar_sim.localization import MineLocalizer
from auv_sonar_sim.sonar import Sonar

from bench_campaign import CAMPAIGN, FAMILY, load


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument('--runs', type=int, default=40)
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args()
    enable_jit()
    c = load_campaign(CAMPAIGN)
    cases = [k for k in c.cases if k.family == FAMILY
             and k.variant in ('cottle1993', 'improved')][:args.runs]
    flown = []
    for k in cases:
        sc = k.build()
        rec = run_offline(sc)
        flown.append((sc, list(zip(rec.x_m.tolist(), rec.y_m.tolist(), rec.psi_rad.tolist(),
                                   strict=True))))
    n = sum(len(poses) for _, poses in flown)
    t_scan, t_update, detections = [], [], 0
    for _ in range(args.repeats):  # per run: its scans, then its updates over those scans
        ts = tu = 0.0
        detections = 0
        for sc, poses in flown:
            son, loc = Sonar(sc.minefield, sc.sonar), MineLocalizer(sc.localization)
            t0 = time.process_time()
            scans = [son.scan(x, y, psi) for x, y, psi in poses]
            t1 = time.process_time()
            for (x, y, psi), d in zip(poses, scans, strict=True):
                loc.update(d, x, y, psi)
            tu += time.process_time() - t1
            ts += t1 - t0
            detections += sum(len(d) for d in scans)
        t_scan.append(ts)
        t_update.append(tu)
    print(f'{len(flown)} runs, {n} steps, {detections / n:.2f} contacts per step; pid '
          f'{os.getpid()}')
    print(f'  Sonar.scan             {min(t_scan) / n * 1e6:6.2f} us per call (best of '
          f'{args.repeats}); {load()}')
    print(f'  MineLocalizer.update   {min(t_update) / n * 1e6:6.2f} us per call (best of '
          f'{args.repeats}); {load()}')


if __name__ == '__main__':
    main()
