"""Key file, HMAC sealing and the receiver's replay / order / staleness checks (security.py)."""
from __future__ import annotations

import random
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_bridge.errors import KeyFileError, ProtocolError, SecurityError
from auv_bridge.protocol import CommandMessage, MessageKind, StateMessage
from auv_bridge.security import (KeyFileWarning, Receiver, Sender, keygen_main, load_key,
                                 write_key_file)
from test.support.fuzz_report import tried
from test.support.bridge import make_key

KEY = b'k' * 32
PEER = ('127.0.0.1', 47001)
FUZZED = {'receiver': 0}


def state(t_ns: int, x_m: float = 1.0) -> StateMessage:
    return StateMessage(0, t_ns, 1.0, 0.0, 0.0, 0.5, x_m, 2.0)


def receiver(**kw: object) -> Receiver:
    return Receiver(KEY, expect=MessageKind.STATE, peer=PEER, **kw)  # type: ignore[arg-type]


def test_key_file_checks(tmp_path: Path) -> None:
    good = make_key(tmp_path / 'good', b'x' * 16)
    assert load_key(good) == b'x' * 16  # the trailing LF is not part of the key
    short = make_key(tmp_path / 'short', b'x' * 15)
    with pytest.raises(KeyFileError, match='at least 16'):
        load_key(short)
    with pytest.raises(KeyFileError, match='empty'):
        load_key(make_key(tmp_path / 'empty', b''))
    with pytest.raises(KeyFileError, match='No such file'):
        load_key(tmp_path / 'missing')
    with pytest.raises(KeyFileError, match='not a regular file'):
        load_key(tmp_path)
    big = make_key(tmp_path / 'big', b'x' * 5000)
    with pytest.raises(KeyFileError, match='at most 4096'):
        load_key(big)
    good.chmod(0o644)
    with pytest.raises(KeyFileError, match=r'others may read.*chmod 600'):
        load_key(good)
    with pytest.warns(KeyFileWarning, match='others may read'):
        assert load_key(good, allow_world_readable=True) == b'x' * 16
    good.chmod(0o640)
    with pytest.warns(KeyFileWarning, match='group may read'):
        load_key(good)


def test_keygen_writes_a_private_random_key(tmp_path: Path) -> None:
    path = tmp_path / 'key'
    assert keygen_main([str(path)]) == 0
    assert path.stat().st_mode & 0o777 == 0o600
    key = load_key(path)
    assert re.fullmatch(rb'[0-9a-f]{64}', key)  # 32 random bytes as lowercase hex
    assert keygen_main([str(tmp_path / 'other')]) == 0
    assert load_key(tmp_path / 'other') != key  # random: equal with probability 2**-256
    with pytest.raises(FileExistsError):
        write_key_file(path)  # never overwrites an existing key
    with pytest.raises(SystemExit):
        keygen_main([str(path)])


def test_valid_datagrams_are_accepted_in_order() -> None:
    tx, rx = Sender(KEY, seq0=10), receiver()
    for k in range(3):
        msg = rx.accept(tx.seal(state(k * 100)), PEER)
        assert isinstance(msg, StateMessage) and (msg.seq, msg.t_ns) == (10 + k, k * 100)
    assert rx.counters['accepted'] == 3 and rx.rejected == 0


def test_every_rejection_is_counted_and_changes_nothing() -> None:
    tx, rx = Sender(KEY, seq0=100), receiver()
    first = tx.seal(state(1000))
    rx.accept(first, PEER)
    cases = [
        (Sender(b'w' * 32, seq0=500).seal(state(2000)), PEER, 'unauthenticated'),
        (first.replace(b' 1.0 2.0 ', b' 1.5 2.0 '), PEER, 'unauthenticated'),  # tampered
        (first, PEER, 'replayed'),
        (Sender(KEY, seq0=50).seal(state(2000)), PEER, 'replayed'),  # below the window
        (tx.seal(state(999)), PEER, 'stale'),  # seq 101, stamp went back
        (Sender(KEY, seq0=200).seal(CommandMessage(0, 3000, 1.0, 0.0, 0.0)), PEER,
         'wrong_kind'),
        (tx.seal(state(3000)), ('127.0.0.1', 9), 'wrong_source'),
        (b'AUV1 STATE garbage\n', PEER, 'malformed'),
    ]
    for data, source, reason in cases:
        before = (rx.last_seq, rx.last_t_ns)
        with pytest.raises((SecurityError, ProtocolError)) as info:
            rx.accept(data, source)
        if reason != 'malformed':
            assert info.value.reason == reason  # type: ignore[union-attr]
        assert (rx.last_seq, rx.last_t_ns) == before
    assert rx.counters == {'accepted': 1, 'missing': 0, 'resyncs': 0, 'malformed': 1,
                           'wrong_source': 1, 'unauthenticated': 2, 'wrong_kind': 1,
                           'replayed': 2, 'out_of_order': 0, 'stale': 1}


