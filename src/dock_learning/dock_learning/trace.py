"""One run of the experiment followed trial by trial: what the learner did and what it learned.

`experiment` reports a run by its greedy evaluations. A run that stays at 0 for a long time
(docs/results.md: LSPI's seed 4) needs more: how its learning trials ended, and how its greedy
policy compares with a reference policy over a set of states. learning_trace() runs the same
env, agent and seeds as `experiment` (make_run, learn_trial) and at the trials asked for
records both, with the greedy success of run_one's evaluation at that point.
"""

from __future__ import annotations

import collections
import dataclasses
from typing import Callable, Sequence

import numpy as np

from dock_learning.experiment import (env_seed, eval_seed, evaluate, evaluation_env,
                                      ExperimentConfig, learn_trial, make_run)

__all__ = ['TraceRow', 'learning_trace']


@dataclasses.dataclass(frozen=True)
class TraceRow:
    """The run after `trial` learning trials."""

    trial: int
    agreement: float
    """Fraction of the states where the greedy action is the reference policy's."""
    outcomes: dict[str, int]
    """How the learning trials since the previous row ended (the env's info['outcome'])."""
    mean_steps: float
    """Their mean number of decisions."""
    greedy_success: float
    """The greedy evaluation's success fraction, as run_one evaluates at this trial."""


def learning_trace(config: ExperimentConfig, algorithm: str, seed: int, at: Sequence[int],
                   reference: Callable[[np.ndarray], np.ndarray], states: np.ndarray
                   ) -> list[TraceRow]:
    """Learn as run_one(config, algorithm, seed) does, with a TraceRow at each trial of `at`."""
    at = sorted(set(at))
    if not at or at[0] < 1:
        raise ValueError(f'the trials to trace must be 1 or more, got {at}')
    env, agent = make_run(config, algorithm, seed)
    eval_env = evaluation_env(config, env)
    wanted = np.asarray(reference(states))
    rows: list[TraceRow] = []
    outcomes: collections.Counter[str] = collections.Counter()
    steps: list[int] = []
    for trial in range(1, at[-1] + 1):
        decisions, info = learn_trial(config, env, agent,
                                      env_seed(seed) if trial == 1 else None)
        outcomes[str(info.get('outcome', 'unknown'))] += 1
        steps.append(decisions)
        if trial in at:
            success = evaluate(eval_env, agent, config.eval_trials,
                               eval_seed(seed, trial), config.max_steps)[0]
            rows.append(TraceRow(trial, float(np.mean(agent.greedy_batch(states) == wanted)),
                                 dict(sorted(outcomes.items())), float(np.mean(steps)),
                                 success))
            outcomes.clear()
            steps.clear()
    return rows
