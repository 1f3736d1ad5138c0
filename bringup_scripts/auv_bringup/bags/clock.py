"""Log time of recorded messages on the graph's clock (pure: no ROS, no rosbags).

The graph clock is the latest stamp of a clock topic (``/clock``, odometry). A message's log
time is its own header stamp; a message without one, or stamped more than ``tolerance_ns``
away from the graph clock (a rogue stamp, a zero stamp — the latched truth — in a real-time
run, a wall-clock stamp in lockstep) is logged at the graph clock. Messages that come before
the first clock stamp are held (at most ``pending_max``) and placed by the same rule at it, so
a replay following log time does not start with a gap.
"""
from __future__ import annotations

from typing import Any

__all__ = ['PENDING_MAX', 'STAMP_TOLERANCE_NS', 'GraphClock', 'cdr_stamp_ns']

#: A stamp farther than this from the graph clock is logged at the graph clock [ns].
STAMP_TOLERANCE_NS = 10_000_000_000
#: Messages held before the first graph-clock stamp (beyond: logged at their receive time).
PENDING_MAX = 10_000


def cdr_stamp_ns(data: bytes) -> int | None:
    """The first field's ``builtin_interfaces/Time`` of a CDR message (a Header's stamp, a
    Clock's clock): right after the 4-byte encapsulation header. None if too short/negative."""
    if len(data) < 12:
        return None
    ns = int.from_bytes(data[4:8], 'little', signed=True) * 1_000_000_000 + \
        int.from_bytes(data[8:12], 'little')
    return ns if ns >= 0 else None


class GraphClock:
    """Places messages on the graph's clock (see the module docstring).

    Args:
        tolerance_ns: Largest accepted distance of a stamp from the graph clock.
        pending_max: Messages held before the clock starts.
    """

    def __init__(self, *, tolerance_ns: int = STAMP_TOLERANCE_NS,
                 pending_max: int = PENDING_MAX) -> None:
        self.tolerance_ns = tolerance_ns
        self.pending_max = pending_max
        self.now_ns: int | None = None
        self.restamped = 0  # messages logged at the graph clock instead of their own stamp
        self._held: list[tuple[Any, int | None]] = []

    def place(self, item: Any, *, stamp_ns: int | None, is_clock: bool,
              wall_ns: int) -> list[tuple[Any, int]]:
        """(item, log time) pairs to write now, in order (held items first)."""
        out: list[tuple[Any, int]] = []
        if is_clock and stamp_ns is not None:
            self.now_ns = max(stamp_ns, self.now_ns or 0)
            out = [(held, self._at(stamp)) for held, stamp in self._held]
            self._held = []
        elif self.now_ns is not None:
            return [(item, self._at(stamp_ns))]
        if self.now_ns is None:
            if len(self._held) < self.pending_max:
                self._held.append((item, stamp_ns))
                return out
            return [*out, (item, stamp_ns if stamp_ns is not None else wall_ns)]
        return [*out, (item, stamp_ns if stamp_ns is not None else self.now_ns)]

    def _at(self, stamp_ns: int | None) -> int:
        """``stamp_ns`` if it is near the graph clock, else the graph clock (counted)."""
        assert self.now_ns is not None
        if stamp_ns is not None and abs(stamp_ns - self.now_ns) <= self.tolerance_ns:
            return stamp_ns
        self.restamped += stamp_ns is not None
        return self.now_ns

    def drain(self) -> list[tuple[Any, int]]:
        """Held items at their own stamps (or 0): the clock never started."""
        held, self._held = self._held, []
        return [(item, stamp or 0) for item, stamp in held]
