"""AUV1 line protocol: exact round trip, strict parsing, fuzzing (auv_bridge.protocol)."""
from __future__ import annotations

import contextlib
import math
import random
import struct
import subprocess

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_bridge.errors import ConfigError, ProtocolError
from auv_bridge.protocol import (INT_MAX, MAX_DATAGRAM_BYTES, WIRE_LIMITS, CommandMessage,
                                 StateMessage, encode_body, format_datagram, parse_datagram,
                                 parse_endpoint, signed_part)
from test.support.fuzz_report import tried
from test.support.ros_env import PYTHON, ros_environment

MAC = 'ab' * 32
FUZZED = {'parse': 0}


def bits(x: float) -> bytes:
    return struct.pack('<d', x)


def datagram(msg: StateMessage | CommandMessage, mac: str = MAC) -> bytes:
    return format_datagram(encode_body(msg), mac)


def finite(bound: float) -> st.SearchStrategy[float]:
    return st.floats(min_value=-bound, max_value=bound, allow_nan=False, allow_infinity=False)


L = WIRE_LIMITS
seqs = st.integers(min_value=0, max_value=INT_MAX)
states = st.builds(StateMessage, seqs, seqs, finite(L.speed_max_m_s), finite(L.speed_max_m_s),
                   finite(L.yaw_rate_max_rad_s), finite(L.heading_max_rad),
                   finite(L.position_max_m), finite(L.position_max_m))
commands = st.builds(CommandMessage, seqs, seqs, finite(L.rpm_max), finite(L.rudder_limit_rad),
                     finite(L.rudder_limit_rad))


@settings(max_examples=400, deadline=None)
@given(st.one_of(states, commands))
def test_round_trip_is_bit_exact(msg: StateMessage | CommandMessage) -> None:
    # repr is the shortest string that round-trips: every float must come back bit for bit
    # (a bridge mission must equal the simulated one exactly), -0.0 and subnormals included.
    out = parse_datagram(datagram(msg))
    assert type(out) is type(msg)
    assert (out.seq, out.t_ns, out.mac_hex) == (msg.seq, msg.t_ns, MAC)
    for name in msg.VALUES:
        assert bits(getattr(out, name)) == bits(getattr(msg, name)), name


def test_format_of_a_state_datagram() -> None:
    data = datagram(StateMessage(7, 100_000_000, 1.5, -0.0, 1e-07, 3.0, 1e16 / 1e10, 5e-324))
    assert data == (b'AUV1 STATE 7 100000000 1.5 -0.0 1e-07 3.0 1000000.0 5e-324 '
                    + MAC.encode() + b'\n')
    assert signed_part(data) == data[:-66]
    worst = datagram(StateMessage(INT_MAX, INT_MAX, -99.99999999999999, -2.2250738585072014e-308,
                                  -9.999999999999998, -6.283185307179585, -9999999.999999998,
                                  -9999999.999999998))
    assert len(worst) < MAX_DATAGRAM_BYTES


def test_other_writers_round_trip() -> None:
    # a C vehicle would print %.17g: accepted, and it reads back the same double
    text = f'AUV1 CMD 1 0 {400.1:.17g} {-0.1:.17g} 0 {MAC}\n'.encode()
    msg = parse_datagram(text)
    assert isinstance(msg, CommandMessage)
    assert (msg.rpm, msg.bow_rudder_rad, msg.stern_rudder_rad) == (400.1, -0.1, 0.0)


GOOD = f'AUV1 CMD 1 0 100.0 0.1 -0.1 {MAC}\n'


@pytest.mark.parametrize(('data', 'reason'), [
    (b'x' * (MAX_DATAGRAM_BYTES + 1), 'exceeds 512'),
    (GOOD[:-1].encode(), 'end with one LF'),
    (GOOD.replace('\n', '\r\n').encode(), 'printable ASCII'),
    (GOOD.replace('100.0', '10\xe9.0').encode('latin-1'), 'printable ASCII'),
    (GOOD.replace('1 0', '1\t0').encode(), 'printable ASCII'),
    (GOOD.encode() + b'\n', 'printable ASCII'),
    (GOOD.replace('AUV1', 'AUV2').encode(), 'must start with'),
    (GOOD.replace('CMD', 'POS').encode(), 'unknown kind'),
    (GOOD.replace(' 0.1 ', ' ').encode(), 'needs 8 space-separated fields'),
    (GOOD.replace(' 0.1 ', ' 0.1  ').encode(), 'needs 8'),
    (GOOD.replace('CMD', 'STATE').encode(), 'STATE needs 11'),
    (GOOD.replace(MAC, MAC.upper()).encode(), 'lowercase hex'),
    (GOOD.replace(MAC, MAC[:-2]).encode(), 'lowercase hex'),
    (GOOD.replace('CMD 1', 'CMD -1').encode(), 'seq must be a decimal integer'),
    (GOOD.replace('CMD 1', 'CMD 01').encode(), 'leading zeros'),
    (GOOD.replace('1 0', '1 9223372036854775808').encode(), 't_ns exceeds'),
    (GOOD.replace('100.0', 'nan').encode(), 'rpm is not a decimal float'),
    (GOOD.replace('100.0', 'inf').encode(), 'rpm is not a decimal float'),
    (GOOD.replace('100.0', '1_0.0').encode(), 'rpm is not a decimal float'),
    (GOOD.replace('100.0', '+100.0').encode(), 'rpm is not a decimal float'),
    (GOOD.replace('100.0', '0x64').encode(), 'rpm is not a decimal float'),
    (GOOD.replace('100.0', '1e999').encode(), 'overflows'),
    (GOOD.replace('100.0', '1' * 40).encode(), 'rpm is not a decimal float'),
    (GOOD.replace('100.0', '500.0001').encode(), 'rpm must be in'),
    (GOOD.replace('0.1 ', '0.5 ').encode(), 'bow_rudder_rad must be in'),
    (f'AUV1 STATE 1 0 101.0 0 0 0 0 0 {MAC}\n'.encode(), 'u_m_s must be in'),
    (f'AUV1 STATE 1 0 1 0 0 7.0 0 0 {MAC}\n'.encode(), 'psi_rad must be in'),
    (f'AUV1 STATE 1 0 1 0 0 0 0 1e8 {MAC}\n'.encode(), 'y_m must be in'),
])
def test_malformed_datagrams_are_refused_with_a_reason(data: bytes, reason: str) -> None:
    with pytest.raises(ProtocolError, match=reason.replace('+', r'\+')):
        parse_datagram(data)


