"""Follow one run of `experiment` trial by trial: how its learning trials ended, its policy.

On the Fig. 5 world (or `--env-arg preset=wide`), for one learner and seed, the same run as
`experiment --algorithms NAME` makes for that seed. At each trial of --at it prints the
learning trials since the previous row by outcome, their mean decisions, the greedy success
of run_one's evaluation at that point, and on what fraction of the states with |alpha| <= 30
deg and distance 0.2-1.5 m (2 deg x 0.05 m) the greedy action turns toward the square, the
controller that docks 91.6% of the Fig. 5 world's trials. docs/results.md uses it on LSPI's
slow seed.
"""

from __future__ import annotations

import argparse
import math
import sys

import dock_learning  # noqa: F401  (first: it keeps BLAS single-threaded, before numpy loads)

import numpy as np

from dock_learning.experiment import parse_args
from dock_learning.trace import learning_trace
from dock_sim.ceiling import toward_square

STATES = np.array([[math.radians(a), d] for a in np.arange(-29.0, 30.0, 2.0)
                   for d in np.arange(0.2, 1.5001, 0.05)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--algorithm', default='lspi', help='learner (default: lspi)')
    parser.add_argument('--seed', type=int, default=4, help='seed of the run (default: 4)')
    parser.add_argument('--at', default='35,60,90,120,150,180',
                        help='comma-separated trials to report (default: 35,60,90,120,150,180)')
    parser.add_argument('--env-arg', action='append', default=[], metavar='NAME=VALUE',
                        help="as experiment's (default: the Fig. 5 world)")
    parser.add_argument('--param', action='append', default=[], metavar='ALGO.FIELD=VALUE',
                        help="as experiment's")
    args = parser.parse_args(argv)
    config, _ = parse_args(['--algorithms', args.algorithm]
                           + [f'--env-arg={a}' for a in args.env_arg]
                           + [f'--param={p}' for p in args.param])
    at = [int(t) for t in args.at.split(',')]
    rows = learning_trace(config, args.algorithm, args.seed, at, toward_square, STATES)
    print(f'{args.algorithm}, seed {args.seed}, {config.env} {dict(config.env_kwargs)}')
    print('| after trial | learning trials since the row before, by outcome | mean decisions '
          '| greedy success | greedy action turns toward the square |')
    print('|---|---|---|---|---|')
    for row in rows:
        ends = ', '.join(f'{n} {name}' for name, n in row.outcomes.items())
        print(f'| {row.trial} | {ends} | {row.mean_steps:.1f} | {row.greedy_success:.2f} '
              f'| {row.agreement:.2f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
