"""In-process tests of the ``localization`` node: stamp join, idempotence, bad input.

Same set-up as test_node_sonar.py (conftest: LOCALHOST discovery, per-session domain; one
SingleThreadedExecutor, test.support.node_harness' ``NodeHarness``; own topic names per test).
Expected estimates come from ``MineLocalizer.update`` called directly with the same scans and
poses (exact equality).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator

import pytest

from auv_dynamics.plant import VehicleState
from auv_dynamics.odometry import odometry_from_state, state_from_odometry
from auv_common.units import seconds_to_ns
from auv_common.ros.stamps import stamp_to_ns
from auv_msgs.msg import MineEstimates, SonarDetection, SonarDetections
from auv_sonar_sim.localization import GateMode, LocalizationParams, MineLocalizer
from auv_sonar_sim.localization_node import (LocalizationNode, detections_from_msg,
                                             estimates_to_msg)
from auv_sonar_sim.minefield import Minefield
from auv_sonar_sim.sonar import Sonar, SonarParams
from auv_sonar_sim.sonar_node import detections_to_msg
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from test.support.node_harness import NodeHarness, harness_factory

pytestmark = pytest.mark.usefixtures('rclpy_context')

DT_NS = seconds_to_ns(0.1)
MINES = [(6.0, 1.0), (9.0, -2.5), (14.0, 0.5), (3.0, 12.0)]
SONAR = SonarParams(range_max_m=12.0, range_noise_std_m=0.05, bearing_noise_std_rad=0.01,
                    detection_probability=0.8, false_alarm_rate_per_scan=0.2, seed=3)
LOC = LocalizationParams(gate_m=2.0, range_noise_std_m=0.05, bearing_noise_std_rad=0.01,
                         min_detections_to_report=2, gate_mode=GateMode.MAHALANOBIS)


@pytest.fixture
def make_harness() -> Iterator[Callable[..., NodeHarness]]:
    with harness_factory(LocalizationNode,
                         inputs={'odometry': Odometry, 'detections': SonarDetections},
                         output=('estimates', MineEstimates)) as make:
        yield make


def loc_params() -> dict[str, object]:
    return {f'localization.{k}': (v.value if isinstance(v, GateMode) else v)
            for k, v in vars(LOC).items()}


def scenario(n: int) -> list[tuple[Odometry, SonarDetections]]:
    """n steps of (odometry k, detections k) from a noisy sonar on a slow starboard arc."""
    sonar = Sonar(Minefield.explicit(MINES), SONAR)
    out = []
    for k in range(n):
        t = 0.1 * k
        state = VehicleState(t_s=t, u_m_s=1.0, v_m_s=0.0, r_rad_s=0.05, psi_rad=0.05 * t,
                             x_m=t, y_m=0.02 * t * t)
        odom = odometry_from_state(state, k * DT_NS)
        s = state_from_odometry(odom)
        dets = detections_to_msg(sonar.scan(s.x_m, s.y_m, s.psi_rad), k * DT_NS,
                                 SONAR.range_max_m)
        out.append((odom, dets))
    return out


def expected(core: MineLocalizer, odom: Odometry, dets: SonarDetections) -> MineEstimates:
    s = state_from_odometry(odom)
    return estimates_to_msg(core.update(detections_from_msg(dets), s.x_m, s.y_m, s.psi_rad),
                            stamp_to_ns(dets.header.stamp))


def test_join_by_stamp_equals_core_and_repeat_republishes(make_harness) -> None:
    h = make_harness(**loc_params())
    odom_pub, det_pub = h.pubs['odometry'], h.pubs['detections']
    assert h.node.params == LOC
    core = MineLocalizer(LOC)
    steps = scenario(60)
    n_empty = 0
    for k, (odom, dets) in enumerate(steps):
        first, second = (odom, dets) if k % 3 else (dets, odom)  # both arrival orders
        (odom_pub if first is odom else det_pub).publish(first)
        h.spin_for(0.02)  # let the first one arrive alone
        assert len(h.outputs) == k, 'estimates published before both inputs of the stamp'
        (odom_pub if second is odom else det_pub).publish(second)
        assert h.spin_until(lambda: len(h.outputs) >= k + 1), f'no estimates for step {k}'
        out = h.outputs[k]
        assert stamp_to_ns(out.header.stamp) == k * DT_NS and out.header.frame_id == 'map_ned'
        assert out == expected(core, odom, dets), f'step {k}: node differs from MineLocalizer'
        n_empty += not dets.detections
    assert n_empty > 0  # scans without contacts still produced an estimates message
    assert len(h.outputs[-1].mines) >= 3  # real estimates were compared
    # repeated detections stamp: cached estimates again; repeated odometry alone: nothing
    last_odom, last_dets = steps[-1]
    odom_pub.publish(last_odom)
    det_pub.publish(last_dets)
    assert h.spin_until(lambda: len(h.outputs) >= 61)
    assert h.outputs[60] == h.outputs[59]
    h.spin_for(0.2)
    assert len(h.outputs) == 61
    assert h.node.rejected_count == 0 and not h.diagnostics


def test_bad_input_rejected_with_diagnostic_and_no_output(make_harness) -> None:
    h = make_harness(**loc_params())
    odom_pub, det_pub = h.pubs['odometry'], h.pubs['detections']
    core = MineLocalizer(LOC)
    steps = scenario(12)
    for k in range(10):
        odom, dets = steps[k]
        odom_pub.publish(odom)
        det_pub.publish(dets)
        assert h.spin_until(lambda: len(h.outputs) >= k + 1)
        assert h.outputs[k] == expected(core, odom, dets)
    odom10, dets10 = steps[10]

    def det_variant(edit: Callable[[SonarDetections], None]) -> SonarDetections:
        d = detections_to_msg(detections_from_msg(dets10), 10 * DT_NS, SONAR.range_max_m)
        edit(d)
        return d

    def odom_variant(edit: Callable[[Odometry], None]) -> Odometry:
        o = scenario(11)[10][0]
        edit(o)
        return o

    def contacts(*pairs: tuple[float, float]) -> Callable[[SonarDetections], None]:
        return lambda d: setattr(d, 'detections', [SonarDetection(range_m=r, bearing_rad=b)
                                                   for r, b in pairs])

    bad: list[tuple[str, object, object]] = [
        ('detections[0].range_m', det_pub, det_variant(contacts((math.nan, 0.0)))),
        ('detections[0].range_m', det_pub, det_variant(contacts((-1.0, 0.0)))),
        ('detections[1].bearing_rad', det_pub,
         det_variant(contacts((5.0, 0.1), (1.0, math.inf)))),
        ('range_max_m', det_pub, det_variant(lambda d: setattr(d, 'range_max_m', -12.0))),
        ('header.frame_id', det_pub,
         det_variant(lambda d: setattr(d.header, 'frame_id', 'map_ned'))),
        ('header.stamp', det_pub, steps[8][1]),  # stale: older than the processed 9
        ('header.stamp', odom_pub, steps[7][0]),  # stale
        ('header.stamp', det_pub,  # 99.1 s after the processed 0.9 s: future
         det_variant(lambda d: setattr(d.header.stamp, 'sec', 100))),
        ('pose.pose.position.y', odom_pub,
         odom_variant(lambda o: setattr(o.pose.pose.position, 'y', math.inf))),
        ('pose.pose.orientation', odom_pub,
         odom_variant(lambda o: setattr(o.pose.pose.orientation, 'z', 0.9))),
    ]
    for i, (field_name, pub, msg) in enumerate(bad):
        pub.publish(msg)
        assert h.spin_until(lambda: len(h.diagnostics) >= i + 1), f'no diagnostic: {field_name}'
        st = h.diagnostics[i]
        assert st.level == DiagnosticStatus.WARN
        assert st.name == 'localization: rejected input'
        assert st.message.startswith(field_name), st.message
        assert {kv.key: kv.value for kv in st.values}['rejected_count'] == str(i + 1)
    assert h.node.rejected_count == len(bad)
    assert len(h.outputs) == 10  # nothing published for bad input
    # the good step 10 still joins and equals the core (not advanced by the bad messages)
    odom_pub.publish(odom10)
    det_pub.publish(dets10)
    assert h.spin_until(lambda: len(h.outputs) >= 11)
    assert h.outputs[10] == expected(core, odom10, dets10)
    h.spin_for(0.2)
    assert len(h.outputs) == 11
    assert all(math.isfinite(m.x_m) and math.isfinite(m.y_m) for o in h.outputs for m in o.mines)


def test_real_time_pairs_scan_with_latest_pose(make_harness) -> None:
    """Real time: a scan whose stamp has no odometry uses the latest pose within the age."""
    h = make_harness(**loc_params(), lockstep=False, **{'realtime.max_pose_age_s': 0.2})
    odom_pub, det_pub = h.pubs['odometry'], h.pubs['detections']
    core = MineLocalizer(LOC)
    now = h.node.get_clock().now().nanoseconds
    odom, dets = scenario(30)[29]
    odom.header.stamp.sec, odom.header.stamp.nanosec = divmod(now, 1_000_000_000)
    dets.header.stamp.sec, dets.header.stamp.nanosec = divmod(now + seconds_to_ns(0.05),
                                                              1_000_000_000)
    odom_pub.publish(odom)
    h.spin_for(0.05)
    det_pub.publish(dets)
    assert h.spin_until(lambda: len(h.outputs) >= 1)
    assert h.outputs[0] == expected(core, odom, dets)
    assert stamp_to_ns(h.outputs[0].header.stamp) == now + seconds_to_ns(0.05)


def test_every_localizer_parameter_is_a_node_parameter(make_harness) -> None:
    h = make_harness()
    missing = [f.name for f in dataclasses.fields(LocalizationParams)
               if not h.node.has_parameter(f'localization.{f.name}')]
    assert not missing, missing
