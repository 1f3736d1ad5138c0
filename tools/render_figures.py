"""Measured figures of the docs: `docs/figures.yaml` and markers in the pages.

A page quotes a figure as `<!-- fig:KEY -->VALUE<!-- /fig -->` (a table: markers on lines of
their own). The file holds each figure's value and unit, and the command that measured it and
the date, per figure or from a shared `source` (whose command may hold the figure's `{run}`).
`--check` (default) exits 1 when a page disagrees; `--write` rewrites the marked values;
`--list` prints the figures. `bench/measure_figures.py` reruns the figures that name a `metric`
of metrics.json. Standard library and PyYAML only.
"""
from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
MARKER = re.compile(r'<!-- fig:([A-Za-z0-9_.-]+) -->(.*?)<!-- /fig -->', re.DOTALL)
STRAY = re.compile(r'<!-- /?fig\b')
SCALES = {'m': 1.0, 'ft': 1.0 / 0.3048, '%': 100.0, '1': 1.0}


@dataclass(frozen=True)
class Figure:
    """One measured figure: its quoted text and where it comes from."""

    key: str
    value: str
    unit: str
    command: str
    date: str
    metric: str | None
    scale: str
    digits: int
    source: str


@dataclass(frozen=True)
class Problem:
    """A page that disagrees with figures.yaml."""

    page: str
    line: int
    message: str

    def __str__(self) -> str:
        return f'{self.page}:{self.line}: {self.message}'


def load(path: Path = ROOT / 'docs' / 'figures.yaml') -> dict[str, Figure]:
    """The figures of `path`; every figure needs a value, unit, command and date."""
    data = yaml.safe_load(path.read_text())
    sources: dict[str, dict[str, Any]] = data.get('sources') or {}
    out: dict[str, Figure] = {}
    for key, spec in (data.get('figures') or {}).items():
        src = sources.get(spec['source']) if 'source' in spec else spec
        if src is None:
            raise ValueError(f'{path.name}: {key}: unknown source {spec["source"]!r}')
        missing = [f for f in ('value', 'unit') if f not in spec]
        missing += [f for f in ('command', 'date') if f not in src]
        if missing:
            raise ValueError(f'{path.name}: {key}: missing {missing}')
        unit = str(spec['unit'])
        scale = str(spec.get('scale', unit if unit in SCALES else '1'))
        if scale not in SCALES:
            raise ValueError(f'{path.name}: {key}: scale must be one of {sorted(SCALES)}')
        command = str(src['command']).replace('{run}', str(spec.get('run', '')))
        out[key] = Figure(key, str(spec['value']), unit, command, str(src['date']),
                          spec.get('metric'), scale, int(spec.get('digits', 1)),
                          str(spec.get('source', '')))
    return out


def pages(root: Path = ROOT) -> list[Path]:
    """The pages that may quote figures: README.md and docs/*.md."""
    return [root / 'README.md', *sorted((root / 'docs').glob('*.md'))]


def rendered(value: str, current: str) -> str:
    """The marker content for `value`: a value of several lines sits on lines of its own."""
    if '\n' in value or current.startswith('\n'):
        return '\n' + value.strip('\n') + '\n'
    return value


def check_text(text: str, figures: dict[str, Figure], page: str) -> list[Problem]:
    """Markers naming an unknown key or holding another value, and stray markers."""
    problems = []
    for m in MARKER.finditer(text):
        line = text.count('\n', 0, m.start()) + 1
        fig = figures.get(m.group(1))
        if fig is None:
            problems.append(Problem(page, line, f'unknown figure {m.group(1)!r}'))
        elif m.group(2) != rendered(fig.value, m.group(2)):
            problems.append(Problem(page, line, f'{fig.key} reads {m.group(2)!r}, '
                                                f'figures.yaml has {fig.value!r}'))
    problems += [Problem(page, 0, f'unmatched marker {m.group(0)!r}')
                 for m in STRAY.finditer(MARKER.sub('', text))]
    return problems


def render_text(text: str, figures: dict[str, Figure]) -> str:
    """`text` with every known marker's content replaced by the figure's value."""
    def sub(m: re.Match[str]) -> str:
        fig = figures.get(m.group(1))
        if fig is None:
            return m.group(0)
        return f'<!-- fig:{fig.key} -->{rendered(fig.value, m.group(2))}<!-- /fig -->'
    return MARKER.sub(sub, text)


def used_keys(root: Path = ROOT) -> set[str]:
    """The keys that some page quotes."""
    return {m.group(1) for p in pages(root) for m in MARKER.finditer(p.read_text())}


def check(root: Path = ROOT) -> list[Problem]:
    """The problems of every page."""
    figures = load(root / 'docs' / 'figures.yaml')
    return [p for page in pages(root)
            for p in check_text(page.read_text(), figures, str(page.relative_to(root)))]


def write(root: Path = ROOT) -> list[Path]:
    """Rewrite the marked values of every page; return the pages changed."""
    figures = load(root / 'docs' / 'figures.yaml')
    changed = []
    for page in pages(root):
        text = page.read_text()
        if (new := render_text(text, figures)) != text:
            page.write_text(new)
            changed.append(page)
    return changed


def main(argv: list[str] | None = None) -> int:
    """Command line: --check (default), --write or --list."""
    ap = argparse.ArgumentParser(description=(__doc__ or '').split('\n\n')[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument('--check', action='store_true', help='report pages that disagree')
    mode.add_argument('--write', action='store_true', help='rewrite the marked values')
    mode.add_argument('--list', action='store_true', help='list the figures')
    args = ap.parse_args(argv)
    if args.write:
        for page in write():
            print(f'rewrote {page.relative_to(ROOT)}')
    elif args.list:
        for fig in load().values():
            value = '(table)' if '\n' in fig.value else fig.value
            print(f'{fig.key}: {value} {fig.unit}  [{fig.date}] {fig.command}')
    else:
        for problem in (problems := check()):
            print(problem, file=sys.stderr)
        return 1 if problems else 0
    return 0


if __name__ == '__main__':
    sys.exit(main())
