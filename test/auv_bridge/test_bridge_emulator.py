"""Vehicle emulator: lockstep and real-time protocol, rejections, watchdog (emulator.py).

Core tests drive VehicleEmulator with a fake monotonic clock; the process tests run
``python -m auv_bridge.emulator`` on loopback UDP with the test playing the bridge.
"""
from __future__ import annotations

import itertools
import json
import signal
import socket
import struct
from pathlib import Path

import pytest

from auv_bridge.emulator import EmulatorConfig, TimingMode, VehicleEmulator
from auv_bridge.errors import ConfigError
from auv_bridge.protocol import CommandMessage, MessageKind, StateMessage, parse_datagram
from auv_bridge.security import Receiver, Sender
from auv_dynamics.params import VehicleParams
from auv_dynamics.plant import ActuatorCommand, Plant, VehicleState
from test.support.bridge import DeadlineProcess, emulator_args, free_udp_ports, make_key

KEY = b'0123456789abcdef0123456789abcdef'
BRIDGE = ('127.0.0.1', 47002)
STATE0 = VehicleState(t_s=0.0, u_m_s=1.0, v_m_s=0.0, r_rad_s=0.0, psi_rad=0.3, x_m=5.0,
                      y_m=-2.0)
PARAMS = VehicleParams.from_thesis()


def bits(s: StateMessage | VehicleState) -> bytes:
    return struct.pack('<6d', s.u_m_s, s.v_m_s, s.r_rad_s, s.psi_rad, s.x_m, s.y_m)


def plant() -> Plant:
    return Plant(PARAMS, state0=STATE0)


def emulator(**config: object) -> VehicleEmulator:
    return VehicleEmulator(plant(), KEY, EmulatorConfig(**config),  # type: ignore[arg-type]
                           peer=BRIDGE, seq0=1)


def only_state(out: list[bytes]) -> StateMessage:
    assert len(out) == 1
    msg = parse_datagram(out[0])
    assert isinstance(msg, StateMessage)
    return msg


def cmd(t_ns: int, rpm: float = 400.0, bow: float = 0.1, stern: float = -0.05) -> CommandMessage:
    return CommandMessage(0, t_ns, rpm, bow, stern)


def test_lockstep_steps_exactly_like_the_plant() -> None:
    emu, ref, tx = emulator(), plant(), Sender(KEY, seq0=1)
    s0 = only_state(emu.start(0.0))
    assert s0.t_ns == 0 and bits(s0) == bits(plant().state)
    for k in range(30):
        c = cmd(k * 10**8, 300.0 + k, 0.01 * k, -0.005 * k)
        s = only_state(emu.on_datagram(tx.seal(c), BRIDGE, 0.01 * k))
        ref.step(ActuatorCommand(c.rpm, c.bow_rudder_rad, c.stern_rudder_rad), 0.1)
        # same code, same inputs: bit-exact (the mission over the bridge equals the sim)
        assert s.t_ns == (k + 1) * 10**8 and bits(s) == bits(ref.state)
    assert emu.counters['steps'] == 30 and emu.receiver.counters['accepted'] == 30


