"""Write the measured tables and figures of docs/results.md and docs/fidelity.md from JSON.

Nothing in those tables is typed by hand: this script replaces what stands between the
markers `<!-- BEGIN name -->` and `<!-- END name -->` with tables made from
- the Fig. 5 reproduction: results/bench/learning.json (`make bench`: the learners' tables,
  the targets and the reproduction's time), or an `experiment` summary.json given with --fig5;
- the fixed policies' success rates per world: results/bench/ceilings.json (`make bench`);
- the best cell policy on bins of Table IV's size and finer: results/bench/resolution.json
  (`make bench`, --resolution);
- the harder world: an `experiment --env-arg preset=wide` summary.json (--wide);
- the same Fig. 5 on other seeds: an `experiment --first-seed 20` summary.json (--heldout:
  its learners' table and the targets checked on it);
- how far trials to 80% move with the seeds: scripts/seed_spread.py's JSON (--spread);
- how often the paper's ordering at trial 100 holds on 20 seeds: scripts/seed_spread.py
  --order-at's JSON (--ordering), and how often a learner's mean or median reaches a
  target's level there and in --spread's JSON (seed_spread.py --share);
- LSPI+'s mean at trial 15 split into first dockings and learning after them:
  scripts/first_docking.py's JSON (--first-docking; another learner's beside it in the
  figure, --first-docking-beside);
- the sensitivity study: results/fidelity/sweep.json (scripts/sweep_fidelity.py, --sweep);
and redraws docs/fig5.png, docs/fig5_wide.png and docs/fig5_heldout.png from the summaries,
and docs/first_docking.png from scripts/first_docking.py's JSON.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import sys
from typing import Any

from dock_learning.algorithms import label, PAPER_ALGORITHMS, TABULAR_ALGORITHMS
from dock_learning.experiment import ExperimentConfig, caption_of, plot_curves, trials_to
from dock_learning.first_docking import expected_mean
from dock_learning.spread import FIG5_ORDER, in_order
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAPER = {  # Section V.C, in words and as trials to 80% where the paper gives them
    'lspi_plus': 'about 25 to its best', 'lspi': "about 31 to near LSPI+'s best",
    'q_learning': '223 to 80%', 'dyna_q': '180 to 80%',
    'dyna_q_ps': 'between Dyna-Q and LSPI', 'dyna_q_ps_de': 'between Dyna-Q+PS and LSPI',
}
POINTS = (15, 35, 100)
"""Evaluation points of the tables: LSPI+'s and LSPI's targets (15, 35), the ordering's (100)."""
MEDIAN_AT = 35
"""The median's column: LSPI's target is a median at 35 trials."""
BELOW_HALF_AT = 100
"""The column of seeds below 0.5: at the ordering's point, where one such seed moves a mean."""


def never(value: int | None) -> str:
    return 'never' if value is None else str(value)


def value_at(entry: dict[str, Any], trials: int, series: str = 'success_mean') -> float | None:
    """A curve's value at an evaluation point, or None if the curve has none there."""
    c = entry['curve']
    return c[series][c['trials'].index(trials)] if trials in c['trials'] else None


def at(entry: dict[str, Any], trials: int) -> str:
    """Mean +- 95% half-width at an evaluation point, or '' if the curve has none there."""
    mean = value_at(entry, trials)
    if mean is None:
        return ''
    return f'{mean:.2f} +- {value_at(entry, trials, "success_ci95"):.2f}'


def median(entry: dict[str, Any], trials: int) -> str:
    """The median over seeds at an evaluation point, or '' if the curve has none there."""
    value = value_at(entry, trials, 'success_median')
    return '' if value is None else f'{value:.2f}'


def below_half(entry: dict[str, Any], trials: int) -> str:
    """How many seeds are below 0.5 at an evaluation point, or '' if the summary has no count."""
    c = entry['curve']
    if 'seeds_below_half' not in c or trials not in c['trials']:
        return ''
    return f"{c['seeds_below_half'][c['trials'].index(trials)]} of {entry['seeds']}"


def first(entry: dict[str, Any], level: float, series: str = 'success_mean') -> int | None:
    """The first evaluation point at which a curve reaches level, or None."""
    c = entry['curve']
    return trials_to(c['trials'], c[series], level)


def near_best(entry: dict[str, Any], margin: float = 0.02) -> int | None:
    """The first evaluation point whose mean is within margin of the final mean."""
    return first(entry, entry['curve']['success_mean'][-1] - margin)


