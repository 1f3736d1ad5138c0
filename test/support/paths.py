"""Where things are: the repository root and the test data (one definition for every test)."""
from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / 'test' / 'data'
SCENARIOS = REPO / 'scenarios'
