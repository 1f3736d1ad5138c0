"""``auv-analyze BAG --out DIR``: DIR/metrics.json + DIR/figures/*.png from a mission bag.

Needs no ROS install (rosbags reads the bag with its own definitions). Exit codes: 0 done,
2 bag missing/unreadable/without a complete step, or bad arguments.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auv_bringup.bag_io import read_mission
from auv_bringup.errors import BringupError
from auv_bringup.metrics import compute_metrics, write_metrics
from auv_bringup.plots import write_figures
from auv_bringup.record_types import MissionRecord

__all__ = ['analyze', 'write_outputs', 'main']


def write_outputs(record: MissionRecord, out_dir: str | Path, *, units: str = 'm',
                  figures: bool = True, wall_time_s: float | None = None) -> dict[str, Any]:
    """``out_dir``/metrics.json (+ ``out_dir``/figures/*.png) of ``record``; returns the metrics.

    Used by auv-analyze on a bag and by the offline simulator on its own record.
    """
    out = Path(out_dir)
    metrics = compute_metrics(record, wall_time_s)
    write_metrics(out / 'metrics.json', metrics)
    if figures:
        write_figures(record, out / 'figures', units=units)  # type: ignore[arg-type]
    return metrics


def analyze(bag_path: str | Path, out_dir: str | Path, *, units: str = 'm',
            figures: bool = True, meta: dict[str, Any] | None = None,
            namespace: str = '') -> dict[str, Any]:
    """Read ``bag_path`` and write metrics.json (+ figures) into ``out_dir``."""
    record = read_mission(bag_path, meta=meta, namespace=namespace)
    return write_outputs(record, out_dir, units=units, figures=figures)


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``auv-analyze``; returns the exit code."""
    ap = argparse.ArgumentParser(prog='auv-analyze', description=__doc__.splitlines()[0])
    ap.add_argument('bag', type=Path, help='bag directory (or its .mcap/.db3 file)')
    ap.add_argument('--out', type=Path, required=True, help='output directory')
    ap.add_argument('--units', choices=('m', 'ft'), default='m', help='figure length units')
    ap.add_argument('--no-figures', action='store_true', help='metrics.json only')
    ap.add_argument('--meta-json', type=Path, help='JSON overriding the mission meta in the bag')
    ap.add_argument('--namespace', default='', help='topic prefix used when recording')
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        meta = json.loads(args.meta_json.read_text()) if args.meta_json else None
        metrics = analyze(args.bag, args.out, units=args.units, figures=not args.no_figures,
                          meta=meta, namespace=args.namespace)
    except (BringupError, OSError, ValueError) as err:
        print(f'auv-analyze: error: {err}', file=sys.stderr)
        return 2
    shown = ('sim_time_s', 'position_error_max_m', 'cross_track_error_max_m',
             'min_mine_range_path_m', 'avoid_range_violated', 'goal_reached', 'mines_detected')
    print('auv-analyze: ' + ' '.join(f'{k}={metrics[k]}' for k in shown))
    print(f'auv-analyze: wrote {args.out} in {time.perf_counter() - t0:.2f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
