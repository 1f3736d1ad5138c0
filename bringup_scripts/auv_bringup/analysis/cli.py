"""``auv-analyze BAG --out DIR``: DIR/metrics.json + DIR/figures/*.png from a mission bag.

Needs no ROS install (rosbags reads the bag with its own definitions). Any bag with
``nav_msgs/Odometry`` in a NED frame can be analysed: topics are remapped with ``--topic
KEY=NAME``; without reference and command (a trajectory-only bag) the metrics that need them
are null. Invalid rows (NaN) are skipped and counted (``invalid_rows``). Exit codes: 0 done,
2 bag missing/unreadable/without odometry or a complete step, a refused frame, bad arguments.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auv_bringup.bags.bag_io import DEFAULT_TOPICS, NED_FRAMES, read_mission
from auv_bringup.errors import BringupError
from auv_bringup.analysis.metrics import compute_metrics, write_metrics
from auv_bringup.analysis.plots import write_figures
from auv_bringup.analysis.mission_record import MissionRecord
from auv_bringup.analysis.figure_args import add_figure_arguments

__all__ = ['analyze', 'write_outputs', 'main']


def write_outputs(record: MissionRecord, out_dir: str | Path, *, units: str = 'm',
                  figures: bool = True, wall_time_s: float | None = None,
                  fmt: str = 'png') -> dict[str, Any]:
    """``out_dir``/metrics.json (+ ``out_dir``/figures/*.png) of ``record``; returns the metrics.

    Used by auv-analyze on a bag and by the offline simulator on its own record.
    """
    out = Path(out_dir)
    metrics = compute_metrics(record, wall_time_s)
    write_metrics(out / 'metrics.json', metrics)
    if figures:
        write_figures(record, out / 'figures', units=units, fmt=fmt)  # type: ignore[arg-type]
    return metrics


def analyze(bag_path: str | Path, out_dir: str | Path, *, units: str = 'm',
            figures: bool = True, meta: dict[str, Any] | None = None,
            namespace: str = '', topics: dict[str, str] | None = None,
            frames: tuple[str, ...] = NED_FRAMES, join: str = 'auto',
            fmt: str = 'png') -> dict[str, Any]:
    """Read ``bag_path`` and write metrics.json (+ figures) into ``out_dir``."""
    record = read_mission(bag_path, meta=meta, namespace=namespace, topics=topics,
                          frames=frames, join=join)  # type: ignore[arg-type]
    return write_outputs(record, out_dir, units=units, figures=figures, fmt=fmt)


_EXAMPLES = """examples:
  auv-analyze out/V-5/bag --out out/V-5/again --units ft --format svg
  auv-analyze their_bag --out out/theirs --topic odometry=/vehicle/odom --frame odom_ned
  auv-analyze bag --out out/x --namespace /auv2 --no-figures
"""


def _remap(spec: str) -> tuple[str, str]:
    key, sep, name = spec.partition('=')
    if not sep or key not in DEFAULT_TOPICS or not name.startswith('/'):
        raise argparse.ArgumentTypeError(
            f'--topic wants KEY=/topic/name with KEY in {list(DEFAULT_TOPICS)}, got {spec!r}')
    return key, name


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``auv-analyze``; returns the exit code."""
    ap = argparse.ArgumentParser(prog='auv-analyze', description=__doc__.splitlines()[0],
                                 epilog=_EXAMPLES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('bag', type=Path, help='bag directory (or its .mcap/.db3 file)')
    ap.add_argument('--out', type=Path, required=True,
                    help='output directory (metrics.json, figures/)')
    add_figure_arguments(ap)
    ap.add_argument('--no-figures', action='store_true', help='metrics.json only')
    ap.add_argument('--meta-json', type=Path, metavar='FILE',
                    help='JSON overriding the mission meta in the bag (e.g. '
                         '{"avoid_range_m": 6.096})')
    ap.add_argument('--namespace', default='', metavar='NS',
                    help='topic prefix used when recording (default none)')
    ap.add_argument('--topic', type=_remap, action='append', default=[], metavar='KEY=NAME',
                    help='read contract topic KEY from NAME (repeatable), e.g. '
                         'odometry=/my/odom; keys: ' + ', '.join(DEFAULT_TOPICS))
    ap.add_argument('--frame', action='append', default=[], metavar='NAME',
                    help="also read odometry in frame NAME as NED (x north, y east); default "
                         "only 'map_ned' is accepted (repeatable)")
    ap.add_argument('--join', choices=('auto', 'stamp', 'latest'), default='auto',
                    help='row join: stamp (lockstep), latest (real time), auto (default: '
                         'stamp when it pairs at least half the odometry, else latest)')
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        meta = json.loads(args.meta_json.read_text()) if args.meta_json else None
        metrics = analyze(args.bag, args.out, units=args.units, figures=not args.no_figures,
                          meta=meta, namespace=args.namespace, topics=dict(args.topic),
                          frames=(*NED_FRAMES, *args.frame), join=args.join, fmt=args.format)
    except (BringupError, OSError, ValueError) as err:
        print(f'auv-analyze: error: {err}', file=sys.stderr)
        return 2
    shown = ('sim_time_s', 'position_error_max_m', 'cross_track_error_max_m',
             'min_mine_range_path_m', 'avoid_range_violated', 'goal_reached', 'mines_detected',
             'invalid_rows')
    print('auv-analyze: ' + ' '.join(f'{k}={metrics[k]}' for k in shown))
    print(f'auv-analyze: wrote {args.out} in {time.perf_counter() - t0:.2f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
