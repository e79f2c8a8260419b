"""Benchmark dock_learning: LSTDQ speed, the grid-policy ceilings and the Fig. 5 reproduction.

Prints Markdown tables and writes results/bench/ceilings.json (per world: the optimal policy,
the best policy constant on each grid reading's cells, a random policy) and
results/bench/learning.json (the reproduction's whole summary); scripts/write_results.py turns
them into the tables and figures of docs/results.md and docs/fidelity.md. The
reproduction is the `experiment` default: the Fig. 5 world (dock_sim preset 'vicinity'), the
six learners of Fig. 5 and LSPI+ knowing the task (a row of its own) x 20 seeds x 300
learning trials, a greedy evaluation of 100 trials every 5, on every core; `--quick` runs
5 seeds x 50 trials instead.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import dock_learning  # noqa: F401  (first: it keeps BLAS single-threaded, before numpy loads)
import numpy as np

from benchlib import median_time, table, write
from dock_learning.algorithms import PAPER_ALGORITHMS
from dock_learning.experiment import ExperimentConfig, load_factory, run_experiment
from dock_learning.lstdq import lspi, lstdq
from dock_sim.ceiling import ceiling, evaluate_policy, grid_ceiling, random_policy
from dock_sim.world import Outcome
from dock_task.grids import GRID_READINGS
from dock_task.starts import START_PRESETS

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


def world_ceilings(config: ExperimentConfig) -> dict[str, dict[str, float]]:
    """Per start preset: the optimal policy, each grid reading's best cell policy, random."""
    out = {}
    for preset in START_PRESETS:
        kwargs = {**dict(config.env_kwargs), 'preset': preset}
        world = load_factory(config.env)(**kwargs).config
        best = ceiling(world)
        entry = {'optimal policy': best.success}
        for reading in GRID_READINGS:
            entry[f'best policy on the {reading} grid'] = grid_ceiling(
                world, reading, best.policy).success
        entry['random policy'] = float(np.mean(
            evaluate_policy(random_policy(0), world, 20_000) == Outcome.DOCKED))
        out[preset] = entry
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='5 seeds x 50 trials')
    parser.add_argument('--scheduler', help='run the reproduction on this Dask scheduler')
    parser.add_argument('--ceilings-only', action='store_true',
                        help='only the fixed-policy success rates (results/bench/ceilings.json)')
    args = parser.parse_args()
    # The paper's six, and LSPI+ given the task's reward function as a row of its own.
    config = ExperimentConfig(algorithms=(*PAPER_ALGORITHMS, 'lspi_plus_known_task'))
    ceilings = world_ceilings(config)
    print(table('Success rates of fixed policies (10,000 trials each; random: 20,000)',
                ['world', *ceilings['vicinity']],
                [[w, *e.values()] for w, e in ceilings.items()]))
    print(f'wrote {write("ceilings", ceilings)}')
    if args.ceilings_only:
        return
    one, per_iteration = lstdq_times()
    print(table('LSTDQ, 10,000 samples x 30 features (one core)', ['measure', 'ms', 'target'], [
        ['one LSTDQ solve (Eqs. 7-8, from scratch)', 1e3 * one, ''],
        ['one LSPI iteration (policy-independent part cached)', 1e3 * per_iteration, '< 5'],
    ]))
    if args.quick:
        config = dataclasses.replace(config, seeds=5, trials=50)
    start = time.perf_counter()
    summary, _ = run_experiment(config, scheduler=args.scheduler)
    wall = time.perf_counter() - start
    rows = []
    for name, e in summary['algorithms'].items():
        c = e['curve']
        at = dict(zip(c['trials'], c['success_mean']))
        rows.append([e['label'], e['trials_to_80'] or 'never',
                     e['trials_to_80_sustained'] or 'never', e['trials_to_90'] or 'never',
                     at.get(100, ''), c['success_mean'][-1], e['seconds_per_run'],
                     PAPER.get(name, '')])
    print(table(f'Fig. 5 reproduction on the Fig. 5 world: {config.seeds} seeds x '
                f'{config.trials} trials', ['learner', 'first 80% (mean)', '80% sustained',
                                            'first 90%', 'mean at 100', 'final mean',
                                            's per run', 'paper'], rows))
    print(table('Reproduction wall time', ['measure', 's', 'target'], [
        [f'{len(config.algorithms)} learners x seeds x trials, all cores', wall,
         '< 120 (full run)']]))
    path = write('learning', {
        'lstdq_ms': 1e3 * one, 'lspi_iteration_ms': 1e3 * per_iteration,
        'reproduction_wall_s': wall, 'config': dataclasses.asdict(config),
        'summary': summary})
    print(f'wrote {path}')


if __name__ == '__main__':
    main()
