"""GraphClock: the recorder's log time on the graph's clock (pure, no DDS)."""
from __future__ import annotations

from auv_bringup.bags.clock import GraphClock, cdr_stamp_ns

WALL = 1_700_000_000_000_000_000  # a wall-clock receive time


def test_messages_before_the_clock_are_held_and_released_at_its_first_stamp():
    clock = GraphClock()
    assert clock.place('truth', stamp_ns=0, is_clock=False, wall_ns=WALL) == []
    assert clock.place('diag', stamp_ns=WALL, is_clock=False, wall_ns=WALL) == []
    # step 0 of a lockstep run is stamped 0: a clock stamp, not "unstamped"
    assert clock.place('odom0', stamp_ns=0, is_clock=True, wall_ns=WALL) == [
        ('truth', 0), ('diag', 0), ('odom0', 0)]
    assert clock.place('ref0', stamp_ns=0, is_clock=False, wall_ns=WALL) == [('ref0', 0)]
    clock.place('odom1', stamp_ns=100_000_000, is_clock=True, wall_ns=WALL)
    # a step-0 message delivered after odometry 1 keeps its stamp 0 (DDS does not order topics)
    assert clock.place('det0', stamp_ns=0, is_clock=False, wall_ns=WALL) == [('det0', 0)]
    assert clock.restamped == 1  # the held wall-clock diagnostic


def test_stamps_are_log_times_and_rogue_or_missing_ones_take_the_graph_clock():
    clock = GraphClock()
    clock.place('odom', stamp_ns=500_000_000, is_clock=True, wall_ns=WALL)
    assert clock.place('cmd', stamp_ns=400_000_000, is_clock=False, wall_ns=WALL) == [
        ('cmd', 400_000_000)]  # its own stamp, even if older than the clock
    assert clock.place('rogue', stamp_ns=1000 * 10**9, is_clock=False, wall_ns=WALL) == [
        ('rogue', 500_000_000)]  # 1000 s ahead: at the graph clock, counted
    assert clock.place('truth', stamp_ns=0, is_clock=False, wall_ns=WALL) == [
        ('truth', 0)]  # 0.5 s from the clock: a stamp like any other
    assert clock.place('wall', stamp_ns=WALL, is_clock=False, wall_ns=WALL) == [
        ('wall', 500_000_000)]
    assert clock.place('none', stamp_ns=None, is_clock=False, wall_ns=WALL) == [
        ('none', 500_000_000)]
    assert clock.restamped == 2  # rogue and wall; 'none' had no stamp to replace
    # the clock never goes back (a lockstep resend of an older step)
    clock.place('old', stamp_ns=100_000_000, is_clock=True, wall_ns=WALL)
    assert clock.now_ns == 500_000_000


def test_without_a_clock_the_held_messages_keep_their_stamps_and_overflow_is_not_lost():
    clock = GraphClock(pending_max=2)
    clock.place('a', stamp_ns=7, is_clock=False, wall_ns=WALL)
    clock.place('b', stamp_ns=None, is_clock=False, wall_ns=WALL)
    assert clock.place('c', stamp_ns=None, is_clock=False, wall_ns=WALL) == [('c', WALL)]
    assert clock.drain() == [('a', 7), ('b', 0)]


def test_cdr_stamp_is_the_first_time_field():
    data = bytes(4) + (3).to_bytes(4, 'little') + (250).to_bytes(4, 'little') + b'xxxx'
    assert cdr_stamp_ns(data) == 3_000_000_250
    assert cdr_stamp_ns(bytes(8)) is None
    assert cdr_stamp_ns(bytes(4) + (-1).to_bytes(4, 'little', signed=True) + bytes(4)) is None
