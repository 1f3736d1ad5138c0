"""Issue 12 item 3: two vehicles in one ROS domain under namespaces, without cross-talk.

Two ``auv-mission --namespace`` runs (different scenarios: a waypoint track past a mine, and a
prescribed-curvature profile) fly at the same time in the same ROS_DOMAIN_ID. Topics are
relative, so each graph lives under its namespace; each lockstep graph has its own clock
(``/auvN/clock``). Each mission's trajectory equals its offline run bit for bit, each bag holds
only its own namespace (and the global /diagnostics), and no node log holds a traceback
(clean shutdown on the runner's SIGINT).
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from auv_bringup.bags.bag_io import open_bag, read_mission
from auv_bringup.engine.offline import mission_rows, run_offline
from auv_bringup.scenario.loader import scenario_from_dict
from test.support.paths import REPO

SCENARIOS = {'/auv1': 'V-2_single_mine.yaml', '/auv2': 'III-1_straight_offset.yaml'}
DURATION_S = 8.0


def test_two_namespaced_lockstep_missions_share_a_domain(tmp_path: Path, ros_env) -> None:  # type: ignore[no-untyped-def]
    runs = {}
    for ns, name in SCENARIOS.items():
        data = dict(yaml.safe_load((REPO / 'scenarios' / name).read_text()),
                    duration_s=DURATION_S)
        path = tmp_path / f'{ns[1:]}.yaml'
        path.write_text(yaml.safe_dump(data))
        out = tmp_path / ns[1:]
        proc = subprocess.Popen(
            [str(Path(sys.prefix) / 'bin' / 'auv-mission'), str(path), '--out', str(out),
             '--no-figures', '--namespace', ns], env=ros_env, text=True,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
        runs[ns] = (data, out, proc)
    outputs = {}
    for ns, (_, _, proc) in runs.items():
        try:
            outputs[ns] = proc.communicate(timeout=180)[0]
        finally:
            proc.kill()
        assert proc.returncode == 0, f'{ns}: exit {proc.returncode}\n{outputs[ns][-3000:]}'
    for ns, (data, out, _) in runs.items():
        sc = scenario_from_dict(data)
        graph = mission_rows(read_mission(out / 'bag', namespace=ns), sc)
        offline = run_offline(sc)
        assert graph.n_steps == offline.n_steps == round(DURATION_S / sc.dt_s) + 1
        for field in ('x_m', 'y_m', 'u_m_s', 'r_rad_s', 'rpm', 'bow_rudder_rad',
                      'stern_rudder_rad', 'ref_x_m', 'ref_y_m'):
            np.testing.assert_array_equal(getattr(graph, field), getattr(offline, field),
                                          err_msg=f'{ns} {field}')
        with open_bag(out / 'bag') as (reader, _):
            topics = {c.topic for c in reader.connections}
        assert f'{ns}/clock' in topics
        assert f'{ns}/auv/odometry' in topics
        # /diagnostics, /tf and /tf_static are global by ROS convention (TF frames, not topic
        # names, tell vehicles apart: see docs/CONTRACT.md)
        assert all(t.startswith(ns + '/') or t in ('/diagnostics', '/tf', '/tf_static')
                   for t in topics), ' '.join(sorted(topics))
        for log in (out / 'logs').glob('*.log'):
            assert 'Traceback' not in log.read_text(errors='replace'), log
