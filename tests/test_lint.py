"""The code follows ament's conventions (99 columns, single quotes, PEP 257)."""

from __future__ import annotations

import subprocess
import sys

from graph_harness import ROOT


def test_ruff_finds_nothing() -> None:
    """Ruff, configured in ruff.toml like ament_flake8 and ament_pep257, reports no problem."""
    result = subprocess.run(
        [sys.executable, '-m', 'ruff', 'check', '--no-cache', 'src', 'tests', 'scripts'],
        cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
