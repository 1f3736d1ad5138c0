"""Stamps: builtin_interfaces/Time <-> integer nanoseconds, the graph's time at a node, and
the bounded cache lockstep nodes join their inputs in."""
from __future__ import annotations

from collections import OrderedDict
from typing import Generic, TypeVar, cast

from builtin_interfaces.msg import Time
from rclpy.node import Node

__all__ = ['stamp_to_ns', 'ns_to_stamp', 'graph_stamp', 'graph_time_ns', 'set_graph_time_ns',
           'StampCache']

_T = TypeVar('_T')
_GRAPH_TIME = 'graph_time_ns'  # the attribute a lockstep node sets


def stamp_to_ns(stamp: Time) -> int:
    """builtin_interfaces/Time to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds to builtin_interfaces/Time."""
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def graph_stamp(node: Node) -> Time:
    """The graph's time at ``node``: its lockstep step stamp, else its clock.

    A lockstep node (no timers, no use_sim_time) sets ``node.graph_time_ns`` to the stamp of
    the step it is in; other nodes use their clock (which follows /clock under use_sim_time).
    Diagnostics are stamped with it, so they share the clock of every other message.
    """
    ns = graph_time_ns(node)
    if ns is not None:
        return ns_to_stamp(int(ns))
    return cast(Time, node.get_clock().now().to_msg())


def graph_time_ns(node: Node) -> int | None:
    """``node.graph_time_ns`` (the lockstep step it is in) or None."""
    ns = getattr(node, _GRAPH_TIME, None)
    return None if ns is None else int(ns)


def set_graph_time_ns(node: Node, ns: int) -> None:
    """Set ``node.graph_time_ns``: the stamp of the lockstep step the node is in."""
    setattr(node, _GRAPH_TIME, ns)


class StampCache(Generic[_T]):
    """Latest messages keyed by stamp (ns), bounded; lockstep nodes join inputs by stamp."""

    def __init__(self, size: int = 32) -> None:
        self._items: OrderedDict[int, _T] = OrderedDict()
        self._size = size

    def put(self, stamp_ns: int, item: _T) -> None:
        """Store ``item`` for ``stamp_ns``, dropping the oldest past the size."""
        self._items[stamp_ns] = item
        self._items.move_to_end(stamp_ns)
        while len(self._items) > self._size:
            self._items.popitem(last=False)

    def get(self, stamp_ns: int) -> _T | None:
        """The item for ``stamp_ns`` or None."""
        return self._items.get(stamp_ns)

    def latest(self) -> tuple[int, _T] | None:
        """The most recently stored (stamp, item) or None."""
        if not self._items:
            return None
        key = next(reversed(self._items))
        return key, self._items[key]
