"""Counts of fuzzed / bad inputs tried, printed in pytest's terminal summary."""
from __future__ import annotations

from collections import Counter

COUNTS: Counter[str] = Counter()


def tried(kind: str, n: int = 1) -> None:
    """Record that ``n`` inputs of ``kind`` were tried."""
    COUNTS[kind] += n
