"""Vision mode: dock_sim observed through rendered frames and the geometric estimator."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np

from dock_sim.vision_env import make_env


def test_observations_are_perception_estimates_close_to_the_truth() -> None:
    """Each observation is the estimate from the frame, within perception's accuracy."""
    env = make_env(seed=2)
    obs, info = env.reset()
    errors = []
    for _ in range(40):
        assert info['visible']
        errors.append((math.degrees(obs[0] - info['state'][0]),
                       obs[1] / info['state'][1] - 1))
        assert not np.array_equal(obs, info['state'])
        obs, _, terminated, truncated, info = env.step(int(obs[0] <= 0))
        if terminated or truncated:
            obs, info = env.reset()
    alpha_err, dist_err = np.abs(np.array(errors)).T
    assert np.median(alpha_err) < 0.5 and np.median(dist_err) < 0.02


def test_the_experiment_runs_in_vision_mode(tmp_path) -> None:
    """`experiment --env dock_sim.vision_env:make_env` learns and writes its summary."""
    out = tmp_path / 'vision'
    result = subprocess.run(
        [sys.executable, '-m', 'dock_learning.experiment', '--env',
         'dock_sim.vision_env:make_env', '--algorithms', 'lspi_plus', '--seeds', '1',
         '--trials', '5', '--eval-every', '5', '--eval-trials', '10', '--out', str(out),
         '--no-plot'], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    summary = json.loads((out / 'summary.json').read_text())
    curve = summary['algorithms']['lspi_plus']['curve']
    assert curve['trials'][-1] == 5 and len(curve['success_mean']) == 2
    assert 0.0 <= curve['success_mean'][-1] <= 1.0
