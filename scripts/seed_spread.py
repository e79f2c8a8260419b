"""How far each learner's trials to 80% move with the seeds, from experiment's runs.csv files.

For each learner in the files: where its mean holds 80% (three evaluations in a row) on each
file's seeds, and the middle 95% of the same figure over 20-run draws with replacement from
all its runs (dock_learning.spread). docs/results.md runs it on the Fig. 5 runs of seeds 0-19
and 20-39; `write_results.py` makes its table from the JSON this writes. With --order-at T it
also draws the same seeds for the six learners of Fig. 5 and tells how often their means at
trial T are in the paper's order, and each neighbouring pair (dock_learning.spread.FIG5_ORDER).
With --share NAME:STATISTIC:TRIAL:LEVEL (repeatable) it tells, over the same draws, how often
a learner's mean or median at a trial reaches a level, as a target asks
(dock_learning.spread.level_share).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

import dock_learning  # noqa: F401  (first: it keeps BLAS single-threaded, before numpy loads)

from dock_learning.algorithms import ALGORITHMS, label, PAPER_ALGORITHMS
from dock_learning.experiment import trials_sustained
from dock_learning.spread import (crossing_spread, FIG5_ORDER, level_share, order_shares,
                                  read_runs, STATISTICS)

ROOT = pathlib.Path(__file__).resolve().parents[1]


def success_at(runs: dict, name: str, trial: int, option: str):
    """Each run's success at one evaluation of read_runs' name; option names what asked."""
    trials, success, _ = runs[name]
    if trial not in trials:
        raise ValueError(f'{option}: {name} is evaluated at trials {trials[0]}, {trials[1]}, '
                         f'... {trials[-1]} only')
    return success[:, trials.index(trial)]


def ordering_at(runs: dict, trial: int, sample: int, draws: int) -> dict:
    """order_shares at one evaluation of read_runs' runs, with each learner's mean over all."""
    at_trial, seeds = {}, {}
    for name, _ in FIG5_ORDER:
        if name not in runs:
            raise ValueError(f'--order-at needs runs of every Fig. 5 learner; none of {name}')
        seeds[name] = runs[name][2]
        at_trial[name] = success_at(runs, name, trial, f'--order-at {trial}')
    if len({tuple(s) for s in seeds.values()}) > 1:
        raise ValueError('--order-at needs the same seeds for every learner')
    chain, pairs = order_shares(at_trial, FIG5_ORDER, sample, draws)
    return {'at': trial, 'runs': len(seeds['lspi']),
            'means': {label(n): float(at_trial[n].mean()) for n, _ in FIG5_ORDER},
            'share': chain,
            'pairs': [{'lower': label(a), 'op': op, 'upper': label(b), 'share': share}
                      for ((a, op), (b, _)), share in zip(zip(FIG5_ORDER, FIG5_ORDER[1:]),
                                                          pairs)]}


def share_of(runs: dict, spec: str, sample: int, draws: int) -> dict:
    """level_share for one --share NAME:STATISTIC:TRIAL:LEVEL, with the figure over all runs."""
    parts = spec.split(':')
    if len(parts) != 4:
        raise ValueError(f'--share {spec}: give NAME:STATISTIC:TRIAL:LEVEL, e.g. '
                         'lspi:median:35:0.9')
    name, statistic, trial_text, level_text = parts
    if name not in runs:
        raise ValueError(f'--share {spec}: no runs of {name}; the files have '
                         f'{", ".join(sorted(runs))}')
    if statistic not in STATISTICS:
        raise ValueError(f'--share {spec}: the statistic must be one of '
                         f'{", ".join(STATISTICS)}')
    try:
        trial, level = int(trial_text), float(level_text)
    except ValueError:
        raise ValueError(f'--share {spec}: TRIAL must be an integer and LEVEL a number') from None
    values = success_at(runs, name, trial, f'--share {spec}')
    return {'learner': label(name), 'statistic': statistic, 'at': trial, 'level': level,
            'runs': len(values), 'value': float(STATISTICS[statistic](values)),
            'share': level_share(values, statistic, level, sample, draws)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', action='append', required=True, type=pathlib.Path,
                        metavar='RUNS_CSV', help="an experiment's runs.csv (repeatable; each "
                                                 'its own seeds)')
    parser.add_argument('--sample', type=int, default=20, help='runs per draw (default: 20)')
    parser.add_argument('--draws', type=int, default=2000, help='draws (default: 2000)')
    parser.add_argument('--order-at', type=int, metavar='TRIAL',
                        help="also how often the Fig. 5 learners' means at this trial are in "
                             "the paper's order, over the same draws of seeds")
    parser.add_argument('--share', action='append', default=[],
                        metavar='NAME:STATISTIC:TRIAL:LEVEL',
                        help="also how often a learner's mean or median at a trial reaches a "
                             'level, over the same draws (repeatable; e.g. lspi:median:35:0.9)')
    parser.add_argument('--out', type=pathlib.Path,
                        default=ROOT / 'results' / 'fig5_spread.json')
    args = parser.parse_args(argv)
    try:
        everything = read_runs(args.runs)
        per_file = [read_runs([path]) for path in args.runs]
        ordering = None if args.order_at is None else ordering_at(
            everything, args.order_at, args.sample, args.draws)
        shares = [share_of(everything, spec, args.sample, args.draws) for spec in args.share]
    except (OSError, ValueError, KeyError) as e:
        print(f'seed_spread: error: {e}', file=sys.stderr)
        return 2
    learners = {}
    # The paper's learners in the Fig. 5 table's order, then any other.
    for name in sorted(everything, key=lambda n: (n not in PAPER_ALGORITHMS,
                                                  list(ALGORITHMS).index(n))):
        trials, success, seeds = everything[name]
        sets = []
        for runs in per_file:
            if name in runs:
                t, s, set_seeds = runs[name]
                sets.append({'seeds': [min(set_seeds), max(set_seeds)],
                             'sustained_80': trials_sustained(t, s.mean(axis=0), 0.8)})
        spread = crossing_spread(success, trials, 0.8, args.sample, args.draws)
        learners[name] = {'label': label(name), 'runs': len(seeds), 'sets': sets,
                          'draws': {'low': spread.low, 'median': spread.median,
                                    'high': spread.high, 'never': spread.never}}
        print(f'{label(name):<24} ' + ' '.join(
            f'seeds {s["seeds"][0]}-{s["seeds"][1]}: {s["sustained_80"]}' for s in sets)
            + f'; {args.sample} of {len(seeds)} drawn: {spread.low}-{spread.high} '
              f'(median {spread.median}, never {spread.never:.3f})')
    record = {'sample': args.sample, 'draws': args.draws, 'files': [str(p) for p in args.runs],
              'learners': learners}
    if ordering is not None:
        record['ordering'] = ordering
        print(f'means at trial {ordering["at"]} in the paper\'s order in '
              f'{ordering["share"]:.3f} of the draws; ' + ', '.join(
                  f'{p["lower"]} {p["op"]} {p["upper"]}: {p["share"]:.3f}'
                  for p in ordering['pairs']))
    if shares:
        record['shares'] = shares
    for share in shares:
        print(f'{share["learner"]} {share["statistic"]} at trial {share["at"]} >= '
              f'{share["level"]}: {share["share"]:.3f} of the draws (all {share["runs"]} '
              f'runs: {share["value"]:.3f})')
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=1))
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
