"""Benchmark dock_learning: the Fig. 5 reproduction's time, the grid-policy ceilings, LSTDQ.

Prints Markdown tables and writes results/bench/learning.json (the reproduction's whole
summary, its wall and CPU time and the load average around it) and results/bench/ceilings.json
(per world: the optimal policy, the best policy constant on each grid reading's cells, a random
policy) and results/bench/resolution.json (the best policy constant on bins of Table IV's size
and of finer ones, in the Fig. 5 world); scripts/write_results.py turns them into the tables
and figures of docs/results.md and docs/fidelity.md. The timed reproduction is the `experiment`
default, exactly: the six learners of Fig. 5 x 20 seeds x 300 learning trials on the Fig. 5
world (dock_sim preset 'vicinity'), a greedy evaluation of 100 trials before learning and after
every 5, on every core. LSPI+ knowing the task then runs the same way, timed apart (a row of
the tables of its own). `--quick` runs 5 seeds x 50 trials instead.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import time

import dock_learning  # noqa: F401  (first: it keeps BLAS single-threaded, before numpy loads)
import numpy as np

from benchlib import median_time, table, write
from dock_learning.algorithms import PAPER_ALGORITHMS
from dock_learning.experiment import (ExperimentConfig, FIG5_ENV_KWARGS, load_factory,
                                      run_experiment)
from dock_learning.lstdq import lspi, lstdq
from dock_sim.ceiling import Ceiling, ceiling, evaluate_policy, grid_ceiling, random_policy
from dock_sim.world import Outcome, WorldConfig
from dock_task.grids import GRID_READINGS
from dock_task.starts import START_PRESETS
from write_results import runtime_table

PAPER = {  # Section V.C: trials to 80% (Q-learning, Dyna-Q) and to the best (LSPI, LSPI+)
    'q_learning': '223 to 80%', 'dyna_q': '180 to 80%', 'lspi': 'about 31 to its best',
    'lspi_plus': 'about 25 to its best', 'dyna_q_ps': 'between', 'dyna_q_ps_de': 'between',
}
KNOWN_TASK = ('lspi_plus_known_task',)
"""LSPI+ planning with the task's reward function: a row of the tables, not of Fig. 5."""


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


def world_ceilings(config: ExperimentConfig
                   ) -> tuple[dict[str, dict[str, float]], dict[str, tuple]]:
    """Per start preset: the optimal policy, each grid reading's best cell policy, random.

    Also each preset's env keywords, world and optimal policy as solved, for
    resolution_ceilings.
    """
    out, optima = {}, {}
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
        optima[preset] = kwargs, world, best
    return out, optima


RESOLUTIONS = ((10.0, 0.2), (5.0, 0.2), (2.0, 0.2), (2.0, 0.1))
"""(alpha step in deg, distance step in m) of the bin grids whose best cell policy is found:
Table IV's spacing first, then finer ones. None as fine as the 1 deg x 0.02 m grid the optimal
policy is solved on: the projection votes with that grid's points, one per cell there."""


def resolution_ceilings(kwargs: dict, world: WorldConfig, best: Ceiling) -> dict:
    """The best policy constant on bins of each of RESOLUTIONS, in one world of world_ceilings.

    kwargs, world and best are that world's env keywords, config and optimal policy.
    """
    rows = []
    for alpha_step, distance_step in RESOLUTIONS:
        found = grid_ceiling(world, 'bins', best.policy, alpha_step_deg=alpha_step,
                             distance_step_m=distance_step)
        rows.append({'alpha_step_deg': alpha_step, 'distance_step_m': distance_step,
                     'cells': int(found.table.size), 'projected': found.projected_success,
                     'best': found.success, 'ci95': found.ci95})
    return {'world': kwargs, 'optimal policy': best.success, 'rows': rows}


