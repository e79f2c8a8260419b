"""How far a figure of the Fig. 5 table moves with the seeds: a bootstrap over the runs.

A learner's "trials to 80%" is where the mean over its 20 seeds first reaches 80% (held for
three evaluations in a row), one number from one set of seeds; the paper's are one run each.
Drawing 20 runs with replacement from all the runs there are (say seeds 0-39) and taking the
same figure of each draw's mean shows how far it moves from one set of 20 seeds to another:
the range in which the middle 95% of the draws fall. The same draws of seeds, taken for every
learner at once, tell how often the paper's ordering of the learners' means holds on a set of
20 seeds (order_shares), and how often a learner's mean or median reaches a target's level
(level_share).
"""

from __future__ import annotations

import csv
import dataclasses
import pathlib
from typing import Iterable, Sequence

import numpy as np

from dock_learning.experiment import trials_sustained

__all__ = ['CrossingSpread', 'FIG5_ORDER', 'STATISTICS', 'crossing_spread', 'draw_rows',
           'in_order', 'level_share', 'order_shares', 'read_runs']

FIG5_ORDER = (('q_learning', '<'), ('dyna_q', '<='), ('dyna_q_ps', '<='), ('dyna_q_ps_de', '<'),
              ('lspi', '<='), ('lspi_plus', None))
"""The paper's ordering of the Fig. 5 means (Section V.C), lowest first: each learner and how
it compares to the next (Q-learning < Dyna-Q <= Dyna-Q+PS <= Dyna-Q+PS+DE < LSPI <= LSPI+)."""

STATISTICS = {'mean': np.mean, 'median': np.median}
"""The figures of a set of seeds that the targets read, by name (level_share)."""


@dataclasses.dataclass(frozen=True)
class CrossingSpread:
    """The first evaluation from which a draw's mean holds a level, over many draws."""

    low: int | None
    """2.5th percentile of the draws' crossing trials (None: more than 2.5% never cross)."""
    median: int | None
    high: int | None
    """97.5th percentile (None: more than 2.5% of the draws never cross)."""
    never: float
    """Fraction of the draws whose mean never holds the level."""


def crossing_spread(success: np.ndarray, trials: Sequence[int], level: float = 0.8,
                    sample: int = 20, draws: int = 2000, seed: int = 0) -> CrossingSpread:
    """Bootstrap of experiment.trials_sustained over runs.

    success is (runs, evaluation points), trials the points' learning trials. Each draw takes
    `sample` runs with replacement, averages them and finds where that mean first holds
    `level` for experiment.SUSTAIN evaluations in a row.
    """
    success = np.asarray(success, dtype=float)
    if success.ndim != 2 or success.shape[1] != len(trials) or not len(success):
        raise ValueError(f'success must be (runs, {len(trials)} points), got {success.shape}')
    means = success[draw_rows(len(success), sample, draws, seed)].mean(axis=1)
    crossed = [trials_sustained(trials, m, level) for m in means]
    # A draw that never crosses sorts after every trial count. The inverted CDF picks a
    # draw's own value, so each percentile is a trial count.
    values = np.array([np.inf if c is None else c for c in crossed], dtype=float)
    percentiles = np.percentile(values, [2.5, 50, 97.5], method='inverted_cdf')
    return CrossingSpread(*(None if np.isinf(v) else int(v) for v in percentiles),
                          never=float(np.mean(np.isinf(values))))


def _holds(lower, upper, op: str | None):
    """Whether lower < upper or lower <= upper, as op says; on numbers or arrays (elementwise)."""
    return lower < upper if op == '<' else lower <= upper


def in_order(values: Sequence[float], order: Sequence[tuple[str, str | None]] = FIG5_ORDER
             ) -> bool:
    """Whether values, one per learner of order, compare as order says ('<' or '<=')."""
    return all(_holds(a, b, op) for a, b, (_, op) in zip(values, values[1:], order))


def order_shares(at_trial: dict[str, np.ndarray], order: Sequence[tuple[str, str | None]]
                 = FIG5_ORDER, sample: int = 20, draws: int = 2000, seed: int = 0
                 ) -> tuple[float, list[float]]:
    """How often a draw of seeds has its learners' means in order, and each neighbouring pair.

    at_trial maps each learner of order to its runs' success at one evaluation, the same
    seeds in the same order for every learner (as one `experiment` run gives them). Each draw
    takes `sample` seeds with replacement, the same seeds for every learner, as a set of seeds
    of the Fig. 5 table is shared by all of them. Returns the share of draws whose means are
    in order, and for each neighbouring pair of order the share in which that pair is.
    """
    names = [name for name, _ in order]
    missing = [n for n in names if n not in at_trial]
    if missing:
        raise ValueError(f'no runs of {", ".join(missing)}; the ordering needs all of '
                         f'{", ".join(names)}')
    values = np.array([np.asarray(at_trial[n], dtype=float) for n in names])
    if values.ndim != 2 or not values.shape[1]:
        raise ValueError('every learner needs the same number of runs, at least one')
    means = values[:, draw_rows(values.shape[1], sample, draws, seed)].mean(axis=2)
    held = np.array([_holds(means[i], means[i + 1], op)
                     for i, (_, op) in enumerate(order[:-1])])  # (pairs, draws)
    return float(held.all(axis=0).mean()), [float(p) for p in held.mean(axis=1)]


def draw_rows(runs: int, sample: int, draws: int, seed: int) -> np.ndarray:
    """(draws, sample) run indices drawn with replacement: the same for the same arguments."""
    return np.random.default_rng(seed).integers(0, runs, (draws, sample))


def level_share(values: np.ndarray, statistic: str = 'mean', level: float = 0.9,
                sample: int = 20, draws: int = 2000, seed: int = 0) -> float:
    """How often a draw of `sample` runs has its statistic (STATISTICS) at `level` or above.

    values holds one figure per run, say each seed's greedy success at one evaluation. With
    the same number of runs, sample, draws and seed, the draws are order_shares': the same
    sets of seeds.
    """
    if statistic not in STATISTICS:
        raise ValueError(f'statistic must be one of {", ".join(STATISTICS)}, got {statistic!r}')
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or not len(values):
        raise ValueError(f'values must be one figure per run, at least one, got {values.shape}')
    figures = STATISTICS[statistic](values[draw_rows(len(values), sample, draws, seed)], axis=1)
    return float(np.mean(figures >= level))


def read_runs(paths: Iterable[pathlib.Path]) -> dict[str, tuple[list[int], np.ndarray,
                                                                 list[int]]]:
    """The runs.csv files of experiment -> {algorithm: (trials, success (runs, points), seeds)}.

    A seed found in two files is refused: the runs of a bootstrap must be independent.
    """
    rows: dict[str, dict[int, dict[int, float]]] = {}
    for path in paths:
        seen: set[tuple[str, int]] = set()
        with open(path, newline='') as f:
            for row in csv.DictReader(f):
                name, run = row['algorithm'], int(row['seed'])
                curve = rows.setdefault(name, {}).setdefault(run, {})
                if (name, run) not in seen and curve:
                    raise ValueError(f'{path}: seed {run} of {name} is in another file too')
                seen.add((name, run))
                curve[int(row['trials'])] = float(row['success'])
    out = {}
    for name, runs in rows.items():
        trials = sorted(next(iter(runs.values())))
        if any(sorted(c) != trials for c in runs.values()):
            raise ValueError(f'the runs of {name} are not evaluated at the same trials')
        seeds = sorted(runs)
        out[name] = (trials, np.array([[runs[s][t] for t in trials] for s in seeds]), seeds)
    return out
