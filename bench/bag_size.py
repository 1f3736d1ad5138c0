"""Size of a mission bag with and without zstd chunks and the derived TF / markers / path.

``python bench/bag_size.py BAG`` rewrites BAG (an MCAP bag written by auv-record) four ways with
the recorder's writer settings (same messages, same log times, 1 MiB chunks) and prints the
sizes. No ROS needed.
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer

from auv_bringup.bags.viz import VIZ_TOPICS


def rewrite(src: Path, dst: Path, *, compress: bool, viz: bool) -> int:
    """Copy ``src`` into a new MCAP bag ``dst``; its storage file's size in bytes."""
    with Reader(src) as reader:
        writer = Writer(dst, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
        if compress:
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        with writer:
            conns = {}
            for c in reader.connections:
                if viz or c.topic not in VIZ_TOPICS:
                    conns[c.id] = writer.add_connection(
                        c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
                        offered_qos_profiles=c.ext.offered_qos_profiles)
            for c, t, data in reader.messages():
                if c.id in conns:
                    writer.write(conns[c.id], t, data)
    return next(dst.glob('*.mcap')).stat().st_size


def main() -> None:
    src = Path(sys.argv[1])
    with tempfile.TemporaryDirectory() as tmp:
        for compress in (False, True):
            for viz in (False, True):
                size = rewrite(src, Path(tmp) / f'{compress}{viz}', compress=compress, viz=viz)
                print(f'{"zstd" if compress else "none":4s} chunks, '
                      f'{"with" if viz else "without":7s} TF/markers/path: {size / 1e6:6.2f} MB')


if __name__ == '__main__':
    main()
