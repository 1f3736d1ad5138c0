"""``auv-sim SCENARIO --out DIR``: the scenario through the same core objects, without ROS.

Writes ``metrics.json`` and the figures (no bag: there are no messages). The trajectory
equals the one ``auv-mission`` flies through the node graph (a test checks it).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from auv_bringup.errors import BringupError
from auv_bringup.engine.offline import run_offline
from auv_bringup.analysis.figure_args import add_figure_arguments
from auv_bringup.scenario.overrides import add_override_arguments, load_scenario_with

__all__ = ['main']


def main(argv: list[str] | None = None) -> int:
    """Command line entry point."""
    ap = argparse.ArgumentParser(
        prog='auv-sim', description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog='example:\n  auv-sim '
        'scenarios/III-2_sinusoid_shallow.yaml --out out/III-2 --units ft --format pdf')
    ap.add_argument('scenario', type=Path, help='scenario YAML file (see README)')
    ap.add_argument('--out', type=Path, required=True,
                    help='output directory (metrics.json, figures/)')
    ap.add_argument('--no-figures', action='store_true', help='metrics.json only')
    add_figure_arguments(ap)
    add_override_arguments(ap)
    args = ap.parse_args(argv)
    try:
        sc = load_scenario_with(args.scenario, args.set, args.seed)
        t0 = time.perf_counter()
        last = [t0]

        def progress(k: int, n: int) -> None:
            now = time.perf_counter()
            if now - last[0] > 2.0:
                last[0] = now
                print(f'  t = {k * sc.dt_s:7.1f} / {sc.duration_s:.1f} s sim, real-time factor '
                      f'{k * sc.dt_s / (now - t0):7.0f}x', flush=True)
        record = run_offline(sc, progress=progress)
        wall = time.perf_counter() - t0
        from auv_bringup.analysis.metrics import compute_metrics, write_metrics
        args.out.mkdir(parents=True, exist_ok=True)
        metrics = compute_metrics(record, wall_time_s=wall)
        write_metrics(args.out / 'metrics.json', metrics)
        figures = []
        if not args.no_figures:
            from auv_bringup.analysis.plots import write_figures
            figures = write_figures(record, args.out / 'figures', units=args.units,
                                    fmt=args.format)
    except BringupError as err:
        print(f'auv-sim: error: {err}', file=sys.stderr)
        return 1
    print(f'metrics: {args.out / "metrics.json"}')
    for f in figures:
        print(f'figure:  {f}')
    print(json.dumps({k: metrics.get(k) for k in ('position_error_max_m',
                                                  'min_mine_range_path_m', 'goal_reached',
                                                  'real_time_factor')}))
    return 0