def timed(config: ExperimentConfig, jobs: int | None, scheduler: str | None
          ) -> tuple[dict, dict[str, float]]:
    """run_experiment's summary, and its wall time, CPU time and load average (1 min) around it.

    CPU time is this process's and its pool workers' (reaped children), user and system; it
    does not depend on what else the machine runs, the wall time does.
    """
    def cpu() -> float:
        own = resource.getrusage(resource.RUSAGE_SELF)
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime

    load_before, cpu_before, start = os.getloadavg()[0], cpu(), time.perf_counter()
    summary, _ = run_experiment(config, jobs=jobs, scheduler=scheduler)
    return summary, {'wall_s': time.perf_counter() - start, 'cpu_s': cpu() - cpu_before,
                     'load_before': load_before, 'load_after': os.getloadavg()[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='5 seeds x 50 trials')
    parser.add_argument('--scheduler', help='run the reproduction on this Dask scheduler')
    parser.add_argument('--jobs', type=int, default=None,
                        help='worker processes of the reproduction (default: all cores)')
    parser.add_argument('--eval-group', type=int, default=ExperimentConfig.eval_group,
                        help='seeds of a learner run in one process and evaluated together')
    parser.add_argument('--ceilings-only', action='store_true',
                        help='only the fixed-policy success rates (results/bench/ceilings.json)')
    args = parser.parse_args()
    # The timed reproduction is the paper's six learners, exactly; LSPI+ given the task's
    # reward function runs after it, timed apart, as a row of its own in the tables.
    config = ExperimentConfig(algorithms=PAPER_ALGORITHMS, eval_group=args.eval_group)
    if args.quick:
        config = dataclasses.replace(config, seeds=5, trials=50)
    if not args.ceilings_only:
        summary, reproduction = timed(config, args.jobs, args.scheduler)
        known, known_task = timed(dataclasses.replace(config, algorithms=KNOWN_TASK),
                                  args.jobs, args.scheduler)
        summary['algorithms'].update(known['algorithms'])
        summary['config'] = dataclasses.asdict(
            dataclasses.replace(config, algorithms=(*PAPER_ALGORITHMS, *KNOWN_TASK)))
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
        record = {'config': summary['config'], 'jobs': args.jobs or os.cpu_count(),
                  'reproduction': reproduction, 'known_task': known_task,
                  'summary': summary}
        print(runtime_table(record, os.cpu_count() or 1))
        print(f'wrote {write("learning", record)}')
    ceilings, optima = world_ceilings(config)
    print(table('Success rates of fixed policies (10,000 trials each; random: 20,000)',
                ['world', *ceilings['vicinity']],
                [[w, *e.values()] for w, e in ceilings.items()]))
    print(f'wrote {write("ceilings", ceilings)}')
    resolution = resolution_ceilings(*optima[dict(FIG5_ENV_KWARGS)['preset']])
    print(table(f'Best policy constant on bins, by bin size, in the Fig. 5 world (optimal '
                f'policy {resolution["optimal policy"]:.3f})',
                ['alpha step (deg)', 'distance step (m)', 'cells', 'projected optimum',
                 'best on the cells'],
                [[r['alpha_step_deg'], r['distance_step_m'], r['cells'], r['projected'],
                  r['best']] for r in resolution['rows']]))
    print(f'wrote {write("resolution", resolution)}')
    if args.ceilings_only:
        return
    one, per_iteration = lstdq_times()
    print(table('LSTDQ, 10,000 samples x 30 features (one core)', ['measure', 'ms', 'target'], [
        ['one LSTDQ solve (Eqs. 7-8, from scratch)', 1e3 * one, ''],
        ['one LSPI iteration (policy-independent part cached)', 1e3 * per_iteration, '< 5'],
    ]))
    fig5 = ceilings[dict(FIG5_ENV_KWARGS)['preset']]
    summary['ceilings'] = {'optimal policy': fig5['optimal policy'],
                           'best policy on the bins': fig5['best policy on the bins grid']}
    record.update(lstdq_ms=1e3 * one, lspi_iteration_ms=1e3 * per_iteration)
    print(f'wrote {write("learning", record)}')


if __name__ == '__main__':
    main()
