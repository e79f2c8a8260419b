"""What a learner's mean success at trial N owes to when its seeds first dock.

A learner that must find the goal itself knows nothing of where it is until it has docked
once, so its greedy success after N learning trials has two parts: the trial k at which a
seed first docks, and how fast it learns from there. From runs followed trial by trial
(dock_learning.trace: the outcome of every learning trial and the greedy success after it)
this module separates the two:

- docking_rate(): the chance per learning trial of a first docking, as if first dockings
  came at a constant rate (the geometric distribution's maximum-likelihood estimate);
- after_first(): g[j], the mean greedy success j trials after the trial of the first
  docking, over the seeds observed that long after theirs;
- before_first(): the mean greedy success of seeds that have not docked yet;
- expected_mean(): the mean at trial N if first dockings came at rate p and every seed
  learned from its first docking on as g says;
- rate_needed(): the least rate at which that expected mean reaches a target.

The recombination assumes that learning after the first docking does not depend on when it
came; expected_mean() at the measured rate, set beside the measured mean, checks it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ['after_first', 'before_first', 'docking_rate', 'expected_mean', 'first_docked',
           'known_until', 'rate_needed']


def first_docked(docked: Sequence[bool]) -> int | None:
    """The 1-based learning trial of the first docking in a run's trials, or None."""
    for trial, hit in enumerate(docked, start=1):
        if hit:
            return trial
    return None


def _check(first: Sequence[int | None], success: np.ndarray) -> np.ndarray:
    success = np.asarray(success, dtype=float)
    if success.ndim != 2 or len(success) != len(first):
        raise ValueError(f'success must be (seeds, trials) with one row per first docking, '
                         f'got {success.shape} for {len(first)} seeds')
    trials = success.shape[1]
    bad = [k for k in first if k is not None and not 1 <= k <= trials]
    if bad:
        raise ValueError(f'first dockings must be trials 1-{trials} or None, got {bad}')
    return success


def docking_rate(first: Sequence[int | None], trials: int) -> float:
    """First dockings per learning trial before them: seeds docked / trials until then.

    A seed that docked first in trial k spent k trials (the docking one included); one that
    never docked within `trials` spent them all. That is the maximum-likelihood rate of a
    geometric first-docking trial, censored at `trials`.
    """
    if trials < 1 or not len(first):
        raise ValueError(f'need at least one seed and one trial, got {len(first)} and {trials}')
    spent = sum(trials if k is None else k for k in first)
    return sum(k is not None for k in first) / spent


def after_first(first: Sequence[int | None], success: np.ndarray) -> np.ndarray:
    """g[j] for j = 0..trials-1: mean greedy success j trials after the first docking.

    success[s, t - 1] is seed s's greedy success after t learning trials. g[0] is the success
    right after the trial of the first docking; g[j] averages the seeds that docked early
    enough to be seen j trials later (NaN where none was).
    """
    success = _check(first, success)
    trials = success.shape[1]
    sums, counts = np.zeros(trials), np.zeros(trials)
    for k, row in zip(first, success):
        if k is not None:
            seen = row[k - 1:]
            sums[:len(seen)] += seen
            counts[:len(seen)] += 1
    with np.errstate(invalid='ignore'):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def before_first(first: Sequence[int | None], success: np.ndarray) -> float:
    """Mean greedy success of the seeds after trials before their first docking (NaN: none)."""
    success = _check(first, success)
    trials = success.shape[1]
    values = [row[:(trials if k is None else k - 1)] for k, row in zip(first, success)]
    values = np.concatenate(values) if values else np.array([])
    return float(values.mean()) if values.size else float('nan')


def known_until(g: np.ndarray, at: int) -> bool:
    """Whether g is known for 0..at-1 trials after a first docking, as expected_mean needs."""
    g = np.asarray(g, dtype=float)
    return 1 <= at <= len(g) and not np.isnan(g[:at]).any()


def expected_mean(rate: float, g: np.ndarray, before: float, at: int) -> float:
    """Mean success at trial `at` if first dockings come at `rate` and learning goes as g.

    sum over k = 1..at of rate (1 - rate)^(k - 1) g[at - k], plus (1 - rate)^at times the
    success of a seed not yet docked (`before`, which may be NaN when rate is 1: with every
    seed docked in its first trial none was ever seen undocked).
    """
    g = np.asarray(g, dtype=float)
    if not 0 <= rate <= 1:
        raise ValueError(f'rate must be in [0, 1], got {rate}')
    if not known_until(g, at):
        raise ValueError(f'g must be known for 0..{at - 1} trials after a first docking')
    k = np.arange(1, at + 1)
    first = rate * (1 - rate) ** (k - 1)
    undocked = (1 - rate) ** at
    return float(first @ g[at - k] + (undocked * before if undocked else 0.0))


def rate_needed(g: np.ndarray, before: float, at: int, target: float,
                resolution: int = 1000) -> float | None:
    """The least first-docking rate whose expected mean at `at` reaches target.

    To 1 / resolution; None if even a docking in the first trial (rate 1) does not reach it.
    """
    for rate in np.linspace(0.0, 1.0, resolution + 1):
        if expected_mean(float(rate), g, before, at) >= target:
            return float(rate)
    return None
