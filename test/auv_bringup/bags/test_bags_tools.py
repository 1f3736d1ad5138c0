"""auv-play and auv-analyze on bags written with rosbags (play through real DDS)."""
from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from auv_msgs.msg import ActuatorCommand, GuidanceReference, MineEstimate, MineEstimates
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import StoragePlugin, Writer

from auv_bringup.analysis.cli import main as analyze_main
from auv_bringup.bags.bag_io import DEFAULT_TOPICS, read_mission
from auv_bringup.bags.bag_io import auv_typestore
from auv_bringup.analysis.metrics import METRIC_KEYS
from test.support.ros_env import UDP_ENV, ros_environment

NS = ''  # per-test topic namespace (autouse fixture; see test_bags_record for why)
T: dict[str, str] = {}
_COUNTER = itertools.count()
DDS_ENV = UDP_ENV
ENV = {**ros_environment(), **DDS_ENV}
DT_NS = 100_000_000
T0_NS = 1_700_000_000_000_000_000
OFFSET_M = 0.5
_INF = QosTime(9223372036, 854775807)


@pytest.fixture(autouse=True)
def namespace(monkeypatch):
    ns = f'/p{os.getpid()}_{next(_COUNTER)}'
    monkeypatch.setattr(sys.modules[__name__], 'NS', ns)
    monkeypatch.setattr(sys.modules[__name__], 'T', {k: ns + v for k, v in DEFAULT_TOPICS.items()})
    return ns


def _qos(durability: QosDurability) -> Qos:
    return Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, durability, _INF, _INF,
               QosLiveliness.AUTOMATIC, _INF, False)


def write_bag(path: Path, n_steps: int, *, storage: str = 'mcap',
              topics: tuple[str, ...] = ('odometry', 'reference', 'command', 'truth'),
              ref_delay_ns: int = 0, frame: str = 'map_ned',
              nan_steps: tuple[int, ...] = (),
              route_topic: str | None = None) -> dict[str, list[bytes]]:
    """Straight track north at 0.7 m/s, the vehicle 0.5 m east of it; returns payloads.

    ``ref_delay_ns`` stamps reference k at t_k + delay (a real-time path generator's timer);
    ``route_topic``: also one planned route (0, 0) -> (20, 0) there, stamped 0.
    """
    store = auv_typestore()
    types = {'odometry': 'nav_msgs/msg/Odometry', 'reference': 'auv_msgs/msg/GuidanceReference',
             'command': 'auv_msgs/msg/ActuatorCommand', 'truth': 'auv_msgs/msg/MineEstimates'}
    payloads: dict[str, list[bytes]] = {T[k]: [] for k in topics}
    with Writer(path, version=Writer.VERSION_LATEST,
                storage_plugin=StoragePlugin[storage.upper()]) as writer:
        conns = {k: writer.add_connection(T[k], types[k], typestore=store, offered_qos_profiles=[
            _qos(QosDurability.TRANSIENT_LOCAL if k == 'truth' else QosDurability.VOLATILE)])
            for k in topics}

        def put(key: str, msg: object, t_ns: int) -> None:
            if key in conns:
                data = serialize_message(msg)
                writer.write(conns[key], t_ns, data)
                payloads[T[key]].append(data)

        truth = MineEstimates(mines=[MineEstimate(id=0, x_m=10.0, y_m=3.0)])
        put('truth', truth, T0_NS)
        if route_topic is not None:
            route = PathMsg()
            route.header.frame_id = frame
            for x in (0.0, 20.0):
                pose = PoseStamped()
                pose.pose.position.x = x
                route.poses.append(pose)
            writer.write(writer.add_connection(route_topic, 'nav_msgs/msg/Path', typestore=store,
                                               offered_qos_profiles=[
                                                   _qos(QosDurability.TRANSIENT_LOCAL)]),
                         T0_NS, serialize_message(route))
        for k in range(n_steps):
            stamp = divmod(k * DT_NS, 1_000_000_000)
            odo = Odometry()
            odo.header.frame_id = frame
            odo.header.stamp.sec, odo.header.stamp.nanosec = stamp
            odo.pose.pose.position.x, odo.pose.pose.position.y = 0.07 * k, OFFSET_M
            if k in nan_steps:
                odo.pose.pose.position.x = math.nan
            odo.pose.pose.orientation.w = 1.0
            odo.twist.twist.linear.x = 0.7
            ref = GuidanceReference(x_m=0.07 * k, speed_m_s=0.7, arc_length_m=0.07 * k,
                                    nearest_mine_range_m=math.inf)
            ref.header.stamp.sec, ref.header.stamp.nanosec = divmod(k * DT_NS + ref_delay_ns,
                                                                    1_000_000_000)
            cmd = ActuatorCommand(propeller_rpm=480.0, bow_rudder_rad=0.01 * math.sin(k))
            cmd.header.stamp.sec, cmd.header.stamp.nanosec = stamp
            for i, (key, msg) in enumerate((('odometry', odo), ('reference', ref),
                                            ('command', cmd))):
                put(key, msg, T0_NS + k * 2_000_000 + i * 100_000)  # 500 steps/s wall
    return payloads