def learner_table(summary: dict[str, Any], points: tuple[int, ...] = POINTS) -> str:
    """Trials to 80% (first, sustained), to 90%, means at points and at the end, the paper."""
    final = summary['algorithms'][next(iter(summary['algorithms']))]['curve']['trials'][-1]
    head = ['learner', 'first 80%', '80% sustained (3 in a row)', 'first 90%',
            *[f'mean at {p}' for p in points], f'final ({final})', f'median at {MEDIAN_AT}',
            f'seeds below 0.5 at {BELOW_HALF_AT}', 'paper (Section V.C)']
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for name, e in summary['algorithms'].items():
        lines.append('| ' + ' | '.join([
            e.get('label', label(name)), never(e['trials_to_80']),
            never(e['trials_to_80_sustained']), never(e['trials_to_90']),
            *[at(e, p) for p in points], at(e, e['curve']['trials'][-1]),
            median(e, MEDIAN_AT), below_half(e, BELOW_HALF_AT), PAPER.get(name, '')]) + ' |')
    return '\n'.join(lines)


def targets_table(summary: dict[str, Any]) -> str:
    """The reproduction's targets, each checked on the run's figures."""
    a = summary['algorithms']
    missing = sorted(set(PAPER_ALGORITHMS) - set(a))
    if missing:
        return f'(not in this run: {", ".join(missing)})'
    sus = {n: a[n]['trials_to_80_sustained'] for n in TABULAR_ALGORITHMS}
    c100 = {n: value_at(a[n], 100) for n in PAPER_ALGORITHMS}
    half = {n: value_at(a[n], 100, 'success_ci95') for n in ('q_learning', 'lspi')}

    def within(v, lo, hi):
        return v is not None and lo <= v <= hi

    def no_later(x, y):
        return x is not None and (y is None or x <= y)

    q, d, ps, de = (sus[n] for n in TABULAR_ALGORITHMS)
    lspi_90 = first(a['lspi'], 0.9, 'success_median')
    last = a['lspi']['curve']['trials'][-1]  # the median LSPI ends at, beside the one at 35
    plus_90 = first(a['lspi_plus'], 0.9)
    best = {n: near_best(a[n]) for n in ('lspi', 'lspi_plus')}
    v = [c100[n] for n, _ in FIG5_ORDER]
    rows = [
        ('Q-learning sustains 80% within 150-300 trials (paper 223)', never(q),
         within(q, 150, 300)),
        ('Dyna-Q sustains 80% within 100-240 (paper 180), before Q-learning', never(d),
         within(d, 100, 240) and no_later(d, q) and d != q),
        ('Dyna-Q+PS no later than Dyna-Q', never(ps), no_later(ps, d)),
        ('Dyna-Q+PS+DE no later than Dyna-Q', never(de), no_later(de, d)),
        ('LSPI median greedy success >= 0.9 by trial 35 (paper about 31)',
         f'first at {never(lspi_90)}; median at 35: '
         f'{value_at(a["lspi"], 35, "success_median"):.2f}, at {last}: '
         f'{a["lspi"]["curve"]["success_median"][-1]:.2f}',
         lspi_90 is not None and lspi_90 <= 35),
        ("LSPI+ (the paper's information) mean >= 0.9 by trial 15 (paper about 25)",
         f'first at {never(plus_90)}; mean at 15: {value_at(a["lspi_plus"], 15):.2f}',
         plus_90 is not None and plus_90 <= 15),
        ('LSPI+ within 0.02 of its final mean no later than LSPI',
         f'{never(best["lspi_plus"])} / {never(best["lspi"])}',
         no_later(best['lspi_plus'], best['lspi'])),
        ('at trial 100: Q-learning < Dyna-Q <= Dyna-Q+PS <= Dyna-Q+PS+DE < LSPI <= LSPI+',
         ' / '.join(f'{x:.3f}' for x in v),
         in_order(v)),
        ("at trial 100: Q-learning's and LSPI's 95% intervals apart",
         f'{c100["q_learning"]:.2f} +- {half["q_learning"]:.2f} / '
         f'{c100["lspi"]:.2f} +- {half["lspi"]:.2f}',
         c100['q_learning'] + half['q_learning'] < c100['lspi'] - half['lspi']),
    ]
    lines = ['| target | measured | met? |', '|---|---|---|']
    lines += [f'| {t} | {m} | {"yes" if ok else "**no**"} |' for t, m, ok in rows]
    return '\n'.join(lines)


