"""The pure input checks shared by every node (``auv_common.ros.input_guard``): each problem names
the message field and says what is wrong; the plant (slack 1e-12) and the bridge (exact, with
``limits.allow_reverse``) share one command check."""
from __future__ import annotations

import math

from auv_common.limits import ActuatorLimits
from auv_common.message_rules import actuator_problems
from auv_common.ros.input_guard import command_problems, reference_problems
from auv_msgs.msg import ActuatorCommand, GuidanceReference

LIMITS = ActuatorLimits()  # 500 rpm, 25 deg
RUDDER = LIMITS.rudder_limit_rad


def fields(problems: list[tuple[str, str]]) -> list[str]:
    return [f for f, _ in problems]


def command(rpm: float, bow: float = 0.0, stern: float = 0.0,
            frame: str = 'base_link_frd') -> ActuatorCommand:
    msg = ActuatorCommand(propeller_rpm=rpm, bow_rudder_rad=bow, stern_rudder_rad=stern)
    msg.header.frame_id = frame
    return msg


def test_actuator_ranges_slack_and_reverse() -> None:
    lim = {'rpm_max': 500.0, 'rudder_limit_rad': RUDDER}
    assert actuator_problems((500.0, RUDDER, -RUDDER), **lim, rel_tol=0.0) == []
    assert actuator_problems((0.0, 0.0, 0.0), **lim, rel_tol=0.0) == []
    above = 500.0 * (1 + 1e-13)  # a law saturated at the limit, rounded up
    assert actuator_problems((above, 0.0, 0.0), **lim) == []  # plant: slack 1e-12
    assert fields(actuator_problems((above, 0.0, 0.0), **lim, rel_tol=0.0)) == ['propeller_rpm']
    assert actuator_problems((600.0, 0.0, 0.0), **lim) == [
        ('propeller_rpm', '600.0 outside [0, 500.0]')]
    assert fields(actuator_problems((-1.0, 0.0, 0.0), **lim)) == ['propeller_rpm']
    assert actuator_problems((-500.0, 0.0, 0.0), **lim, allow_reverse=True, rel_tol=0.0) == []
    assert actuator_problems((-501.0, 0.0, 0.0), **lim, allow_reverse=True, rel_tol=0.0) == [
        ('propeller_rpm', '-501.0 outside [-500.0, 500.0]')]
    assert fields(actuator_problems((100.0, 1.0, -1.0), **lim)) == ['bow_rudder_rad',
                                                                   'stern_rudder_rad']


def test_command_non_finite_first_then_frame_and_ranges() -> None:
    assert command_problems(command(300.0), LIMITS) == []
    nan = command(math.nan, math.inf, 0.0, frame='odom')  # only the non-finite fields
    assert command_problems(nan, LIMITS) == [('propeller_rpm', 'not finite (nan)'),
                                             ('bow_rudder_rad', 'not finite (inf)')]
    assert command_problems(command(600.0, frame='odom'), LIMITS) == [
        ('header.frame_id', "'odom', expected 'base_link_frd'"),
        ('propeller_rpm', '600.0 outside [0, 500.0]')]


def test_reference_fields_named_and_bounded() -> None:
    ref = GuidanceReference()
    ref.header.frame_id = 'map_ned'
    assert reference_problems(ref) == []
    ref.x_m = math.nan
    ref.heading_rate_rad_s = 1e300
    ref.header.frame_id = 'odom'
    assert fields(reference_problems(ref)) == ['reference.header.frame_id', 'reference.x_m',
                                               'reference.heading_rate_rad_s']
    assert reference_problems(ref)[2][1] == '|1e+300| exceeds the bound 100.0'
