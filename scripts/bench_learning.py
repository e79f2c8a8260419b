"""Benchmark dock_learning: LSTDQ speed and the full Fig. 5 reproduction.

Prints Markdown tables and writes results/bench/learning.json. The reproduction is the
`experiment` default (6 algorithms x 20 seeds x 250 learning trials, a greedy evaluation of
100 trials every 5) on every core; `--quick` runs 5 seeds x 50 trials instead.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import dock_learning  # noqa: F401  (first: it keeps BLAS single-threaded, before numpy loads)
import numpy as np

from benchlib import median_time, table, write
from dock_learning.experiment import ExperimentConfig, find_ceiling, run_experiment
from dock_learning.lstdq import lspi, lstdq

PAPER = {  # Section V.C: trials to 80% (Q-learning, Dyna-Q) and to the best (LSPI, LSPI+)
    'q_learning': '223 to 80%', 'dyna_q': '180 to 80%', 'lspi': 'about 31 to its best',
    'lspi_plus': 'about 25 to its best', 'dyna_q_ps': 'between', 'dyna_q_ps_de': 'between',
}


def lstdq_times(n: int = 10_000, k: int = 15) -> tuple[float, float]:
    """Seconds for one LSTDQ call and one LSPI iteration: n samples, 2 actions x k features."""
    rng = np.random.default_rng(0)
    psi, psi_next = rng.random((n, k)), rng.random((n, k))
    a, r = rng.integers(0, 2, n), rng.random(n)
    absorbing = rng.random(n) < 0.05
    one = median_time(lambda: lstdq(psi, a, r, psi_next, a, absorbing, 2, 0.9, 1e-3), 20)
    iterations = 10

    def run() -> None:
        lspi(psi, a, r, psi_next, absorbing, 2, 0.9, np.zeros(2 * k), 0.0, iterations, 1e-3)

    return one, median_time(run, 5) / iterations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='5 seeds x 50 trials')
    args = parser.parse_args()
    one, per_iteration = lstdq_times()
    print(table('LSTDQ, 10,000 samples x 30 features (one core)', ['measure', 'ms', 'target'], [
        ['one LSTDQ solve (Eqs. 7-8, from scratch)', 1e3 * one, ''],
        ['one LSPI iteration (policy-independent part cached)', 1e3 * per_iteration, '< 5'],
    ]))
    config = ExperimentConfig()
    if args.quick:
        config = dataclasses.replace(config, seeds=5, trials=50)
    start = time.perf_counter()
    summary, _ = run_experiment(config)
    wall = time.perf_counter() - start
    ceiling = find_ceiling(config)
    rows = []
    for name, e in summary['algorithms'].items():
        c = e['curve']
        at = {t: i for i, t in enumerate(c['trials'])}
        rows.append([name, e['trials_to_80'], e['trials_to_90'],
                     c['success_median'][at[10]] if 10 in at else '',
                     c['success_median'][at[15]] if 15 in at else '',
                     e['trials_to_95_median'], c['success_mean'][-1],
                     e['seconds_per_run'], PAPER.get(name, '')])
    print(table(f'Fig. 5 reproduction: {config.seeds} seeds x {config.trials} trials, '
                f'ceiling {ceiling}', ['algorithm', 'trials to 80% (mean)', 'to 90%',
                                       'median after 10', 'median after 15',
                                       'trials to 95% (median)', 'final mean',
                                       's per run', 'paper'], rows))
    print(table('Reproduction wall time', ['measure', 's', 'target'], [
        ['6 algorithms x seeds x trials, all cores', wall, '< 180 (full run)']]))
    path = write('learning', {
        'lstdq_ms': 1e3 * one, 'lspi_iteration_ms': 1e3 * per_iteration,
        'reproduction_wall_s': wall, 'seeds': config.seeds, 'trials': config.trials,
        'ceiling': ceiling, 'algorithms': {
            name: {k: e[k] for k in ('trials_to_80', 'trials_to_90')}
            for name, e in summary['algorithms'].items()}})
    print(f'wrote {path}')


if __name__ == '__main__':
    main()
