"""Success table of the avoidance modes on issue-9 random fields (offline engine, one process).

Setting (issue 9): track (-50, -50) -> (50, 50) ft, 45 deg, 2 ft/s, Appendix B limits,
R_avoid 20 ft, sonar 50 ft, 150 s; families 10 mines in +-50 ft, 10 in +-100 ft, 20 in
+-100 ft, raw or redrawn within 25 ft of start or goal. Success = metrics outcome 'success'
(vehicle never inside R_avoid, within 10 ft of the goal). Feasibility: the full-knowledge
check (auv_guidance.feasibility). A stand-in until ``auv-campaign`` (p10) is merged.

    .venv/bin/python bench/planner_success.py --fields 12 [--first-seed 0] [--redraw]
"""
from __future__ import annotations

import argparse
import math
import os
import time
from collections import Counter

from auv_bringup.analysis.metrics import compute_metrics
from auv_bringup.engine.offline import run_offline
from auv_guidance.feasibility import check_feasibility
from auv_guidance.kinematics import PathState

from bench_planner import FT, random_field


def main() -> None:
    """Run the table (module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--fields', type=int, default=12)
    ap.add_argument('--first-seed', type=int, default=0)
    ap.add_argument('--modes', default='planned,improved,cottle1993')
    ap.add_argument('--redraw', action='store_true', help='mines redrawn within 25 ft')
    args = ap.parse_args()
    modes = args.modes.split(',')
    seeds = range(args.first_seed, args.first_seed + args.fields)
    print(f'load average before: {os.getloadavg()}')
    start = PathState(-50 * FT, -50 * FT, math.pi / 4)
    for n, box in ((10, 50.0), (10, 100.0), (20, 100.0)):
        t0 = time.perf_counter()
        feas = Counter()
        ok: Counter[str] = Counter()
        outcomes = {m: Counter() for m in modes}
        viol_clear: Counter[str] = Counter()
        for seed in seeds:
            base = random_field(n, box, seed, redraw=args.redraw)
            fr = check_feasibility(base.minefield.positions_m, start=start,
                                   goal_xy_m=(50 * FT, 50 * FT), goal_radius_m=10 * FT,
                                   avoid_range_m=20 * FT, kappa_max_per_m=0.05 / FT)
            feas[fr.verdict] += 1
            for m in modes:
                met = compute_metrics(run_offline(random_field(n, box, seed, mode=m,
                                                               redraw=args.redraw)))
                outcomes[m][met['outcome']] += 1
                ok[m] += fr.verdict == 'feasible' and met['outcome'] == 'success'
                viol_clear[m] += met['outcome'] == 'violation'
        tag = 'redrawn' if args.redraw else 'raw'
        print(f'{n} mines +-{box:.0f} ft ({tag}), seeds {seeds.start}..{seeds.stop - 1}: '
              f'feasibility {dict(feas)} ({time.perf_counter() - t0:.0f} s)')
        for m in modes:
            print(f'    {m:10s} success on feasible {ok[m]}/{feas["feasible"]}, violations with '
                  f'the start clear {viol_clear[m]}, outcomes {dict(outcomes[m])}')
    print(f'load average after: {os.getloadavg()}')


if __name__ == '__main__':
    main()
