"""Write the measured tables and figures of docs/results.md and docs/fidelity.md from JSON.

Nothing in those tables is typed by hand: this script replaces what stands between the
markers `<!-- BEGIN name -->` and `<!-- END name -->` with tables made from
- the Fig. 5 reproduction: results/bench/learning.json (`make bench`), or an `experiment`
  summary.json given with --fig5;
- the fixed policies' success rates per world: results/bench/ceilings.json (`make bench`);
- the harder world: an `experiment --env-arg preset=wide` summary.json (--wide);
- the sensitivity study: results/fidelity/sweep.json (scripts/sweep_fidelity.py, --sweep);
and redraws docs/fig5.png and docs/fig5_wide.png from the summaries.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import sys
from typing import Any

from dock_learning.algorithms import label, TABULAR_ALGORITHMS
from dock_learning.experiment import ExperimentConfig, caption_of, plot_curves

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAPER = {  # Section V.C, in words and as trials to 80% where the paper gives them
    'lspi_plus': 'about 25 to its best', 'lspi': "about 31 to near LSPI+'s best",
    'q_learning': '223 to 80%', 'dyna_q': '180 to 80%',
    'dyna_q_ps': 'between Dyna-Q and LSPI', 'dyna_q_ps_de': 'between Dyna-Q+PS and LSPI',
}


def never(value: int | None) -> str:
    return 'never' if value is None else str(value)


def at(entry: dict[str, Any], trials: int) -> str:
    """Mean +- 95% half-width at an evaluation point, or '' if the curve has none there."""
    c = entry['curve']
    if trials not in c['trials']:
        return ''
    i = c['trials'].index(trials)
    return f'{c["success_mean"][i]:.2f} +- {c["success_ci95"][i]:.2f}'


def learner_table(summary: dict[str, Any], points: tuple[int, ...]) -> str:
    """Trials to 80% (first, sustained), to 90%, means at points, the paper's figure."""
    head = ['learner', 'first 80%', '80% sustained (3 in a row)', 'first 90%',
            *[f'mean at {p}' for p in points], 'paper (Section V.C)']
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for name, e in summary['algorithms'].items():
        lines.append('| ' + ' | '.join([
            e.get('label', label(name)), never(e['trials_to_80']),
            never(e['trials_to_80_sustained']), never(e['trials_to_90']),
            *[at(e, p) for p in points], PAPER.get(name, '')]) + ' |')
    return '\n'.join(lines)


def targets_table(summary: dict[str, Any]) -> str:
    """The tabular learners' targets of the reproduction, each checked on the figures."""
    a = summary['algorithms']
    if not set(TABULAR_ALGORITHMS) <= set(a):
        return '(the tabular learners were not in this run)'
    sus = {n: a[n]['trials_to_80_sustained'] for n in TABULAR_ALGORITHMS}
    c100 = {n: a[n]['curve']['success_mean'][a[n]['curve']['trials'].index(100)]
            for n in TABULAR_ALGORITHMS}

    def within(v, lo, hi):
        return v is not None and lo <= v <= hi

    def no_later(x, y):
        return x is not None and (y is None or x <= y)

    q, d, ps, de = (sus[n] for n in TABULAR_ALGORITHMS)
    rows = [
        ('Q-learning sustains 80% within 150-300 trials (paper 223)', never(q),
         within(q, 150, 300)),
        ('Dyna-Q sustains 80% within 100-240 (paper 180), before Q-learning', never(d),
         within(d, 100, 240) and no_later(d, q) and d != q),
        ('Dyna-Q+PS no later than Dyna-Q', never(ps), no_later(ps, d)),
        ('Dyna-Q+PS+DE no later than Dyna-Q', never(de), no_later(de, d)),
        ('at trial 100: Q-learning < Dyna-Q <= Dyna-Q+PS <= Dyna-Q+PS+DE',
         ' / '.join(f'{c100[n]:.3f}' for n in TABULAR_ALGORITHMS),
         c100['q_learning'] < c100['dyna_q'] <= c100['dyna_q_ps'] <= c100['dyna_q_ps_de']),
    ]
    lines = ['| target | measured | met? |', '|---|---|---|']
    lines += [f'| {t} | {m} | {"yes" if ok else "**no**"} |' for t, m, ok in rows]
    return '\n'.join(lines)


