"""In-process tests of the ``sonar`` node: lockstep, idempotence, bad input, configuration.

The node under test and a test node share one SingleThreadedExecutor (test.support.node_harness'
``NodeHarness``); the session's conftest sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a
per-session ROS_DOMAIN_ID before rclpy is initialised (fixture ``rclpy_context``). Every test
uses its own topic names.
Expected outputs come from the pure core called directly with the same inputs (exact equality:
the node must add no arithmetic of its own).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from rclpy.parameter import Parameter

from auv_dynamics.plant import VehicleState
from auv_dynamics.odometry import odometry_from_state, state_from_odometry
from auv_common.units import seconds_to_ns
from auv_common.ros.stamps import stamp_to_ns
from auv_msgs.msg import SonarDetections
from auv_sonar_sim.minefield import Minefield, load_minefield
from auv_sonar_sim.sonar import Sonar, SonarParams
from auv_sonar_sim.sonar_node import SonarNode, detections_to_msg
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from test.support.node_harness import NodeHarness, harness_factory

pytestmark = pytest.mark.usefixtures('rclpy_context')

DT_NS = seconds_to_ns(0.1)
MINES = [(6.0, 1.0), (9.0, -2.5), (14.0, 0.5), (3.0, 12.0)]
# noisy, lossy sonar with clutter: the node must call the core's random generator exactly
# as often as a direct caller does
SONAR = {'range_max_m': 12.0, 'range_noise_std_m': 0.05, 'bearing_noise_std_rad': 0.01,
             'detection_probability': 0.9, 'false_alarm_rate_per_scan': 0.5, 'seed': 7}


@pytest.fixture
def make_harness() -> Iterator[Callable[..., NodeHarness]]:
    with harness_factory(SonarNode, inputs={'odometry': Odometry},
                         output=('detections', SonarDetections)) as make:
        yield make


def mines_params() -> dict[str, object]:
    return {'mines.x_m': [m[0] for m in MINES], 'mines.y_m': [m[1] for m in MINES],
            **{f'sonar.{k}': v for k, v in SONAR.items()}}


def odometry(k: int, *, x: float | None = None) -> Odometry:
    """Vehicle on a slow starboard arc through the field at step k."""
    t = 0.1 * k
    psi = 0.05 * t
    state = VehicleState(t_s=t, u_m_s=1.0, v_m_s=0.01, r_rad_s=0.05, psi_rad=psi,
                         x_m=t if x is None else x, y_m=0.02 * t * t)
    return odometry_from_state(state, k * DT_NS)


def expected(core: Sonar, msg: Odometry) -> SonarDetections:
    s = state_from_odometry(msg)
    return detections_to_msg(core.scan(s.x_m, s.y_m, s.psi_rad), stamp_to_ns(msg.header.stamp),
                             core.params.range_max_m)


def test_lockstep_output_equals_core_and_repeat_republishes(make_harness) -> None:
    h = make_harness(**mines_params())
    core = Sonar(Minefield.explicit(MINES), SonarParams(**SONAR))
    assert h.node.params == core.params
    n_contacts = 0
    for k in range(40):
        msg = odometry(k)
        h.send('odometry', msg, k + 1)
        exp = expected(core, msg)
        out = h.outputs[k]
        assert stamp_to_ns(out.header.stamp) == k * DT_NS
        assert out.header.frame_id == 'base_link_frd'
        assert out == exp, f'step {k}: node output differs from Sonar.scan'
        n_contacts += len(out.detections)
    assert n_contacts > 20  # the comparison covered real contacts, not only empty scans
    # repeated stamp (even with another pose): the cached scan again, the core not advanced
    before = h.outputs[-1]
    h.send('odometry', odometry(39, x=100.0), 41)
    assert h.outputs[40] == before
    msg = odometry(40)
    h.send('odometry', msg, 42)
    assert h.outputs[41] == expected(core, msg)
    h.spin_for(0.2)
    assert len(h.outputs) == 42  # exactly one output per published odometry
    assert h.node.rejected_count == 0 and not h.diagnostics


def bad_messages() -> list[tuple[str, Odometry]]:
    """(field the diagnostic must name, message) for each kind of bad odometry, stamp 5."""
    out = []
    m = odometry(5)
    m.pose.pose.position.x = math.nan
    out.append(('pose.pose.position.x', m))
    m = odometry(5)
    m.twist.twist.angular.z = math.inf
    out.append(('twist.twist.angular.z', m))
    m = odometry(5)
    m.pose.pose.orientation.w = 0.5
    out.append(('pose.pose.orientation', m))
    m = odometry(5)
    m.header.frame_id = 'odom'
    out.append(('header.frame_id', m))
    out.append(('header.stamp', odometry(3)))      # stale: older than the processed 4
    out.append(('header.stamp', odometry(4 + 11)))  # 1.1 s ahead of 4 > max_future_s 1.0
    return out


def test_bad_input_rejected_with_diagnostic_and_no_output(make_harness) -> None:
    h = make_harness(**mines_params())
    core = Sonar(Minefield.explicit(MINES), SonarParams(**SONAR))
    for k in range(5):
        msg = odometry(k)
        h.send('odometry', msg, k + 1)
        assert h.outputs[k] == expected(core, msg)
    for i, (field_name, msg) in enumerate(bad_messages()):
        h.pubs['odometry'].publish(msg)
        assert h.spin_until(lambda: len(h.diagnostics) >= i + 1), f'no diagnostic: {field_name}'
        st = h.diagnostics[i]
        assert st.level == DiagnosticStatus.WARN
        assert st.name == 'sonar: rejected input'
        assert st.message.startswith(field_name)
        values = {kv.key: kv.value for kv in st.values}
        assert values['field'] == field_name and values['rejected_count'] == str(i + 1)
    assert h.node.rejected_count == len(bad_messages())
    # the bad messages neither produced output nor advanced the core
    msg = odometry(5)
    h.send('odometry', msg, 6)
    assert h.outputs[5] == expected(core, msg)
    h.spin_for(0.2)
    assert len(h.outputs) == 6
    assert all(math.isfinite(d.range_m) and math.isfinite(d.bearing_rad)
               for o in h.outputs for d in o.detections)


def test_minefield_file_parameter(make_harness, tmp_path: Path) -> None:
    path = tmp_path / 'field.yaml'
    path.write_text('minefield:\n  units: ft\n  grid: {origin: [10.0, -10.0], spacing: 10.0, '
                    'rows: 2, cols: 3}\n')
    h = make_harness(minefield_file=str(path))
    expected_field = load_minefield(path)
    assert h.node.minefield.positions_m.tolist() == expected_field.positions_m.tolist()
    assert h.node.minefield.ids == expected_field.ids


def test_invalid_configuration_raises_value_error() -> None:
    with pytest.raises(ValueError, match=r'mines\.x_m'):
        SonarNode(parameter_overrides=[Parameter('mines.x_m', value=[1.0, 2.0]),
                                       Parameter('mines.y_m', value=[1.0])])
    with pytest.raises(ValueError, match='range_max_m'):
        SonarNode(parameter_overrides=[Parameter('sonar.range_max_m', value=-1.0)])


def test_every_sonar_parameter_is_a_node_parameter(make_harness) -> None:
    h = make_harness()
    missing = [f.name for f in dataclasses.fields(SonarParams)
               if not h.node.has_parameter(f'sonar.{f.name}')]
    assert not missing, missing