def test_non_bytes_and_unsendable_values() -> None:
    with pytest.raises(ProtocolError, match='must be bytes'):
        parse_datagram('AUV1')  # type: ignore[arg-type]
    with pytest.raises(ProtocolError, match='rpm must be finite'):
        encode_body(CommandMessage(0, 0, math.nan, 0.0, 0.0))
    with pytest.raises(ProtocolError, match='t_ns must be an integer'):
        encode_body(CommandMessage(0, -1, 0.0, 0.0, 0.0))
    with pytest.raises(ProtocolError, match='mac must be'):
        format_datagram(b'AUV1', 'xyz')


def _check_parse(data: bytes) -> None:
    FUZZED['parse'] += 1
    tried('auv_bridge parse_datagram')
    with contextlib.suppress(ProtocolError):
        parse_datagram(data)


@settings(max_examples=1500, deadline=None)
@given(st.binary(max_size=600))
def test_fuzz_random_bytes_raise_only_protocol_error(data: bytes) -> None:
    _check_parse(data)


@settings(max_examples=600, deadline=None)
@given(st.one_of(states, commands), st.lists(st.tuples(st.integers(0, 300), st.integers(0, 255)),
                                              min_size=1, max_size=4))
def test_fuzz_mutated_datagrams_raise_only_protocol_error(
        msg: StateMessage | CommandMessage, edits: list[tuple[int, int]]) -> None:
    data = bytearray(datagram(msg))
    for pos, value in edits:
        data[pos % len(data)] = value
    _check_parse(bytes(data))


def test_fuzz_seeded_mutations_and_report_count(record_property: pytest.RecordProperty) -> None:
    rng = random.Random(1993)
    base = [datagram(StateMessage(3, 10**8, 1.0, 0.01, -0.002, 3.0, 120.5, -7.25)),
            datagram(CommandMessage(4, 10**8, 500.0, -0.4363, 0.0))]
    alphabet = b'0123456789 .-+eE\nAUVSTCMDnaif\x00\xff'
    for _ in range(30_000):
        data = bytearray(rng.choice(base))
        for _ in range(rng.randint(1, 3)):
            op, pos = rng.randrange(3), rng.randrange(len(data))
            if op == 0:
                data[pos] = rng.choice(alphabet)
            elif op == 1:
                del data[pos]
            else:
                data.insert(pos, rng.choice(alphabet))
        _check_parse(bytes(data))
    print(f'fuzzed {FUZZED["parse"]} datagrams through parse_datagram')
    record_property('fuzzed_parse_datagrams', FUZZED['parse'])
    assert FUZZED['parse'] >= 30_000


def test_endpoints_are_loopback_unless_allowed() -> None:
    assert parse_endpoint('127.0.0.1:47001') == ('127.0.0.1', 47001)
    assert parse_endpoint('127.5.0.1:0') == ('127.5.0.1', 0)
    for bad in ('localhost:1', '127.0.0.1', '127.0.0.1:70000', '[::1]:5', '1.2.3:4'):
        with pytest.raises(ConfigError):
            parse_endpoint(bad)
    with pytest.raises(ConfigError, match='not loopback'):
        parse_endpoint('0.0.0.0:47001')
    assert parse_endpoint('10.0.0.2:5', allow_non_loopback=True) == ('10.0.0.2', 5)


def test_pure_modules_do_not_import_rclpy() -> None:
    code = ('import sys, auv_bridge.protocol, auv_bridge.security, auv_bridge.watchdog, '
            'auv_bridge.emulator, auv_bridge.bridge_params; '
            'sys.exit(1 if "rclpy" in sys.modules else 0)')
    assert subprocess.run([PYTHON, '-c', code], env=ros_environment(), timeout=60,
                          check=False).returncode == 0