def spread_table(spread: dict[str, Any]) -> str:
    """Trials to a sustained 80% per set of seeds and over draws of runs (seed_spread.py)."""
    learners = spread['learners']
    names = list(learners)
    sets = [f'seeds {a}-{b}' for a, b in (s['seeds'] for s in learners[names[0]]['sets'])]
    lines = ['| learner | ' + ' | '.join(f'80% sustained, {s}' for s in sets)
             + f' | middle 95% of {spread["sample"]}-run draws (median) | draws never at 80% |',
             '|---|' + '---|' * (len(sets) + 2)]
    for e in learners.values():
        d = e['draws']
        lines.append(f'| {e["label"]} | '
                     + ' | '.join(never(s['sustained_80']) for s in e['sets'])
                     + f' | {never(d["low"])}-{never(d["high"])} ({never(d["median"])}) | '
                       f'{d["never"]:.1%} |')
    return '\n'.join(lines)


def ordering_table(spread: dict[str, Any]) -> str:
    """seed_spread.py --order-at: how often each step of the paper's ordering holds."""
    o = spread['ordering']
    head = [f'{p["lower"]} {p["op"]} {p["upper"]}' for p in o['pairs']] + ['all six in order']
    lines = ['| at trial ' + str(o['at']) + ' | ' + ' | '.join(head) + ' |',
             '|---|' + '---|' * len(head),
             f'| share of {spread["draws"]} draws of {spread["sample"]} of the {o["runs"]} '
             'seeds | ' + ' | '.join(f'{p["share"]:.2f}' for p in o['pairs'])
             + f' | {o["share"]:.2f} |']
    return '\n'.join(lines)


def shares_table(spread: dict[str, Any]) -> str:
    """seed_spread.py --share: how often a draw of seeds reaches each level asked for."""
    runs = {share['runs'] for share in spread['shares']}
    over = f'all {runs.pop()} seeds' if len(runs) == 1 else 'all the seeds'
    lines = [f'| figure | over {over} | share of {spread["draws"]} draws of '
             f'{spread["sample"]} seeds at the level or above |', '|---|---|---|']
    for share in spread['shares']:
        lines.append(f'| {share["learner"]} {share["statistic"]} at trial {share["at"]} >= '
                     f'{share["level"]:g} | {share["value"]:.3f} | {share["share"]:.2f} |')
    return '\n'.join(lines)


def first_docking_table(record: dict[str, Any]) -> str:
    """scripts/first_docking.py's split of a mean at trial N: first dockings, learning after."""
    at, target = record['at'], record['target']

    def fraction(value: float | None) -> str:
        return '' if value is None else f'{value:.2f}'

    lines = [f'| seeds | first docked within {at} trials | first-docking rate per learning '
             f'trial | mean at {at}, measured | mean at {at}, from the rate and the learning '
             f'after a first docking | mean at {at} at that rate, docking always from the '
             f'first docking on |', '|---|---|---|---|---|---|']
    for s in [*record['sets'], record['pooled']]:
        lines.append(f'| {s["seeds"][0]}-{s["seeds"][1]} | {s["docked_by"]} of {s["seeds_n"]} '
                     f'| {s["rate"]:.3f} | {s["mean_at"]:.2f} | {fraction(s["expected_at"])} '
                     f'| {s["perfect_after_at"]:.2f} |')
    needed = record['pooled']['rate_needed']
    lines.append(f'| needed for a mean of {target} | | '
                 f'{"over 1" if needed is None else f"{needed:.3f}"} | | {target} | |')
    g = record['after_first'][:at]
    lines += ['', '| trials after the first docking | ' + ' | '.join(map(str, range(len(g))))
              + ' |', '|---|' + '---|' * len(g),
              '| mean greedy success | ' + ' | '.join(fraction(v) for v in g) + ' |']
    return '\n'.join(lines)


