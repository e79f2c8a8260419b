"""learning_trace follows a run exactly as the experiment runs it."""

from __future__ import annotations

import numpy as np
import pytest

from dock_learning.experiment import ExperimentConfig, run_one
from dock_learning.trace import learning_trace

STATES = np.array([[offset, distance] for offset in np.linspace(-0.45, 0.45, 10)
                   for distance in (0.3, 0.6, 0.9)])


def toward(states: np.ndarray) -> np.ndarray:
    """The toy env's controller: move the offset toward zero (action 1 raises it)."""
    return np.where(states[:, 0] < 0, 1, 0)


@pytest.mark.parametrize('algorithm', ['q_learning', 'lspi'])
def test_the_trace_is_the_experiments_run(toy_on_path, algorithm: str) -> None:
    """Its greedy success at each traced trial is run_one's at that evaluation point."""
    config = ExperimentConfig(env='toy_env:make_env', algorithms=(algorithm,), seeds=1,
                              trials=15, eval_every=5, eval_trials=20)
    rows = learning_trace(config, algorithm, 3, [5, 10, 15], toward, STATES)
    result = run_one(config, algorithm, 3)
    assert [r.trial for r in rows] == [5, 10, 15]
    assert [r.greedy_success for r in rows] == result.success[1:]
    # Every learning trial is counted once, under the outcome the env reported.
    assert [sum(r.outcomes.values()) for r in rows] == [5, 5, 5]
    assert set().union(*(r.outcomes for r in rows)) <= {'docked', 'left', 'missed'}
    assert all(r.mean_steps > 0 for r in rows)


def test_agreement_with_a_policy_and_with_its_opposite_adds_to_one(toy_on_path) -> None:
    config = ExperimentConfig(env='toy_env:make_env', algorithms=('lspi',), seeds=1,
                              trials=10, eval_trials=10)
    ours = learning_trace(config, 'lspi', 0, [10], toward, STATES)[0]
    other = learning_trace(config, 'lspi', 0, [10], lambda s: 1 - toward(s), STATES)[0]
    assert ours.agreement + other.agreement == pytest.approx(1.0)
    assert ours.outcomes == other.outcomes


def test_no_trial_to_trace_is_refused(toy_on_path) -> None:
    with pytest.raises(ValueError, match='1 or more'):
        learning_trace(ExperimentConfig(env='toy_env:make_env'), 'lspi', 0, [0], toward,
                       STATES)
