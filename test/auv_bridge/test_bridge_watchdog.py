"""CommandAgeMonitor (pure): expiry, trips, reaction bound with a periodic checker."""
from __future__ import annotations

import math

import pytest

from auv_bridge.errors import ConfigError
from auv_bridge.watchdog import CommandAgeMonitor


def test_expired_before_first_command_without_a_trip() -> None:
    wd = CommandAgeMonitor(0.5)
    assert wd.expired(0.0) and wd.expired(100.0)
    assert wd.trips == 0 and wd.last_reaction_s is None and wd.age_s(3.0) == math.inf


def test_trip_is_counted_once_per_loss() -> None:
    wd = CommandAgeMonitor(0.5)
    wd.feed(1.0)
    assert not wd.expired(1.5)  # exactly the timeout is still fresh
    assert wd.expired(1.6) and wd.expired(2.0)
    assert wd.trips == 1 and wd.last_reaction_s == pytest.approx(0.6, abs=1e-12)
    wd.feed(3.0)
    assert not wd.tripped and not wd.expired(3.1)
    assert wd.expired(4.0) and wd.trips == 2


def test_feed_never_moves_back() -> None:
    wd = CommandAgeMonitor(1.0)
    wd.feed(5.0)
    wd.feed(2.0)  # a late callback with an older time must not shorten the age
    assert wd.last_feed_s == 5.0 and not wd.expired(5.9)


@pytest.mark.parametrize('period_s', [0.01, 0.05, 0.1, 0.3])
def test_reaction_within_timeout_plus_one_period(period_s: float) -> None:
    # A checker at a fixed period reacts to a loss after more than the timeout and at most
    # one period later, whatever the phase of the last command (1e-9: float time sums).
    timeout_s = 0.5
    for phase in (0.0, 0.123, 0.5 * period_s, 0.999 * period_s):
        wd = CommandAgeMonitor(timeout_s)
        t_last = 10.0 + phase
        wd.feed(t_last)
        k = math.floor(t_last / period_s) + 1
        while not wd.expired(k * period_s):
            k += 1
        reaction = k * period_s - t_last
        assert timeout_s < reaction <= timeout_s + period_s + 1e-9
        assert wd.last_reaction_s == pytest.approx(reaction, abs=1e-12)


@pytest.mark.parametrize('bad', [0.0, -1.0, math.nan, math.inf])
def test_bad_timeout_is_refused(bad: float) -> None:
    with pytest.raises(ConfigError, match='timeout_s'):
        CommandAgeMonitor(bad)