def test_out_of_order_gaps_and_backstep_tolerance() -> None:
    tx, rx = Sender(KEY, seq0=1), receiver()
    d1, d2, d3 = (tx.seal(state(t)) for t in (10, 20, 30))
    rx.accept(d1, PEER)
    rx.accept(d3, PEER)  # d2 lost or late
    assert rx.counters['missing'] == 1
    with pytest.raises(SecurityError, match='out_of_order'):
        rx.accept(d2, PEER)
    with pytest.raises(SecurityError, match='replayed'):
        rx.accept(d3, PEER)
    # equal stamps are fine (the lockstep re-send); back by <= max_backstep_ns too
    rx.accept(tx.seal(state(30)), PEER)
    tolerant = receiver(max_backstep_ns=5)
    tolerant.accept(tx.seal(state(100)), PEER)
    tolerant.accept(tx.seal(state(95)), PEER)
    with pytest.raises(SecurityError, match='stale'):
        tolerant.accept(tx.seal(state(94)), PEER)
    unchecked = receiver(max_backstep_ns=None)
    unchecked.accept(tx.seal(state(100)), PEER)
    unchecked.accept(tx.seal(state(0)), PEER)
    # a restarted sender (seq0 from the wall clock) resynchronises without a huge 'missing'
    unchecked.accept(Sender(KEY).seal(state(200)), PEER)
    assert unchecked.counters['resyncs'] == 1 and unchecked.counters['missing'] == 0


def _never_accepted(rx: Receiver, data: bytes, original: bytes) -> None:
    FUZZED['receiver'] += 1
    tried('auv_bridge Receiver.accept')
    try:
        rx.accept(data, PEER)
    except (ProtocolError, SecurityError):
        return
    raise AssertionError(f'accepted a datagram without a valid HMAC: {data!r} '
                         f'(original {original!r})')


@settings(max_examples=1500, deadline=None)
@given(st.binary(max_size=600))
def test_fuzz_receiver_random_bytes(data: bytes) -> None:
    _never_accepted(receiver(), data, b'')


@settings(max_examples=600, deadline=None)
@given(st.integers(0, 10**6), st.floats(-1e6, 1e6),
       st.lists(st.tuples(st.integers(0, 300), st.integers(0, 255)), min_size=1, max_size=4))
def test_fuzz_receiver_mutations_of_signed_datagrams(
        t_ns: int, x_m: float, edits: list[tuple[int, int]]) -> None:
    original = Sender(KEY, seq0=7).seal(state(t_ns, x_m))
    data = bytearray(original)
    for pos, value in edits:
        data[pos % len(data)] = value
    if bytes(data) != original:  # any change at all must be refused (fresh receiver)
        _never_accepted(receiver(), bytes(data), original)


def test_fuzz_receiver_seeded_and_report_count(record_property: pytest.RecordProperty) -> None:
    rng = random.Random(42)
    tx = Sender(KEY, seq0=1)
    originals = [tx.seal(state(10**8 * k, 0.1 * k)) for k in range(20)]
    rx = receiver()
    n_tried = 0
    for _ in range(20_000):
        original = rng.choice(originals)
        data = bytearray(original)
        for _ in range(rng.randint(1, 3)):
            pos = rng.randrange(len(data))
            if rng.random() < 0.5:
                data[pos] = rng.randrange(256)
            else:
                data[pos] ^= 1 << rng.randrange(8)
        if bytes(data) != original:
            _never_accepted(rx, bytes(data), original)
            n_tried += 1
    print(f'fuzzed {FUZZED["receiver"]} datagrams through Receiver.accept, none accepted')
    record_property('fuzzed_receiver_datagrams', FUZZED['receiver'])
    assert rx.counters['accepted'] == 0 and rx.rejected == n_tried > 19_000
