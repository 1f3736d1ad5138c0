"""Repair of a bag whose recorder was killed (no ROS; the MCAP part needs only rosbags).

rosbags writes an MCAP's summary and footer only at close, and commits sqlite3 only at close
(the recorder flushes chunks / commits every flush period). The repairs work on copies:

- MCAP: every complete top-level record is kept; chunks are decompressed (zstd/lz4 through
  rosbags); schemas, channels and messages are written out unchunked, the messages sorted by
  log time (stable), then DataEnd and a Footer without summary. rosbags reads such a file by a
  linear scan, which requires log-time order: the recorder's log time is the graph clock, and
  messages of different topics arrive out of stamp order.
- sqlite3: the .db3 and its hot journal are copied and sqlite rolls the unfinished
  transaction back.
"""
from __future__ import annotations

import shutil
import sqlite3
from collections.abc import Iterator
from pathlib import Path

from auv_bringup.errors import BagError

__all__ = ['repair_mcap', 'repair_sqlite']

_MCAP_MAGIC = b'\x89MCAP0\r\n'
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06


def _records(data: memoryview, pos: int) -> Iterator[tuple[int, memoryview]]:
    """(opcode, body) of the complete records from ``pos``; stops at a footer, an unknown
    opcode or a record cut short."""
    while pos + 9 <= len(data):
        op = data[pos]
        size = int.from_bytes(data[pos + 1:pos + 9], 'little')
        if not 0x01 <= op <= 0x0E or op == _FOOTER or pos + 9 + size > len(data):
            return
        yield op, data[pos + 9:pos + 9 + size]
        pos += 9 + size


def _chunk_records(body: memoryview) -> Iterator[tuple[int, memoryview]]:
    from rosbags.rosbag2.storage_mcap import decompress
    size = int.from_bytes(body[16:24], 'little')
    crc = int.from_bytes(body[24:28], 'little')
    n = int.from_bytes(body[28:32], 'little')
    compression = bytes(body[32:32 + n]).decode()
    length = int.from_bytes(body[32 + n:40 + n], 'little')
    raw = decompress(bytes(body[40 + n:40 + n + length]), compression, size, crc)
    yield from _records(memoryview(raw), 0)


def _record(op: int, body: memoryview | bytes) -> bytes:
    return bytes([op]) + len(body).to_bytes(8, 'little') + bytes(body)


def repair_mcap(src: Path, dst: Path) -> None:
    """Write the complete records of an unfinished MCAP ``src`` to ``dst``, log-time sorted."""
    data = memoryview(src.read_bytes())
    if bytes(data[:8]) != _MCAP_MAGIC:
        raise BagError(f'{src}: not an MCAP file (bad magic)')
    head: list[bytes] = []
    seen: set[bytes] = set()
    messages: list[tuple[int, int, bytes]] = []
    for op, body in _records(data, 8):
        inner = _chunk_records(body) if op == _CHUNK else iter([(op, body)])
        for iop, ibody in inner:
            if iop == _MESSAGE:
                log_ns = int.from_bytes(ibody[6:14], 'little')
                messages.append((log_ns, len(messages), _record(iop, ibody)))
            elif iop in (_HEADER, _SCHEMA, _CHANNEL):
                rec = _record(iop, ibody)
                if rec not in seen:
                    seen.add(rec)
                    head.append(rec)
    messages.sort()
    with dst.open('wb') as out:
        out.write(_MCAP_MAGIC)
        for rec in head:
            out.write(rec)
        for _, _, rec in messages:
            out.write(rec)
        out.write(_record(0x0F, bytes(4)))  # DataEnd, crc 0
        out.write(_record(_FOOTER, bytes(20)) + _MCAP_MAGIC)  # no summary


def repair_sqlite(src: Path, dst: Path) -> None:
    """Copy an unfinished .db3 (+ its hot journal) and let sqlite roll back what is uncommitted."""
    shutil.copyfile(src, dst)
    journal = src.with_name(src.name + '-journal')
    if journal.exists():
        shutil.copyfile(journal, dst.with_name(dst.name + '-journal'))
    try:
        with sqlite3.connect(dst) as conn:
            conn.execute('SELECT count(*) FROM messages').fetchone()
    except sqlite3.DatabaseError as err:
        raise BagError(f'{src}: unrecoverable sqlite3 bag ({err})') from None