def test_rejected_datagrams_change_nothing() -> None:
    emu, tx = emulator(t0_ns=10**9), Sender(KEY, seq0=1)
    emu.start(0.0)
    good = tx.seal(cmd(10**9))
    only_state(emu.on_datagram(good, BRIDGE, 0.1))
    snapshot = (emu.plant.state, emu.t_ns, dict(emu.counters))
    forged = Sender(b'f' * 32, seq0=99).seal(cmd(11 * 10**8))
    tampered = tx.seal(cmd(11 * 10**8)).replace(b' 400.0 ', b' 450.0 ')
    stale = tx.seal(cmd(5 * 10**8))          # authentic, fresh seq, stamp went back
    later = tx.seal(cmd(11 * 10**8))
    wrong_kind = tx.seal(StateMessage(0, 11 * 10**8, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    for data, source in ((forged, BRIDGE), (tampered, BRIDGE), (good, BRIDGE), (stale, BRIDGE),
                         (wrong_kind, BRIDGE), (later, ('127.0.0.1', 1)),
                         (b'AUV1 CMD 1\n', BRIDGE), (b'\xff' * 600, BRIDGE)):
        assert emu.on_datagram(data, source, 0.2) == []
        assert (emu.plant.state, emu.t_ns, emu.counters) == snapshot
    assert {k: v for k, v in emu.receiver.counters.items() if v} == {
        'accepted': 1, 'unauthenticated': 2, 'replayed': 1, 'stale': 1, 'wrong_kind': 1,
        'wrong_source': 1, 'malformed': 2}
    # the authentic command for the current step still works afterwards
    assert only_state(emu.on_datagram(later, BRIDGE, 0.3)).t_ns == 12 * 10**8


def test_duplicate_future_and_resend() -> None:
    emu, tx = emulator(resend_timeout_s=0.5), Sender(KEY, seq0=1)
    emu.start(0.0)
    s1 = only_state(emu.on_datagram(tx.seal(cmd(0)), BRIDGE, 0.1))
    state = emu.plant.state
    # command 0 again (lost STATE 1): STATE 1 re-sent with a new seq, the plant not stepped
    again = only_state(emu.on_datagram(tx.seal(cmd(0)), BRIDGE, 0.2))
    assert (again.t_ns, bits(again)) == (s1.t_ns, bits(s1)) and again.seq > s1.seq
    assert emu.on_datagram(tx.seal(cmd(5 * 10**8)), BRIDGE, 0.3) == []  # future: ignored
    assert emu.plant.state == state
    assert emu.poll(0.69) == [] and emu.next_deadline_s() == pytest.approx(0.7)
    resent = only_state(emu.poll(0.71))  # no command for resend_timeout_s of wall time
    assert (resent.t_ns, bits(resent)) == (s1.t_ns, bits(s1))
    assert {k: emu.counters[k] for k in ('steps', 'duplicate_commands', 'future_commands',
                                         'resends')} == {'steps': 1, 'duplicate_commands': 1,
                                                         'future_commands': 1, 'resends': 2}


def test_realtime_integrates_ticks_and_sends_at_10_hz() -> None:
    emu, ref, tx = emulator(mode=TimingMode.REALTIME, t0_ns=7), plant(), Sender(KEY, seq0=1)
    assert only_state(emu.start(100.0)).t_ns == 7
    stamps = []
    c = cmd(0)
    for i in range(1, 41):          # 0.4 s, poll every 0.01 s (a command arrives after tick 1)
        now = 100.0 + 0.01 * i + 1e-6  # just after tick i (float sums of the schedule)
        stamps += [only_state([d]).t_ns for d in emu.poll(now)]
        if i == 1:
            emu.on_datagram(tx.seal(c), BRIDGE, now)
    ref.step(ActuatorCommand(0.0, 0.0, 0.0), 0.01)  # tick 1 ran with the safe command
    for _ in range(39):
        ref.step(ActuatorCommand(c.rpm, c.bow_rudder_rad, c.stern_rudder_rad), 0.01)
    assert stamps == [7 + k * 10**8 for k in (1, 2, 3, 4)]
    assert bits(emu.plant.state) == bits(ref.state)


@pytest.mark.parametrize('poll_s', [0.001, 0.0037, 0.01, 0.05])
def test_realtime_watchdog_reacts_within_timeout_plus_one_tick(poll_s: float) -> None:
    timeout_s, tick_s = 0.3, 0.01
    emu, tx = emulator(mode=TimingMode.REALTIME, watchdog_timeout_s=timeout_s, tick_s=tick_s,
                       safe_rpm=50.0), Sender(KEY, seq0=1)
    emu.start(0.0)
    now, last_cmd = 0.0, 0.0
    while now < 1.0:               # commands at 10 Hz, then silence
        now += poll_s
        emu.poll(now)
        if now - last_cmd >= 0.1 and now < 0.5:
            emu.on_datagram(tx.seal(cmd(0)), BRIDGE, now)
            last_cmd = now
    assert emu.applied_command == ActuatorCommand(50.0, 0.0, 0.0)
    reaction = emu.watchdog.last_reaction_s
    assert emu.counters['watchdog_trips'] == 1 and reaction is not None
    # measured on the emulator's tick schedule: 0.3 s < reaction <= 0.31 s (1e-9: float sums)
    assert timeout_s < reaction <= timeout_s + tick_s + 1e-9
    emu.on_datagram(tx.seal(cmd(0)), BRIDGE, now)
    assert emu.applied_command == ActuatorCommand(400.0, 0.1, -0.05)


def test_duration_stops_the_vehicle_like_the_plant_node() -> None:
    emu, tx = emulator(duration_s=0.2, resend_timeout_s=0.5), Sender(KEY, seq0=1)
    emu.start(0.0)
    only_state(emu.on_datagram(tx.seal(cmd(0)), BRIDGE, 0.01))
    assert only_state(emu.on_datagram(tx.seal(cmd(10**8)), BRIDGE, 0.02)).t_ns == 2 * 10**8
    state = emu.plant.state
    assert emu.finished
    assert emu.on_datagram(tx.seal(cmd(2 * 10**8)), BRIDGE, 0.03) == []  # no step past the end
    assert emu.poll(10.0) == []                                          # and no re-send
    assert emu.plant.state == state and emu.counters['after_end'] == 1
    rt = emulator(mode=TimingMode.REALTIME, duration_s=0.05)
    rt.start(0.0)
    assert len(rt.poll(1.0)) == 0 and rt.counters['steps'] == 5 and rt.t_ns == 5 * 10**7


@pytest.mark.parametrize(('kw', 'field'), [
    ({'duration_s': -1.0}, 'duration_s'),
    ({'step_s': 0.0}, 'step_s'), ({'tick_s': float('nan')}, 'tick_s'),
    ({'state_period_s': 0.015}, 'whole multiple'), ({'safe_rpm': float('inf')}, 'safe_rpm'),
    ({'t0_ns': -1}, 't0_ns'), ({'mode': 'lockstep'}, 'TimingMode')])
def test_bad_config_is_refused(kw: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        EmulatorConfig(**kw)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match='safe_rpm'):
        emulator(safe_rpm=900.0)


# ---- processes over loopback UDP ---------------------------------------------------------
def _recv(sock: socket.socket, rx: Receiver, timeout_s: float) -> StateMessage | None:
    sock.settimeout(timeout_s)
    try:
        data, source = sock.recvfrom(4096)
    except TimeoutError:
        return None
    msg = rx.accept(data, source)
    assert isinstance(msg, StateMessage)
    return msg


def _stats(proc: DeadlineProcess) -> dict[str, object]:
    assert proc.stop(signal.SIGTERM) == 0 and not proc.killed_at_deadline
    return json.loads(proc.stdout().strip().splitlines()[-1])  # type: ignore[no-any-return]


def test_emulator_process_lockstep_and_rejections(tmp_path: Path) -> None:
    key_file = make_key(tmp_path / 'key', KEY)
    emu_port, my_port = free_udp_ports(2)
    peer = ('127.0.0.1', emu_port)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('127.0.0.1', my_port))
    proc = DeadlineProcess(emulator_args(
        key_file, emu_port, my_port, '--t0-ns', '1000000000', '--resend-timeout-s', '30',
        '--initial', '1.0,0,0,0.3,5.0,-2.0'), tmp_path, 'emulator', deadline_s=30)
    try:
        rx, tx = Receiver(KEY, expect=MessageKind.STATE, peer=peer), Sender(KEY)
        s0 = _recv(sock, rx, 20.0)
        assert s0 is not None and s0.t_ns == 10**9 and bits(s0) == bits(plant().state)
        ref = plant()
        c0, c1 = cmd(10**9, 350.0), cmd(11 * 10**8, 420.0, -0.2, 0.1)
        good = tx.seal(c0)
        sock.sendto(good, peer)
        ref.step(ActuatorCommand(c0.rpm, c0.bow_rudder_rad, c0.stern_rudder_rad), 0.1)
        s1 = _recv(sock, rx, 10.0)
        assert s1 is not None and s1.t_ns == 11 * 10**8 and bits(s1) == bits(ref.state)
        # replayed, forged and stale datagrams get no answer (an accepted old command would
        # be answered by a re-send at once) and do not move the plant
        for bad in (good, Sender(b'x' * 32).seal(c1), tx.seal(cmd(5 * 10**8))):
            sock.sendto(bad, peer)
        assert _recv(sock, rx, 0.3) is None
        sock.sendto(tx.seal(c1), peer)
        ref.step(ActuatorCommand(c1.rpm, c1.bow_rudder_rad, c1.stern_rudder_rad), 0.1)
        s2 = _recv(sock, rx, 10.0)
        assert s2 is not None and s2.t_ns == 12 * 10**8 and bits(s2) == bits(ref.state)
    finally:
        sock.close()
        stats = _stats(proc)
    assert stats['emulator']['steps'] == 2  # type: ignore[index]
    receiver: dict[str, int] = stats['receiver']  # type: ignore[assignment]
    assert {k: receiver[k] for k in ('accepted', 'replayed', 'unauthenticated', 'stale')} == {
        'accepted': 2, 'replayed': 1, 'unauthenticated': 1, 'stale': 1}


def test_emulator_process_realtime_watchdog(tmp_path: Path) -> None:
    key_file = make_key(tmp_path / 'key', KEY)
    emu_port, my_port = free_udp_ports(2)
    peer = ('127.0.0.1', emu_port)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('127.0.0.1', my_port))
    proc = DeadlineProcess(emulator_args(key_file, emu_port, my_port, '--realtime',
                                         '--watchdog-timeout-s', '0.3', '--tick-s', '0.01',
                                         '--initial', '1.0,0,0,0,0,0', '--current',
                                         '-0.0,0.0'),
                           tmp_path, 'emulator_rt', deadline_s=30)
    stamps: list[int] = []
    try:
        rx, tx = Receiver(KEY, expect=MessageKind.STATE, peer=peer), Sender(KEY)
        first = _recv(sock, rx, 20.0)
        assert first is not None
        for _ in range(6):                      # ~0.6 s of commands at 10 Hz
            sock.sendto(tx.seal(cmd(first.t_ns)), peer)
            msg = _recv(sock, rx, 2.0)
            assert msg is not None
            stamps.append(msg.t_ns)
        for _ in range(8):                      # ~0.8 s of silence: the watchdog trips
            msg = _recv(sock, rx, 2.0)
            assert msg is not None
            stamps.append(msg.t_ns)
    finally:
        sock.close()
        stats = _stats(proc)
    assert all(b - a == 10**8 for a, b in itertools.pairwise(stamps))  # 10 Hz
    reaction = stats['watchdog_last_reaction_s']
    print(f'emulator watchdog reaction {reaction:.4f} s (timeout 0.3 s, tick 0.01 s)')
    assert stats['emulator']['watchdog_trips'] == 1  # type: ignore[index]
    assert 0.3 < reaction <= 0.31 + 1e-9  # type: ignore[operator]


def test_emulator_refuses_non_loopback_and_bad_keys(tmp_path: Path) -> None:
    key_file = make_key(tmp_path / 'key', KEY)
    open_key = make_key(tmp_path / 'open', KEY)
    open_key.chmod(0o644)
    cases = [([*emulator_args(key_file, 0, 1)[:-4], '--bind', '0.0.0.0:0'], 'not loopback'),
             ([*emulator_args(key_file, 0, 1)[:-4], '--peer', '192.0.2.1:9'], 'not loopback'),
             (emulator_args(open_key, 0, 1), 'others may read'),
             (emulator_args(tmp_path / 'none', 0, 1), 'No such file')]
    cases += [(emulator_args(key_file, 0, 1, '--initial', '1,2,3'), '6 finite comma'),
              (emulator_args(key_file, 0, 1, '--current', '0,nan'), '2 finite comma')]
    for args, reason in cases:
        # refused before any socket is opened: nothing is ever sent
        proc = DeadlineProcess(args, tmp_path, 'emulator_bad', deadline_s=30)
        assert proc.popen.wait(30) == 2
        proc.stop()
        assert reason in proc.stderr()
