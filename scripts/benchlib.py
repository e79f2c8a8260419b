"""Shared plumbing of the benchmark scripts: timing, tables, results/bench/*.json."""

from __future__ import annotations

import json
import os
import pathlib
import platform
import statistics
import time
from typing import Any, Callable, Sequence

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / 'results' / 'bench'


def median_time(fn: Callable[[], Any], repeats: int = 5) -> float:
    """Median wall time of fn() over repeats, seconds (one warm-up call first)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def table(title: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A Markdown table of rows under a title."""
    def cell(v: Any) -> str:
        if isinstance(v, float):
            return f'{v:,.0f}' if abs(v) >= 1000 else f'{v:.4g}'
        return str(v)

    lines = [f'### {title}', '', '| ' + ' | '.join(header) + ' |',
             '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(cell(v) for v in row) + ' |' for row in rows]
    return '\n'.join(lines) + '\n'


def cpu_model() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what platform knows.

    Kept with every result: numpy and OpenBLAS pick their kernels by CPU, so floating-point
    sums, and with them a learner's ties, can differ from one CPU to another.
    """
    try:
        for line in pathlib.Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def write(name: str, results: dict[str, Any]) -> pathlib.Path:
    """Write results/bench/<name>.json with the machine it was measured on."""
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f'{name}.json'
    record = {'benchmark': name, 'machine': {'cpus': os.cpu_count(), 'cpu': cpu_model(),
                                             'python': platform.python_version(),
                                             'platform': platform.platform()},
              'results': results}
    tmp = path.with_suffix('.json.tmp')
    tmp.write_text(json.dumps(record, indent=2))
    os.replace(tmp, path)
    return path