def ceilings_table(ceilings: dict[str, dict[str, float]]) -> str:
    head = ['world (start preset)', *next(iter(ceilings.values()))]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    lines += ['| ' + ' | '.join([w, *[f'{v:.3f}' for v in e.values()]]) + ' |'
              for w, e in ceilings.items()]
    return '\n'.join(lines)


def sweep_table(sweep: dict[str, Any]) -> str:
    names = TABULAR_ALGORITHMS
    head = ['axis', 'value', *[f'{label(n)} at {sweep["rows"][0]["at_trial"]}' for n in names],
            *[f'{label(n)} 80% sustained' for n in names], 'Q-learning last',
            'full ordering']
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for r in sweep['rows']:
        lines.append('| ' + ' | '.join([
            r['axis'], r['value'], *[f'{r["success_at"][n]:.2f}' for n in names],
            *[never(r['trials_to_80_sustained'][n]) for n in names],
            'yes' if r['q_learning_last'] else '**no**',
            'yes' if r['ordering_holds'] else 'no']) + ' |')
    return '\n'.join(lines)


def fill(path: pathlib.Path, blocks: dict[str, str]) -> None:
    """Replace each marked block of path; a marker missing from the file is an error."""
    text = path.read_text()
    for name, body in blocks.items():
        pattern = re.compile(rf'(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)', re.S)
        if not pattern.search(text):
            raise SystemExit(f'{path}: no <!-- BEGIN {name} --> ... <!-- END {name} --> block')
        text = pattern.sub(lambda m, body=body: m.group(1) + body + '\n' + m.group(2), text)
    path.write_text(text)


def load_summary(path: pathlib.Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """(summary, extras) from a bench learning.json or an experiment summary.json."""
    data = json.loads(path.read_text())
    if 'results' in data:  # results/bench/learning.json
        r = data['results']
        return r['summary'], r
    return data, {}


def figure(summary: dict[str, Any], out: pathlib.Path) -> None:
    config = ExperimentConfig(**{k: tuple(tuple(x) if isinstance(x, list) else x for x in v)
                                 if isinstance(v, list) else v
                                 for k, v in summary['config'].items()})
    plot_curves(summary, out, summary.get('ceilings') or {}, caption_of(config))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--fig5', default=str(ROOT / 'results' / 'bench' / 'learning.json'))
    p.add_argument('--wide', default=str(ROOT / 'results' / 'wide' / 'summary.json'))
    p.add_argument('--sweep', default=str(ROOT / 'results' / 'fidelity' / 'sweep.json'))
    p.add_argument('--ceilings', default=str(ROOT / 'results' / 'bench' / 'ceilings.json'),
                   help="the bench's fixed-policy success rates per world")
    p.add_argument('--extra', action='append', default=[], metavar='BLOCK=SUMMARY',
                   help="a learner table from another experiment's summary.json into the "
                        'block of that name in docs/results.md (repeatable)')
    args = p.parse_args(argv)
    points = (50, 100, 200, 300)
    summary, _ = load_summary(pathlib.Path(args.fig5))
    wide, _ = load_summary(pathlib.Path(args.wide))
    blocks = {
        'fig5': learner_table(summary, points),
        'targets': targets_table(summary),
        'wide': learner_table(wide, points),
    }
    for item in args.extra:
        name, _, path = item.partition('=')
        blocks[name] = learner_table(load_summary(pathlib.Path(path))[0], points)
    fill(ROOT / 'docs' / 'results.md', blocks)
    figure(summary, ROOT / 'docs' / 'fig5.png')
    figure(wide, ROOT / 'docs' / 'fig5_wide.png')
    blocks = {}
    ceilings_path = pathlib.Path(args.ceilings)
    if ceilings_path.exists():
        blocks['ceilings'] = ceilings_table(json.loads(ceilings_path.read_text())['results'])
    sweep_path = pathlib.Path(args.sweep)
    if sweep_path.exists():
        blocks['sweep'] = sweep_table(json.loads(sweep_path.read_text()))
    fill(ROOT / 'docs' / 'fidelity.md', blocks)
    print('wrote docs/results.md, docs/fidelity.md, docs/fig5.png, docs/fig5_wide.png')
    return 0


if __name__ == '__main__':
    sys.exit(main())
