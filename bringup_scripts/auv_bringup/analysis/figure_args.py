"""Command-line options shared by auv-mission, auv-sim and auv-analyze (no heavy imports)."""
from __future__ import annotations

import argparse

__all__ = ['add_figure_arguments']


def add_figure_arguments(ap: argparse.ArgumentParser) -> None:
    """``--units m|ft`` and ``--format png|svg|pdf`` of the figures."""
    ap.add_argument('--units', choices=['m', 'ft'], default='m',
                    help='figure length units (default m; ft as in the thesis)')
    ap.add_argument('--format', choices=['png', 'svg', 'pdf'], default='png',
                    help='figure file format (default png)')
