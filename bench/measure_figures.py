"""Remeasure the figures of docs/figures.yaml that name a `metric` of metrics.json.

    .venv/bin/python bench/measure_figures.py [KEY ...]

Runs each such figure's command once (all of them, or those of the KEYs), reads the run's
`OUT/metrics.json`, scales (m, ft, %) and rounds the metric to the figure's `digits`, and
stores the new value and today's date in docs/figures.yaml; then
`python tools/render_figures.py --write` puts them into the pages.
"""
from __future__ import annotations

import datetime
import importlib.util
import json
import math
import re
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location('render_figures',
                                               ROOT / 'tools' / 'render_figures.py')
assert _spec is not None
assert _spec.loader is not None
rf = importlib.util.module_from_spec(_spec)
sys.modules['render_figures'] = rf
_spec.loader.exec_module(rf)


def measure(keys: list[str], root: Path = ROOT) -> dict[str, str]:
    """Rerun the commands of the figures with a `metric` (all, or those of `keys`), read each
    run's `metrics.json`, and store the new values and today's date in figures.yaml."""
    path = root / 'docs' / 'figures.yaml'
    runs: dict[str, dict[str, Any]] = {}
    new: dict[str, str] = {}
    sources: set[str] = set()
    for fig in rf.load(path).values():
        if not fig.metric or (keys and fig.key not in keys):
            continue
        if fig.command not in runs:
            argv = shlex.split(fig.command)
            print(f'$ {fig.command}', flush=True)
            subprocess.run(argv, cwd=root, check=True, stdout=subprocess.DEVNULL)
            out = root / argv[argv.index('--out') + 1] / 'metrics.json'
            runs[fig.command] = json.loads(out.read_text())
        sources.add(fig.source)
        raw = runs[fig.command][fig.metric]
        if isinstance(raw, str):
            new[fig.key] = raw
        elif isinstance(raw, (int, float)) and math.isfinite(raw):
            new[fig.key] = f'{float(raw) * rf.SCALES[fig.scale]:.{fig.digits}f}'
        else:
            raise ValueError(f'{fig.key}: {fig.metric} is {raw!r}')
    text = path.read_text()
    for key, value in new.items():
        text = re.sub(rf"^(  {re.escape(key)}: \{{value: )'[^']*'", rf"\g<1>'{value}'", text,
                      count=1, flags=re.MULTILINE)
    today = datetime.datetime.now(datetime.UTC).date().isoformat()
    for source in sources - {''}:
        text = re.sub(rf'^(  {re.escape(source)}: {{command: .*, date: )[^}}]+', rf'\g<1>{today}',
                      text, flags=re.MULTILINE)
    path.write_text(text)
    return new



if __name__ == '__main__':
    for key, value in measure(sys.argv[1:]).items():
        print(f'{key} = {value}')
