"""Benchmark of the bridge link under a UDP flood (prints figures; no asserts on time).

A lockstep V-2 mission (160 s simulated) over ``--plant bridge`` while
``test/support/udp_flood.py`` sends garbage to both UDP ports from ``--sources`` loopback sockets
for ``--seconds`` (5 s), as fast as one process can. Printed, with the load average: the flood
rate, the mission's wall time and status, the largest gap between two odometry messages in the bag
(recorder receive times), the link's lost datagrams (``rx_missing``) and how the flood was counted
(read and discarded, dropped by the kernel) at the bridge and at the emulator.

Run (ROS environment as in the Makefile; loopback only)::

    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST AMENT_PREFIX_PATH=.venv PATH=.venv/bin:$PATH \\
        .venv/bin/python bench/bench_flood.py [--seconds 5] [--sources 4]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the test package (test.auv_bridge.test_bridge_flood)


def main() -> int:
    """Run the flooded mission once and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=5.0)
    ap.add_argument('--sources', type=int, default=4)
    args = ap.parse_args()
    import numpy as np
    import test.auv_bridge.test_bridge_flood as flood
    from rosbags.highlevel import AnyReader

    from auv_common.topics import ROOT_TOPICS

    from auv_bringup.errors import MissionError
    from auv_bringup.mission.runner import run_mission
    from auv_bringup.scenario.loader import scenario_from_dict
    flood.FLOOD_S, flood.SOURCES = args.seconds, args.sources
    sc = scenario_from_dict(dict(flood.V2, duration_s=160.0))
    out = Path(tempfile.mkdtemp(prefix='bench_flood_')) / 'out'
    report: dict[str, object] = {}
    thread = threading.Thread(target=flood._flood, args=(out / 'logs', report), daemon=True)
    thread.start()
    t0 = time.monotonic()
    try:
        status = run_mission(sc, out, plant='bridge', figures=False, quiet=True) \
            .metrics['run_status']
    except MissionError as err:
        status = f'error: {err}'[:200]
    wall = time.monotonic() - t0
    thread.join(timeout=60)
    with AnyReader([out / 'bag']) as reader:
        conns = [c for c in reader.connections if c.topic == ROOT_TOPICS['odometry']]
        times = np.array([t for _, t, _ in reader.messages(connections=conns)]) * 1e-9
    bridge = flood._bridge_counters(out / 'bag')
    emu = json.loads((out / 'logs' / 'vehicle_emulator.log').read_text().strip()
                     .splitlines()[-1])
    print(f'load average {os.getloadavg()}')
    print(f'flood: {report}')
    print(f'mission: {status}, {wall:.1f} s wall including start-up, {len(times)} odometry, '
          f'largest odometry gap {np.diff(times).max():.3f} s')
    keys = ('rx_missing', 'rx_wrong_source', 'link_foreign', 'link_foreign_kernel_drops',
            'link_peer_kernel_drops', 'link_rate_limited', 'link_foreign_sources')
    print('bridge:', {k: bridge.get(k) for k in keys})
    print('emulator:', {'missing': emu['receiver']['missing'],
                        'wrong_source': emu['receiver']['wrong_source'], **emu.get('link', {})})
    print(f'output: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
