"""A learner's mean at trial N, split into when its seeds first dock and how it learns after.

Follows each seed of `experiment` trial by trial (dock_learning.trace, the same runs) for
--trials learning trials, and from the outcome of each learning trial and the greedy success
after it (dock_learning.first_docking): the first-docking rate per learning trial, the mean
greedy success j trials after a seed's first docking, the mean at --at that the two give
together (beside the one measured), and the first-docking rate the --target mean at --at
would need. docs/results.md runs it on LSPI+ with the paper's information;
`write_results.py` makes its table from the JSON this writes.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import pathlib
import sys

import dock_learning  # noqa: F401  (first: it keeps BLAS single-threaded, before numpy loads)

import numpy as np

from dock_learning.algorithms import label
from dock_learning.errors import ConfigError
from dock_learning.experiment import parse_args
from dock_learning.first_docking import (after_first, before_first, docking_rate,
                                         expected_mean, first_docked, known_until,
                                         rate_needed)
from dock_learning.trace import learning_trace
from dock_sim.ceiling import toward_square

ROOT = pathlib.Path(__file__).resolve().parents[1]
# learning_trace also scores the greedy policy against a reference on states; one state is
# enough, as that score is not used here.
STATE = np.array([[0.0, 1.0]])


def trace_seed(job: tuple) -> tuple[int, int | None, list[float]]:
    """(seed, its first docking trial or None, greedy success after each learning trial)."""
    config, algorithm, seed, trials = job
    rows = learning_trace(config, algorithm, seed, range(1, trials + 1), toward_square, STATE)
    return (seed, first_docked([r.outcomes.get('docked', 0) > 0 for r in rows]),
            [r.greedy_success for r in rows])


def summarise(first: list[int | None], success: np.ndarray, g: np.ndarray, before: float,
              at: int) -> dict:
    """A set of seeds: its first dockings, rate, measured mean at `at`, the recombined one.

    The recombined mean is None when no seed was seen long enough after its first docking to
    know g up to `at`.
    """
    rate = docking_rate(first, success.shape[1])
    return {'docked_by': sum(k is not None and k <= at for k in first), 'seeds_n': len(first),
            'rate': rate, 'mean_at': float(success[:, at - 1].mean()),
            'expected_at': expected_mean(rate, g, before, at) if known_until(g, at) else None,
            # What the rate alone allows: every seed docking always from its first docking on.
            'perfect_after_at': expected_mean(rate, np.ones(at), before, at)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--algorithm', default='lspi_plus', help='learner (default: lspi_plus)')
    parser.add_argument('--first-seed', type=int, default=0, help='first seed (default: 0)')
    parser.add_argument('--seeds', type=int, default=40, help='seeds (default: 40)')
    parser.add_argument('--set-size', type=int, default=20,
                        help='seeds per set reported on its own (default: 20)')
    parser.add_argument('--trials', type=int, default=25,
                        help='learning trials followed per seed (default: 25)')
    parser.add_argument('--at', type=int, default=15, help='trial of the target (default: 15)')
    parser.add_argument('--target', type=float, default=0.9,
                        help='mean greedy success wanted at --at (default: 0.9)')
    parser.add_argument('--jobs', type=int, default=None, help='processes (default: cores)')
    parser.add_argument('--env-arg', action='append', default=[], metavar='NAME=VALUE',
                        help="as experiment's (default: the Fig. 5 world)")
    parser.add_argument('--param', action='append', default=[], metavar='ALGO.FIELD=VALUE',
                        help="as experiment's")
    parser.add_argument('--out', type=pathlib.Path,
                        default=ROOT / 'results' / 'first_docking.json')
    args = parser.parse_args(argv)
    if (not 1 <= args.at <= args.trials or args.seeds < 1 or args.set_size < 1
            or args.first_seed < 0):
        parser.error(f'need --first-seed >= 0, --seeds and --set-size >= 1 and 1 <= --at <= '
                     f'--trials, got {args.first_seed}, {args.seeds}, {args.set_size}, '
                     f'{args.at} and {args.trials}')
    try:
        config, _ = parse_args(['--algorithms', args.algorithm]
                               + [f'--env-arg={a}' for a in args.env_arg]
                               + [f'--param={p}' for p in args.param])
    except ConfigError as e:
        parser.error(str(e))
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [(config, args.algorithm, seed, args.trials) for seed in seeds]
    if args.jobs == 1:
        traced = [trace_seed(job) for job in jobs]
    else:
        with multiprocessing.get_context('fork').Pool(args.jobs) as pool:
            traced = pool.map(trace_seed, jobs)  # in the order of jobs: by seed
    first = [k for _, k, _ in traced]
    success = np.array([s for _, _, s in traced])
    g, before = after_first(first, success), before_first(first, success)
    sets = []
    for start in range(0, len(traced), args.set_size):
        part = slice(start, start + args.set_size)
        sets.append({'seeds': [traced[part][0][0], traced[part][-1][0]],
                     **summarise(first[part], success[part], g, before, args.at)})
    pooled = {'seeds': [seeds[0], seeds[-1]],
              **summarise(first, success, g, before, args.at),
              'rate_needed': rate_needed(g, before, args.at, args.target)
              if known_until(g, args.at) else None}
    for s in [*sets, pooled]:
        print(f'seeds {s["seeds"][0]}-{s["seeds"][1]}: {s["docked_by"]} of {s["seeds_n"]} '
              f'docked by trial {args.at}, rate {s["rate"]:.3f} a trial; mean at {args.at} '
              f'{s["mean_at"]:.3f}, recombined {s["expected_at"]}, at most '
              f'{s["perfect_after_at"]:.3f} with success 1 from the first docking on')
    if not known_until(g, args.at):
        print(f'no seed was followed {args.at} trials past its first docking: no rate needed '
              f'is computed (more --trials, or earlier dockings)')
    else:
        needed = pooled['rate_needed']
        print(f'mean {args.target} at trial {args.at} needs a first-docking rate of '
              + (f'{needed:.3f} a trial' if needed is not None else
                 'more than 1 (not reached even by docking in the first trial)')
              + '; success j trials after a first docking: '
              + ' '.join(f'{j}: {v:.2f}' for j, v in enumerate(g[:args.at])))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({
        'algorithm': args.algorithm, 'label': label(args.algorithm), 'env': config.env,
        'env_kwargs': dict(config.env_kwargs), 'trials': args.trials, 'at': args.at,
        'target': args.target, 'after_first': [None if np.isnan(v) else float(v) for v in g],
        'before_first': None if np.isnan(before) else before, 'sets': sets, 'pooled': pooled,
        'runs': [{'seed': s, 'first_docking': k, 'success': v} for s, k, v in traced],
    }, indent=1))
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
