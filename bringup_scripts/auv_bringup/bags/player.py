"""``auv-play BAG [--rate R] [--topics ...] [--loop]``: republish a bag's messages on their topics.

Each message's recorded CDR bytes are published unchanged (``Publisher.publish(bytes)``, which
rclpy Jazzy sends with ``publish_raw``) on a publisher of the real message type, at the
recorded log-time spacing divided by ``--rate`` (0: as fast as possible). Per topic the order
is the bag's; across topics DDS gives no ordering guarantee. Latched topics (offered
transient-local, e.g. /sim/mines_truth) are republished transient-local.
"""
from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import ConnectionExtRosbag2, QosDurability, QosReliability

from auv_bringup.bags.bag_io import open_bag
from auv_bringup.bags.recorder import message_class
from auv_bringup.errors import BagError, BringupError
from auv_common.qos import LATCHED_DEPTH
from auv_common.ros.typed import destroy_node, qos_profile, try_shutdown

__all__ = ['Player', 'main']


def _qos(offered: Sequence[Any], depth: int) -> QoSProfile:
    latched = any(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    best_effort = bool(offered) and all(q.reliability == QosReliability.BEST_EFFORT
                                        for q in offered)
    return qos_profile(history=HistoryPolicy.KEEP_LAST, depth=LATCHED_DEPTH if latched else depth,
                       reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
                       else ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


class Player:
    """Publishes the messages of one bag from ``node`` (no executor needed).

    Args:
        node: Node that owns the publishers.
        bag_path: Bag directory or storage file (an unfinished bag is repaired first).
        topics: Only these topics (default all whose message type imports).
        depth: Publisher history depth of volatile topics (deep, so that a fast replay does
            not overwrite samples a subscriber has not acknowledged).
    """

    def __init__(self, node: Node, bag_path: str | Path, *, topics: Sequence[str] | None = None,
                 depth: int = 1000) -> None:
        self.node = node
        self.bag_path = Path(bag_path)
        self.publishers: dict[str, Any] = {}
        self.skipped: dict[str, str] = {}
        with open_bag(self.bag_path) as (reader, _):
            for conn in reader.connections:
                if (topics and conn.topic not in topics) or conn.topic in self.publishers:
                    continue
                try:
                    cls = message_class(conn.msgtype)
                except (ImportError, AttributeError, ValueError) as err:
                    self.skipped[conn.topic] = f'{conn.msgtype}: {err}'
                    continue
                offered = (conn.ext.offered_qos_profiles
                           if isinstance(conn.ext, ConnectionExtRosbag2) else [])
                self.publishers[conn.topic] = node.create_publisher(
                    cls, conn.topic, _qos(offered, depth))
        if missing := sorted(set(topics or ()) - set(self.publishers)):
            raise BagError(f'auv-play: topics not playable from {bag_path}: {missing}')
        self.counts = dict.fromkeys(self.publishers, 0)

    def wait_matched(self, count: int, timeout_s: float, stop: threading.Event) -> bool:
        """Wait until every publisher has ``count`` matched subscriptions (False on timeout)."""
        deadline = time.monotonic() + timeout_s
        while not all(p.get_subscription_count() >= count for p in self.publishers.values()):
            if time.monotonic() > deadline or stop.wait(0.02):
                return False
        return True

    def play(self, *, rate: float = 1.0, stop: threading.Event | None = None) -> int:
        """Publish the bag once at ``rate`` (0: as fast as possible); messages published."""
        if not rate >= 0.0:
            raise BringupError(f'auv-play: rate must be >= 0, got {rate}')
        stop = stop or threading.Event()
        sent = 0
        with open_bag(self.bag_path) as (reader, _):
            conns = [c for c in reader.connections if c.topic in self.publishers]
            t_wall0 = time.monotonic()
            t_bag0: int | None = None
            for conn, t_log, data in reader.messages(connections=conns):
                if t_bag0 is None:
                    t_bag0 = t_log
                if rate > 0.0:
                    wait = t_wall0 + (t_log - t_bag0) * 1e-9 / rate - time.monotonic()
                    if wait > 0.0 and stop.wait(wait):
                        break
                if stop.is_set():
                    break
                self.publishers[conn.topic].publish(bytes(data))
                self.counts[conn.topic] += 1
                sent += 1
        return sent


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog='auv-play', description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='examples:\n  auv-play out/V-5/bag                 # at the simulated speed\n'
               '  auv-play out/V-5/bag --rate 10 --topics /tf /viz/path /auv/odometry')
    ap.add_argument('bag', type=Path, help='bag directory (or its .mcap/.db3 file)')
    ap.add_argument('--rate', type=float, default=1.0,
                    help='speed factor on the log time (default 1: a lockstep bag replays at '
                         'simulated speed); 0 = as fast as possible')
    ap.add_argument('--topics', nargs='+', metavar='TOPIC', help='only these topics')
    ap.add_argument('--loop', action='store_true', help='repeat until interrupted')
    ap.add_argument('--wait-matched', type=int, default=0, metavar='N',
                    help='wait until every publisher has N subscribers before playing')
    ap.add_argument('--wait-timeout', type=float, default=10.0, metavar='S',
                    help='give up --wait-matched after S seconds (default 10; exit 2)')
    ap.add_argument('--wait-stdin', action='store_true',
                    help="after 'player ready', wait for a line on stdin (a launcher or test "
                         'starts playing once its subscribers have matched)')
    ap.add_argument('--start-delay', type=float, default=0.5, metavar='S',
                    help='pause after creating publishers (discovery) [s]')
    ap.add_argument('--linger', type=float, default=1.0, metavar='S',
                    help='keep the publishers alive after the last message [s]')
    return ap.parse_args(argv)


def _wait_stdin(stop: threading.Event) -> None:
    """Until a line arrives on stdin (or ``stop``)."""
    go = threading.Event()

    def read_line() -> None:
        sys.stdin.readline()
        go.set()
    threading.Thread(target=read_line, daemon=True).start()
    while not (go.wait(0.05) or stop.is_set()):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``auv-play``; returns the exit code."""
    args = _parse(argv)
    stop = threading.Event()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    node = Node('auv_player')
    code = 0
    try:
        player = Player(node, args.bag, topics=args.topics)
        print(f'player ready: {len(player.publishers)} topics', flush=True)
        if player.skipped:
            print(f'auv-play: skipped (type not importable): {player.skipped}', file=sys.stderr)
        if args.wait_stdin:
            _wait_stdin(stop)
        if args.wait_matched and not player.wait_matched(args.wait_matched, args.wait_timeout,
                                                         stop):
            raise BagError(f'auv-play: fewer than {args.wait_matched} subscribers matched in '
                           f'{args.wait_timeout} s')
        stop.wait(args.start_delay)
        while not stop.is_set():
            player.play(rate=args.rate, stop=stop)
            if not args.loop:
                break
        stop.wait(args.linger)
        per = ' '.join(f'{t}={n}' for t, n in player.counts.items())
        print(f'played {sum(player.counts.values())} messages: {per}', flush=True)
    except (BringupError, OSError) as err:
        print(f'auv-play: error: {err}', file=sys.stderr)
        code = 2
    finally:
        destroy_node(node)
        try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
