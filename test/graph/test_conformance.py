"""Vehicle-contract conformance (docs/conformance.md): the plant and the bridge pass one checker.

Each vehicle side is started as processes from the installed executables: (a) ``plant``
(auv_dynamics), (b) ``vehicle_bridge`` + ``auv-vehicle-emulator`` on free loopback UDP ports
with a 0600 key file in tmp_path. :mod:`conformance` drives them from an in-process probe node.

To run the checks against another bridge, add a starter to ``SIDES``: it starts the vehicle side
in lockstep or real time and returns its :class:`conformance.VehicleEndpoint`.
"""
from __future__ import annotations

import math
import secrets
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory

from test.support.conformance import (LockstepRecord, Probe, VehicleEndpoint, median,
                                      run_lockstep_checks, run_realtime_checks)
from test.support.ros2_run import ros2_run_path, ros_args
from test.support.processes import VENV, ProcessGroup, wait_until
from test.support.bridge import free_udp_ports, make_key

RESEND_S = 0.5   # lockstep re-send timeout of every process of a side (default 1.0: faster test)
INITIAL = (0.6096, 0.0, 0.0, 0.0, 0.0, 0.0)  # u, v, r, heading, x, y: the plant's default


def _logs(procs: ProcessGroup, names: list[str]) -> Callable[[], str]:
    def logs() -> str:
        return '\n'.join(f'[{p.name} exit={p.popen.poll()}]\n{p.output()[-2000:]}'
                         for p in procs.procs if p.name in names)
    return logs


def start_plant(procs: ProcessGroup, tmp_path: Path, *, lockstep: bool) -> VehicleEndpoint:
    """The ``plant`` node (auv_dynamics), defaults but the re-send timeout."""
    name = f'plant_{"lockstep" if lockstep else "realtime"}'
    procs.start(name, [str(ros2_run_path('auv_dynamics', 'plant')),
                       *ros_args({'lockstep': lockstep, 'lockstep.resend_timeout_s': RESEND_S})],
                deadline_s=60)
    return VehicleEndpoint(name='plant', node_name='plant', lockstep=lockstep,
                           resend_timeout_s=RESEND_S, watchdog_timeout_s=0.5,
                           watchdog_period_s=0.1, initial=INITIAL, logs=_logs(procs, [name]))


def start_bridge(procs: ProcessGroup, tmp_path: Path, *, lockstep: bool) -> VehicleEndpoint:
    """``auv-vehicle-emulator`` then ``vehicle_bridge`` on fresh loopback ports, a 0600 key."""
    mode = 'lockstep' if lockstep else 'realtime'
    key = make_key(tmp_path / f'bridge_{mode}.key', secrets.token_hex(32).encode())
    assert key.stat().st_mode & 0o777 == 0o600
    emu_port, bridge_port = free_udp_ports(2)
    emu = procs.start(f'emulator_{mode}', [
        str(VENV / 'bin' / 'auv-vehicle-emulator'), '--key-file', str(key),
        '--bind', f'127.0.0.1:{emu_port}', '--peer', f'127.0.0.1:{bridge_port}',
        '--lockstep' if lockstep else '--realtime', '--resend-timeout-s', str(RESEND_S),
        '--initial', ','.join(map(repr, INITIAL))], deadline_s=60)
    assert wait_until(lambda: 'READY' in emu.output() or emu.popen.poll() is not None, 20.0) \
        and 'READY' in emu.output(), emu.output()
    params = Path(get_package_share_directory('auv_bridge')) / 'config' / 'bridge.yaml'
    procs.start(f'bridge_{mode}', [
        str(ros2_run_path('auv_bridge', 'vehicle_bridge')), '--ros-args', '--params-file',
        str(params), *ros_args({'key_file': str(key), 'link.bind': f'127.0.0.1:{bridge_port}',
                                'link.peer': f'127.0.0.1:{emu_port}', 'lockstep': lockstep,
                                'lockstep.resend_timeout_s': RESEND_S})[1:]], deadline_s=60)
    # the bridge checks its watchdog every 0.05 s, the emulator every 0.01 s tick; the
    # vehicle's STATE (hence the odometry) comes every 0.1 s
    return VehicleEndpoint(name='bridge', node_name='vehicle_bridge', lockstep=lockstep,
                           resend_timeout_s=RESEND_S, watchdog_timeout_s=0.5,
                           watchdog_period_s=0.1, initial=INITIAL,
                           logs=_logs(procs, [f'emulator_{mode}', f'bridge_{mode}']))


