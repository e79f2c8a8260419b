"""The sensitivity study of docs/fidelity.md: Fig. 5's ordering against what the paper leaves open.

Runs dock_learning.sweep over its axes (start distance and bearing, control period, actuation
noise, step-reward reading, learning rate), each point the Fig. 5 world with one thing changed,
the four tabular learners on the same seeds; writes results/fidelity/sweep.json and the plot
docs/fidelity.png. Runs on the local process pool, or with --scheduler tcp://HOST:PORT on a Dask
cluster (same results).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import time

import dock_learning  # noqa: F401  (first: it keeps BLAS single-threaded, before numpy loads)

from dock_learning.algorithms import label, TABULAR_ALGORITHMS
from dock_learning.experiment import ExperimentConfig
from dock_learning.sweep import AXES, run_sweep, settings

ROOT = pathlib.Path(__file__).resolve().parents[1]


def plot(rows: list[dict], algorithms: tuple[str, ...], path: pathlib.Path,
         caption: str) -> None:
    """One panel per axis: mean success at the row's trial per learner against the setting.

    A filled marker where Q-learning is below every Dyna learner at that point (the ordering's
    coarse part), an open one where it is not; a cross above the point where the full ordering
    holds too.
    """
    import matplotlib
    matplotlib.use('Agg')
    import textwrap
    from matplotlib import pyplot as plt
    base = next(r for r in rows if r['base'])
    fig, axes = plt.subplots(2, 3, figsize=(12, 7), sharey=True)
    for ax, (axis, points) in zip(axes.ravel(), AXES.items()):
        chosen = [base if p.base else next(r for r in rows if r['axis'] == axis
                                           and r['value'] == p.value) for p in points]
        x = range(len(points))
        for name in algorithms:
            y = [100 * r['success_at'][name] for r in chosen]
            line, = ax.plot(x, y, label=label(name), linewidth=1.2)
            for xi, yi, r in zip(x, y, chosen):
                ax.plot([xi], [yi], 'o', color=line.get_color(), markersize=5,
                        markerfacecolor=line.get_color() if r['q_learning_last'] else 'white')
        for xi, r in zip(x, chosen):
            if r['ordering_holds']:
                ax.plot([xi], [97], 'kx', markersize=6)
        ax.set_xticks(list(x), [p.value + (' *' if p.base else '') for p in points],
                      fontsize=8)
        ax.set_title(axis, fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_ylim(0, 100)
    for ax in axes[:, 0]:
        ax.set_ylabel(f'greedy success at trial {base["at_trial"]} (%)')
    axes[0, -1].legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    fig.text(0.01, 0.01, textwrap.fill(caption, 150), fontsize=7, va='bottom')
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--seeds', type=int, default=5, help='seeds per learner and setting')
    p.add_argument('--trials', type=int, default=300, help='learning trials per run')
    p.add_argument('--eval-every', type=int, default=10, help='learning trials between '
                                                             'evaluations')
    p.add_argument('--eval-trials', type=int, default=100, help='greedy trials per evaluation')
    p.add_argument('--at-trial', type=int, default=100, help='where the ordering is judged')
    p.add_argument('--jobs', type=int, help='local worker processes (default: all cores)')
    p.add_argument('--scheduler', help='Dask scheduler address (tcp://HOST:PORT)')
    p.add_argument('--out', default=str(ROOT / 'results' / 'fidelity'), help='output folder')
    p.add_argument('--plot', default=str(ROOT / 'docs' / 'fidelity.png'), help='plot file')
    p.add_argument('--replot', action='store_true',
                   help='only redraw the plot from the sweep.json in --out')
    args = p.parse_args(argv)
    out = pathlib.Path(args.out)
    if args.replot:
        record = json.loads((out / 'sweep.json').read_text())
        plot(record['rows'], TABULAR_ALGORITHMS, pathlib.Path(args.plot), record['caption'])
        print(f'wrote {args.plot}')
        return 0
    base = ExperimentConfig(algorithms=TABULAR_ALGORITHMS, seeds=args.seeds,
                            trials=args.trials, eval_every=args.eval_every,
                            eval_trials=args.eval_trials)
    started = time.perf_counter()

    def progress(done: int, total: int) -> None:
        print(f'[{done}/{total}] {time.perf_counter() - started:.0f} s', file=sys.stderr,
              flush=True)

    rows = run_sweep(base, settings(), args.at_trial, args.jobs, args.scheduler, progress)
    wall = time.perf_counter() - started
    out.mkdir(parents=True, exist_ok=True)
    caption = (f'Each panel changes one thing of the Fig. 5 world (* its own value); '
               f'{args.seeds} seeds per learner and point, {args.trials} learning trials, a '
               f'greedy evaluation of {args.eval_trials} trials every {args.eval_every}. Filled '
               f'marker: Q-learning below every Dyna learner at trial {args.at_trial}, open: '
               f"not; x: the paper's full ordering (Q-learning < Dyna-Q <= +PS <= +PS+DE) "
               f'holds. scripts/sweep_fidelity.py')
    record = {'config': dataclasses.asdict(base), 'wall_seconds': wall, 'caption': caption,
              'rows': rows}
    (out / 'sweep.json').write_text(json.dumps(record, indent=1, default=float) + '\n')
    plot(rows, TABULAR_ALGORITHMS, pathlib.Path(args.plot), caption)
    for r in rows:
        at = ' '.join(f'{r["success_at"][a]:.2f}' for a in TABULAR_ALGORITHMS)
        print(f'{r["axis"]:<30} {r["value"]:<12} {at}  Q-learning last '
              f'{r["q_learning_last"]}, full ordering {r["ordering_holds"]}')
    print(f'wall {wall:.0f} s; wrote {out / "sweep.json"} and {args.plot}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