def test_play_republishes_the_same_payloads_in_order(tmp_path, monkeypatch):
    payloads = write_bag(tmp_path / 'bag', 15)
    for key, value in DDS_ENV.items():  # as the test_bags_record fixture (UDP: see there)
        monkeypatch.setenv(key, value)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = Node('listener', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    got: dict[str, list[bytes]] = {t: [] for t in payloads}
    subs = []
    for topic, cls in ((T['odometry'], Odometry), (T['reference'], GuidanceReference),
                       (T['command'], ActuatorCommand), (T['truth'], MineEstimates)):
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if topic == T['truth']
                         else DurabilityPolicy.VOLATILE)
        subs.append(node.create_subscription(cls, topic, got[topic].append, qos, raw=True))
    proc = subprocess.Popen([sys.executable, '-m', 'auv_bringup.bags.player',
                             str(tmp_path / 'bag'),
                             '--rate', '0.5', '--wait-stdin', '--wait-matched', '1',
                             '--start-delay', '0', '--linger', '0.5'], env=ENV,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        # Both ends matched before a message is sent: our readers (publisher count, seen
        # here) and the player's writers (--wait-matched); volatile data sent earlier is lost.
        deadline = time.monotonic() + 30.0
        while not all(sub.get_publisher_count() for sub in subs):
            assert time.monotonic() < deadline and proc.poll() is None, proc.stderr.read()
            executor.spin_once(timeout_sec=0.02)
        proc.stdin.write('go\n')
        proc.stdin.flush()
        want = {t: [b + bytes(-len(b) % 4) for b in v] for t, v in payloads.items()}
        while got != want and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        out, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
        executor.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
    assert proc.returncode == 0, err
    assert 'played 46 messages' in out
    # Per topic in bag order, byte for byte; DDS pads a payload crossing processes with zeros
    # to a multiple of 4 bytes (RTPS serialized payload), rosbags' serializer does not.
    assert got == want


def test_analyze_writes_metrics_and_figures(tmp_path):
    write_bag(tmp_path / 'bag', 200, storage='sqlite3')
    proc = subprocess.run([sys.executable, '-m', 'auv_bringup.analysis.cli', str(tmp_path / 'bag'),
                           '--out', str(tmp_path / 'out'), '--namespace', NS], check=False,
                          env=ENV, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((tmp_path / 'out' / 'metrics.json').read_text(),
                         parse_constant=lambda c: pytest.fail(f'{c} in metrics.json'))
    assert tuple(metrics) == METRIC_KEYS
    # vehicle 0.5 m abeam of a straight path: both errors are the offset (float64 sums)
    assert metrics['position_error_max_m'] == pytest.approx(OFFSET_M, abs=1e-12)
    assert metrics['cross_track_error_rms_m'] == pytest.approx(OFFSET_M, abs=1e-12)
    # the mine at (10, 3) is 3 m from the path and 2.5 m from the vehicle track
    assert metrics['min_mine_range_path_m'] == pytest.approx(3.0, abs=1e-12)
    assert metrics['min_mine_range_vehicle_m'] == pytest.approx(2.5, abs=1e-12)
    assert metrics['sim_time_s'] == pytest.approx(19.9, abs=1e-9)
    # wall time from the log stamps: first odometry to last command, 199 * 2 ms + 0.2 ms
    assert metrics['wall_time_s'] == pytest.approx(0.3982, abs=1e-9)
    assert metrics['mines_total'] == 1 and metrics['mines_detected'] == 0
    assert metrics['localization_error_max_m'] is None
    assert sorted(p.name for p in (tmp_path / 'out' / 'figures').glob('*.png')) == [
        'curvature.png', 'mine_range.png', 'orders.png', 'position.png', 'sigma.png',
        'summary.png']


@pytest.mark.parametrize(('case', 'message'), [
    ('missing', 'bag not found'),
    ('garbage', 'cannot read bag'),
    ('no_odometry', 'no valid odometry'),
    ('no_step', 'no complete step'),
])
def test_analyze_fails_clearly_on_bad_bags(tmp_path, capsys, case, message):
    bag = tmp_path / 'bag'
    if case == 'garbage':
        bag.mkdir()
        (bag / 'bag.mcap').write_bytes(b'not an mcap file at all')
    elif case == 'no_odometry':
        write_bag(bag, 5, topics=('reference', 'command', 'truth'))
    elif case == 'no_step':  # a reference but no command: not trajectory-only, no row
        write_bag(bag, 5, topics=('odometry', 'reference', 'truth'))
    code = analyze_main([str(bag), '--out', str(tmp_path / 'out'), '--no-figures',
                         '--namespace', NS])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / 'out' / 'metrics.json').exists()


def test_read_mission_joins_latest_for_real_time_runs(tmp_path):
    """join='latest': each odometry takes the newest reference/command at or before it."""
    from auv_bringup.bags.bag_io import read_mission
    from auv_bringup.errors import BagError
    write_bag(tmp_path / 'bag', 10, ref_delay_ns=50_000_000)
    with pytest.raises(BagError, match='no complete step'):
        read_mission(tmp_path / 'bag', namespace=NS, join='stamp')  # no stamp has all three
    record = read_mission(tmp_path / 'bag', namespace=NS, join='latest')
    auto = read_mission(tmp_path / 'bag', namespace=NS)  # the default finds the real-time join
    np.testing.assert_array_equal(auto.t_s, record.t_s)
    assert auto.mission_meta.extra['join'] == 'latest'
    k = np.arange(1, 10)  # odometry 0 precedes every reference: dropped
    np.testing.assert_array_equal(record.t_s, k * 0.1)
    np.testing.assert_array_equal(record.x_m, 0.07 * k)
    np.testing.assert_array_equal(record.ref_x_m, 0.07 * (k - 1))  # reference k-1 (t + 50 ms)
    assert record.mission_meta.extra['incomplete_steps'] == 1


def test_analysis_skips_and_counts_nan_rows(tmp_path):
    """A NaN odometry message is skipped and counted; the metrics are those of the rest."""
    write_bag(tmp_path / 'bag', 50, nan_steps=(7, 30))
    code = analyze_main([str(tmp_path / 'bag'), '--out', str(tmp_path / 'out'),
                         '--no-figures', '--namespace', NS])
    assert code == 0
    metrics = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert metrics['invalid_rows'] == 2
    assert metrics['position_error_max_m'] == pytest.approx(OFFSET_M, abs=1e-12)
    assert metrics['sim_time_s'] == pytest.approx(4.9, abs=1e-9)


def test_the_route_topic_is_remapped_as_the_others(tmp_path):
    """The planned route is a contract topic: read by default name, or remapped by key."""
    write_bag(tmp_path / 'default', 20, route_topic=T['route'])
    write_bag(tmp_path / 'theirs', 20, route_topic='/theirs/plan')
    want = [[0.0, [[0.0, 0.0], [20.0, 0.0]]]]
    assert read_mission(tmp_path / 'default', namespace=NS).meta.extra['planned_routes'] == want
    assert 'planned_routes' not in read_mission(tmp_path / 'theirs', namespace=NS).meta.extra
    theirs = read_mission(tmp_path / 'theirs', namespace=NS, topics={'route': '/theirs/plan'})
    assert theirs.meta.extra['planned_routes'] == want
    out = tmp_path / 'out'
    assert analyze_main([str(tmp_path / 'theirs'), '--out', str(out), '--no-figures',
                         '--namespace', NS, '--topic', 'route=/theirs/plan']) == 0


def test_trajectory_only_bag_with_a_remapped_topic(tmp_path):
    """Only nav_msgs/Odometry (+ truth) on a foreign name: odometry metrics, the rest null."""
    write_bag(tmp_path / 'bag', 200, topics=('odometry', 'truth'))
    out = tmp_path / 'out'
    code = analyze_main([str(tmp_path / 'bag'), '--out', str(out), '--topic',
                         f'odometry={T["odometry"]}', '--topic', f'truth={T["truth"]}'])
    assert code == 0
    metrics = json.loads((out / 'metrics.json').read_text())
    assert tuple(metrics) == METRIC_KEYS
    for key in ('position_error_max_m', 'cross_track_error_rms_m', 'heading_error_max_rad',
                'path_curvature_max_per_m', 'min_mine_range_path_m', 'avoid_range_violated',
                'rudder_saturation_fraction', 'rpm_saturation_fraction', 'waypoints_reached',
                'goal_reached'):
        assert metrics[key] is None, key
    # the vehicle track x = 0.07 k, y = 0.5 passes the mine (10, 3) at 2.5 m
    assert metrics['min_mine_range_vehicle_m'] == pytest.approx(2.5, abs=1e-12)
    assert metrics['mines_total'] == 1
    assert metrics['sim_time_s'] == pytest.approx(19.9, abs=1e-9)
    assert (out / 'figures' / 'position.png').exists()


def test_an_enu_bag_is_refused_naming_the_frame(tmp_path, capsys):
    write_bag(tmp_path / 'bag', 5, frame='map')
    code = analyze_main([str(tmp_path / 'bag'), '--out', str(tmp_path / 'out'),
                         '--no-figures', '--namespace', NS])
    assert code == 2
    err = capsys.readouterr().err
    assert "header.frame_id 'map'" in err
    assert "['map_ned']" in err
    assert not (tmp_path / 'out' / 'metrics.json').exists()
    # a frame the user declares NED is read
    assert analyze_main([str(tmp_path / 'bag'), '--out', str(tmp_path / 'out'),
                         '--no-figures', '--namespace', NS, '--frame', 'map']) == 0


def test_every_option_of_every_command_has_help_and_each_command_an_example(monkeypatch):
    import argparse
    import importlib

    class Parsed(Exception):
        pass

    def capture(self, *args, **kwargs):
        raise Parsed(self)

    monkeypatch.setattr(argparse.ArgumentParser, 'parse_args', capture)
    for module in ('mission.cli', 'engine.cli', 'analysis.cli', 'bags.player', 'bags.recorder'):
        main = importlib.import_module(f'auv_bringup.{module}').main
        with pytest.raises(Parsed) as info:
            main([])
        parser = info.value.args[0]
        assert 'example' in (parser.epilog or ''), module
        for action in parser._actions:
            assert action.help, f'{module}: {action.option_strings or action.dest}'