#: The parametrization point: name -> starter of a vehicle side.
SIDES: dict[str, Callable[..., VehicleEndpoint]] = {'plant': start_plant, 'bridge': start_bridge}
_LOCKSTEP: dict[str, LockstepRecord] = {}  # filled by test_lockstep_contract, compared below


@pytest.fixture
def probes() -> Iterator[Callable[[VehicleEndpoint], Probe]]:
    made: list[Probe] = []

    def make(endpoint: VehicleEndpoint) -> Probe:
        made.append(Probe(endpoint, name=f'conformance_probe_{len(made)}'))
        return made[-1]
    yield make
    for p in made:
        p.close()


def _lockstep(side: str, procs: ProcessGroup, tmp_path: Path,
              probes: Callable[[VehicleEndpoint], Probe]) -> LockstepRecord:
    t0 = time.monotonic()
    probe = probes(SIDES[side](procs, tmp_path, lockstep=True))
    record = run_lockstep_checks(probe)
    procs.stop_all()
    rt = record.round_trip_ms
    print(f'\n{side} lockstep: {len(record.odometry)} steps in {time.monotonic() - t0:.1f} s; '
          f'odometry 0 {record.start_s:.3f} s after discovery; re-sent after at most '
          f'{record.resend_interval_s:.3f} s (timeout {RESEND_S} s); '
          f'command->odometry median {median(rt):.2f} ms, max {max(rt):.2f} ms; invalid '
          f'commands: {record.invalid_outcomes}; diagnostics: {record.diagnostics}')
    return record


@pytest.mark.parametrize('side', list(SIDES))
def test_lockstep_contract(side: str, procs: ProcessGroup, tmp_path: Path,
                           probes: Callable[[VehicleEndpoint], Probe]) -> None:
    """Rules 1-4: topics, lockstep, physics, safety (assertions inside the checker)."""
    _LOCKSTEP[side] = _lockstep(side, procs, tmp_path, probes)
    # both replace an invalid command by the safe command (rpm 0, rudders 0) for that step
    assert _LOCKSTEP[side].invalid_outcomes == ['safe command applied'] * 2


def test_plant_and_bridge_give_identical_odometry(
        procs: ProcessGroup, tmp_path: Path,
        probes: Callable[[VehicleEndpoint], Probe]) -> None:
    """The same command sequence gives the same odometry on both sides, bit for bit (the
    emulator runs the same Plant and the link carries repr floats). Sides not run above (-k)
    are run here, one after the other."""
    for side in SIDES:
        if side not in _LOCKSTEP:
            (tmp_path / side).mkdir()
            _LOCKSTEP[side] = _lockstep(side, procs, tmp_path / side, probes)
    plant, bridge = _LOCKSTEP['plant'].odometry, _LOCKSTEP['bridge'].odometry
    assert sorted(plant) == sorted(bridge)
    differ = [k for k in sorted(plant) if plant[k] != bridge[k]]
    assert not differ, f'steps {differ[:5]}: plant {plant[differ[0]]} bridge {bridge[differ[0]]}'
    # and it is a real trajectory: 5 s straight, 2 s turning, then the safe steps
    assert max(abs(v[12]) for v in plant.values()) > 0.03 and math.isfinite(sum(plant[0]))


@pytest.mark.parametrize('side', list(SIDES))
def test_realtime_contract(side: str, procs: ProcessGroup, tmp_path: Path,
                           probes: Callable[[VehicleEndpoint], Probe]) -> None:
    """Rules 1, 4 and 5: 10 Hz odometry, command watchdog, NaN/inf commands (assertions
    inside the checker)."""
    probe = probes(SIDES[side](procs, tmp_path, lockstep=False))
    rec = run_realtime_checks(probe)
    print(f'\n{side} real time: {rec.samples} odometry, {rec.rate_rx_hz:.3f} Hz received, '
          f'{rec.rate_stamp_hz:.3f} Hz of stamps, longest gap {rec.max_gap_s:.3f} s; watchdog: '
          f'r fell {rec.watchdog_reaction_s:.3f} s and the WARN came {rec.watchdog_diag_s:.3f} s '
          f'after the last command (timeout 0.5 s); r {rec.peak_r_rad_s:.4f} -> '
          f'{rec.final_r_rad_s:.4f} rad/s; NaN/inf: {rec.invalid_diagnostic!r}')