def first_docking_figure(record: dict[str, Any], out: pathlib.Path,
                         random_rate: float | None = None,
                         beside: dict[str, Any] | None = None) -> None:
    """Learning after a first docking, and the mean at trial N against the first-docking rate.

    Left: g, the mean greedy success j trials after a seed's first docking, and the g of
    another learner's record (beside) for comparison. Right: the mean at record['at'] that
    first dockings at each rate would give with record's learning, and with docking always
    from the first docking on; each set of seeds at its measured rate and mean, a random
    policy's rate (random_rate) and the target as lines.
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt
    at, target = record['at'], record['target']

    def after_first(r: dict[str, Any]) -> np.ndarray:
        return np.array([np.nan if v is None else v for v in r['after_first']], dtype=float)

    g = after_first(record)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r, color in ((record, 'C0'), *([(beside, 'C2')] if beside else [])):
        left.plot(100 * after_first(r), marker='o', markersize=3, color=color,
                  label='{} (seeds {}-{})'.format(r['label'], *r['pooled']['seeds']))
    left.axhline(100 * target, color='k', linestyle=':', linewidth=1,
                 label=f"{100 * target:.0f}%, the target of {record['label']}'s mean after "
                       f'{at} trials')
    left.set_xlabel("learning trials after a seed's first docking")
    left.set_ylabel('mean greedy success (%)')
    left.set_title('learning after the first docking', fontsize=10)
    rates = np.linspace(0.0, 0.6, 121)
    before = float('nan') if record['before_first'] is None else record['before_first']
    for curve, text, style in ((g[:at], f"with {record['label']}'s learning on the left", '-'),
                               (np.ones(at), 'docking always from the first docking on', '--')):
        right.plot(rates, [100 * expected_mean(r, curve, before, at) for r in rates],
                   linestyle=style, color='C0', label=text)
    for s, marker in zip([*record['sets'], record['pooled']], 'osD^v'):
        right.plot(s['rate'], 100 * s['mean_at'], marker=marker, linestyle='none', color='C1',
                   label=f'seeds {s["seeds"][0]}-{s["seeds"][1]}, measured')
    right.axhline(100 * target, color='k', linestyle=':', linewidth=1)
    if random_rate is not None:
        right.axvline(random_rate, color='grey', linestyle='-.', linewidth=1,
                      label=f'a random policy ({random_rate:.3f} a trial)')
    right.set_xlabel('first-docking rate per learning trial')
    right.set_ylabel(f'mean greedy success after {at} trials (%)')
    right.set_title(f"{record['label']}: the mean after {at} trials and how soon seeds first "
                    'dock', fontsize=10)
    for ax in (left, right):
        ax.set_ylim(0, 102)
        ax.grid(alpha=0.3)
        ax.legend(loc='lower right', fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def runtime_table(record: dict[str, Any], cores: int) -> str:
    """The bench's reproduction times (results/bench/learning.json's results) as a table.

    CPU time over the cores is what the wall time would be on that many free cores with the
    work spread evenly: a bound from below, not a measurement of it.
    """
    c = record['config']
    lines = ['| run | wall (s) | CPU time (s) | CPU time / cores (s) | load average (1 min) '
             'before / after | worker processes | target |', '|---|---|---|---|---|---|---|']
    for key, what, target in (
            ('reproduction', f'the {len(c["algorithms"]) - 1} learners of Fig. 5', '< 120'),
            ('known_task', f'{label(c["algorithms"][-1])}, after it', '')):
        t = record[key]
        lines.append(f'| {what} x {c["seeds"]} seeds x {c["trials"]} trials | '
                     f'{t["wall_s"]:.0f} | {t["cpu_s"]:.0f} | {t["cpu_s"] / cores:.0f} | '
                     f'{t["load_before"]:.1f} / {t["load_after"]:.1f} | {record["jobs"]} | '
                     f'{target} |')
    return '\n'.join(lines)


def ceilings_table(ceilings: dict[str, dict[str, float]]) -> str:
    head = ['world (start preset)', *next(iter(ceilings.values()))]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    lines += ['| ' + ' | '.join([w, *[f'{v:.3f}' for v in e.values()]]) + ' |'
              for w, e in ceilings.items()]
    return '\n'.join(lines)


def resolution_table(resolution: dict[str, Any]) -> str:
    """The best policy constant on bins of each size, against the optimal policy."""
    lines = ['| alpha step | distance step | cells | optimal policy projected onto them '
             '| best policy on them | of the optimal policy |', '|---|---|---|---|---|---|']
    optimal = resolution['optimal policy']
    lines += [f'| {r["alpha_step_deg"]:g} deg | {r["distance_step_m"]:g} m | {r["cells"]} | '
              f'{r["projected"]:.3f} | {r["best"]:.3f} +- {r["ci95"]:.3f} | '
              f'{r["best"] - optimal:+.3f} |' for r in resolution['rows']]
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
        return r['summary'], {**r, 'cpus': data['machine']['cpus']}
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
    p.add_argument('--heldout', default=str(ROOT / 'results' / 'fig5_heldout' / 'summary.json'),
                   help='Fig. 5 on seeds other than the reported ones')
    p.add_argument('--spread', default=str(ROOT / 'results' / 'fig5_spread.json'),
                   help="scripts/seed_spread.py's JSON")
    p.add_argument('--ordering', default=str(ROOT / 'results' / 'fig5_100seeds_spread.json'),
                   help="scripts/seed_spread.py --order-at's JSON")
    p.add_argument('--first-docking', default=str(ROOT / 'results' / 'first_docking.json'),
                   help="scripts/first_docking.py's JSON")
    p.add_argument('--first-docking-beside',
                   default=str(ROOT / 'results' / 'first_docking_lspi.json'),
                   help="another learner's first_docking.py JSON, whose learning after the "
                        'first docking is drawn beside (if the file exists)')
    p.add_argument('--sweep', default=str(ROOT / 'results' / 'fidelity' / 'sweep.json'))
    p.add_argument('--ceilings', default=str(ROOT / 'results' / 'bench' / 'ceilings.json'),
                   help="the bench's fixed-policy success rates per world")
    p.add_argument('--resolution',
                   default=str(ROOT / 'results' / 'bench' / 'resolution.json'),
                   help="the bench's best cell policies by bin size")
    p.add_argument('--extra', action='append', default=[], metavar='BLOCK=SUMMARY',
                   help="a learner table from another experiment's summary.json into the "
                        'block of that name in docs/results.md (repeatable)')
    args = p.parse_args(argv)
    blocks, figures = {}, {}
    fig5_path, wide_path = pathlib.Path(args.fig5), pathlib.Path(args.wide)
    heldout_path = pathlib.Path(args.heldout)
    if fig5_path.exists():
        summary, bench = load_summary(fig5_path)
        blocks.update(fig5=learner_table(summary), targets=targets_table(summary))
        if bench:
            blocks['runtime'] = runtime_table(bench, bench['cpus'])
        figures['fig5.png'] = summary
    if wide_path.exists():
        wide = load_summary(wide_path)[0]
        blocks['wide'] = learner_table(wide)
        figures['fig5_wide.png'] = wide
    if heldout_path.exists():
        heldout = load_summary(heldout_path)[0]
        blocks.update(heldout=learner_table(heldout), heldout_targets=targets_table(heldout))
        figures['fig5_heldout.png'] = heldout
    spread_path, ordering_path = pathlib.Path(args.spread), pathlib.Path(args.ordering)
    for path, name, table in ((spread_path, 'spread', spread_table),
                              (ordering_path, 'ordering', ordering_table)):
        if path.exists():
            spread = json.loads(path.read_text())
            blocks[name] = table(spread)
            if 'shares' in spread:
                blocks[f'{name}_shares'] = shares_table(spread)
    ceilings_path = pathlib.Path(args.ceilings)
    ceilings = (json.loads(ceilings_path.read_text())['results'] if ceilings_path.exists()
                else None)
    first_docking_path = pathlib.Path(args.first_docking)
    first_docking = None
    if first_docking_path.exists():
        first_docking = json.loads(first_docking_path.read_text())
        blocks['first_docking'] = first_docking_table(first_docking)
    for path in (fig5_path, wide_path, heldout_path, spread_path, ordering_path,
                 first_docking_path):
        if not path.exists():
            print(f'{path} not found: its blocks and figure are left as they are')
    for item in args.extra:
        name, _, path = item.partition('=')
        blocks[name] = learner_table(load_summary(pathlib.Path(path))[0])
    fill(ROOT / 'docs' / 'results.md', blocks)
    written = sorted(blocks)
    for name, data in figures.items():
        figure(data, ROOT / 'docs' / name)
    if first_docking is not None:
        # The random policy's docking rate in the traced runs' world, where the bench has it.
        world = (ceilings or {}).get(first_docking['env_kwargs'].get('preset', ''), {})
        beside_path = pathlib.Path(args.first_docking_beside)
        beside = json.loads(beside_path.read_text()) if beside_path.exists() else None
        first_docking_figure(first_docking, ROOT / 'docs' / 'first_docking.png',
                             world.get('random policy'), beside)
        figures['first_docking.png'] = first_docking
    blocks = {}
    if ceilings is not None:
        blocks['ceilings'] = ceilings_table(ceilings)
    resolution_path = pathlib.Path(args.resolution)
    if resolution_path.exists():
        blocks['resolution'] = resolution_table(
            json.loads(resolution_path.read_text())['results'])
    sweep_path = pathlib.Path(args.sweep)
    if sweep_path.exists():
        blocks['sweep'] = sweep_table(json.loads(sweep_path.read_text()))
    fill(ROOT / 'docs' / 'fidelity.md', blocks)
    print(f'wrote docs/results.md ({", ".join(written)}), docs/fidelity.md'
          + ''.join(f', docs/{name}' for name in figures))
    return 0


if __name__ == '__main__':
    sys.exit(main())
