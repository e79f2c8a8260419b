"""make demo's graph learns to dock online over DDS within its budget, and writes its results."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

from graph_harness import ROOT


def test_demo_learns_to_dock_within_its_budget(tmp_path: pathlib.Path) -> None:
    """sim, perception and learner processes reach 90% greedy success; results are written."""
    out = tmp_path / 'demo'
    result = subprocess.run(
        [sys.executable, str(ROOT / 'scripts' / 'demo.py'), '--out', str(out),
         '--budget', '40', '--max-wall-s', '480'],
        cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert 'greedy success' in result.stdout
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['reached'] and summary['curve'][-1]['greedy_success'] >= 0.9
    assert summary['learning_trials'] <= 40
    for name in ('curve.png', 'curve.csv', 'checkpoint/agent.npz', 'checkpoint/trials.json',
                 'checkpoint/samples.jsonl', 'docking.gif', 'run/metadata.yaml'):
        assert (out / name).stat().st_size > 0, name
