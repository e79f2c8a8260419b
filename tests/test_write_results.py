"""scripts/write_results.py, and the scripts whose JSON it tables: seed_spread, first_docking."""

import importlib.util
import json
import pathlib

from dock_learning.algorithms import label
from dock_learning.experiment import parse_args, trials_sustained, trials_to
from dock_learning.trace import learning_trace
from dock_sim.ceiling import toward_square
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def script(name: str):
    """scripts/NAME.py loaded as a module, to call its functions and main()."""
    spec = importlib.util.spec_from_file_location(name, ROOT / 'scripts' / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


write_results = script('write_results')
TRIALS = list(range(0, 301, 5))
# Each made-up curve rises linearly from 0 to a level, reached at a trial: (trial, level).
# These meet every target (Q-learning's 80% at 190, Dyna-Q's at 140, ..., LSPI's 0.9 at 30).
MEETS = {'q_learning': (200, 0.85), 'dyna_q': (150, 0.88), 'dyna_q_ps': (120, 0.89),
         'dyna_q_ps_de': (100, 0.90), 'lspi': (30, 0.92), 'lspi_plus': (10, 0.95),
         'lspi_plus_known_task': (5, 0.97)}


def entry(name: str, step: int, level: float) -> dict:
    mean = [level * min(1.0, t / step) for t in TRIALS]
    return {'label': label(name), 'trials_to_80': trials_to(TRIALS, mean, 0.8),
            'trials_to_80_sustained': trials_sustained(TRIALS, mean, 0.8),
            'trials_to_90': trials_to(TRIALS, mean, 0.9),
            'curve': {'trials': TRIALS, 'success_mean': mean, 'success_median': mean,
                      'success_ci95': [0.01] * len(TRIALS)}}


def summary(**changed: tuple[int, float]) -> dict:
    return {'algorithms': {n: entry(n, *changed.get(n, v)) for n, v in MEETS.items()}}


def verdicts(table: str) -> list[str]:
    return [line.rsplit('|', 2)[1].strip() for line in table.splitlines()[2:]]


def test_every_target_is_met_by_curves_that_meet_it() -> None:
    assert verdicts(write_results.targets_table(summary())) == ['yes'] * 9


@pytest.mark.parametrize('changed, row', [
    ({'dyna_q': (90, 0.88)}, 1),  # sustains 80% before the 100-240 window
    ({'lspi': (40, 0.92)}, 4),  # median reaches 0.9 after trial 35
    ({'lspi_plus': (20, 0.95)}, 5),  # LSPI+ reaches 0.9 after trial 15
    ({'lspi_plus': (35, 0.95)}, 6),  # LSPI+ near its best later than LSPI
    ({'lspi': (30, 0.85)}, 7),  # LSPI below Dyna-Q+PS+DE at trial 100
])
def test_a_missed_target_is_marked(changed: dict, row: int) -> None:
    marks = verdicts(write_results.targets_table(summary(**changed)))
    assert marks[row] == '**no**'


def test_the_lspi_target_gives_the_median_at_35_and_at_the_end() -> None:
    s = summary(lspi=(70, 0.9))  # the median climbs linearly to 0.9 at trial 70
    s['algorithms']['lspi']['curve']['success_median'][-1] = 0.91
    row = write_results.targets_table(s).splitlines()[2 + 4]
    assert row.split('|')[2].strip() == 'first at 70; median at 35: 0.45, at 300: 0.91'


def test_resolution_table_gives_each_bin_size_against_the_optimum() -> None:
    rows = [{'alpha_step_deg': 10.0, 'distance_step_m': 0.2, 'cells': 240, 'projected': 0.892,
             'best': 0.9196, 'ci95': 0.0053},
            {'alpha_step_deg': 1.0, 'distance_step_m': 0.05, 'cells': 9600,
             'projected': 0.957, 'best': 0.982, 'ci95': 0.0026}]
    lines = write_results.resolution_table({'optimal policy': 0.9876, 'rows': rows}
                                           ).splitlines()
    assert lines[2] == '| 10 deg | 0.2 m | 240 | 0.892 | 0.920 +- 0.005 | -0.068 |'
    assert lines[3] == '| 1 deg | 0.05 m | 9600 | 0.957 | 0.982 +- 0.003 | -0.006 |'


def test_intervals_that_overlap_are_a_miss() -> None:
    s = summary(q_learning=(50, 0.85))
    s['algorithms']['q_learning']['curve']['success_ci95'] = [0.05] * len(TRIALS)
    s['algorithms']['lspi']['curve']['success_ci95'] = [0.05] * len(TRIALS)
    assert verdicts(write_results.targets_table(s))[8] == '**no**'


def test_the_known_task_row_is_never_lspi_plus() -> None:
    table = write_results.learner_table(summary())
    names = [line.split('|')[1].strip() for line in table.splitlines()[2:]]
    assert names.count('LSPI+') == 1
    assert 'LSPI+ (knows the task)' in names
    assert 'final (300)' in table.splitlines()[0]


def test_the_seeds_below_half_are_counted_at_trial_100() -> None:
    s = summary()
    lspi = s['algorithms']['lspi']
    lspi['seeds'] = 20
    lspi['curve']['seeds_below_half'] = [20 - min(t, 20) for t in TRIALS]  # 0 from trial 20
    lspi['curve']['seeds_below_half'][TRIALS.index(100)] = 3
    rows = {line.split('|')[1].strip(): [c.strip() for c in line.split('|')[1:-1]]
            for line in write_results.learner_table(s).splitlines()}
    column = rows['learner'].index('seeds below 0.5 at 100')
    assert rows['LSPI'][column] == '3 of 20'
    assert rows['Q-learning'][column] == ''  # a summary without the count: nothing made up


def test_runtime_table_divides_cpu_time_by_the_cores() -> None:
    times = {'wall_s': 300.0, 'cpu_s': 180.0, 'load_before': 3.0, 'load_after': 4.5}
    record = {'config': {'algorithms': [*MEETS], 'seeds': 20, 'trials': 300}, 'jobs': 2,
              'reproduction': times, 'known_task': times}
    rows = write_results.runtime_table(record, 2).splitlines()[2:]
    cells = [c.strip() for c in rows[0].split('|')[1:-1]]
    assert cells[:5] == ['the 6 learners of Fig. 5 x 20 seeds x 300 trials', '300', '180',
                         '90', '3.0 / 4.5']
    assert rows[1].startswith('| LSPI+ (knows the task), after it')


def test_seed_spread_tables_each_set_of_seeds_and_the_draws(tmp_path) -> None:
    """scripts/seed_spread.py on two runs.csv files, then write_results' table of its JSON.

    Q-learning's runs cross 80% at trial 10 on seeds 0-1 and never on seeds 20-21 (0.5): a
    draw of 2 runs holds 80% only if both come from the first set, a quarter of the draws.
    """
    seed_spread = script('seed_spread')
    header = 'algorithm,seed,trials,success,reward_per_step,actions_to_goal\n'
    for name, seeds, late in (('a', (0, 1), 0.9), ('b', (20, 21), 0.5)):
        (tmp_path / f'{name}.csv').write_text(header + ''.join(
            f'q_learning,{s},{t},{0.0 if t < 10 else late},-1.0,5.0\n'
            for s in seeds for t in range(0, 30, 5)))
    out = tmp_path / 'spread.json'
    assert seed_spread.main(['--runs', str(tmp_path / 'a.csv'), '--runs', str(tmp_path / 'b.csv'),
                             '--sample', '2', '--draws', '2000', '--out', str(out)]) == 0
    table = write_results.spread_table(json.loads(out.read_text()))
    head, _, row = table.splitlines()
    assert 'seeds 0-1' in head and 'seeds 20-21' in head and '2-run draws' in head
    cells = [c.strip() for c in row.split('|')[1:-1]]
    assert cells[:4] == ['Q-learning', '10', 'never', '10-never (never)']
    assert 70.0 <= float(cells[4].rstrip('%')) <= 80.0


def ordering_runs(path: pathlib.Path, level: dict[str, float], seeds=(0, 1, 2, 3)) -> None:
    """A runs.csv of the six Fig. 5 learners, each run flat at its learner's level."""
    path.write_text('algorithm,seed,trials,success,reward_per_step,actions_to_goal\n' + ''.join(
        f'{n},{s},{t},{v},-1.0,5.0\n' for n, v in level.items() for s in seeds
        for t in (0, 50, 100)))


def test_seed_spread_orders_the_learners_at_a_trial_and_tables_it(tmp_path) -> None:
    """--order-at 100: every learner flat, in order but for LSPI level with Dyna-Q+PS+DE.

    The strict step fails in every draw, so no draw is in order; every other pair always is.
    """
    seed_spread = script('seed_spread')
    level = {'q_learning': 0.5, 'dyna_q': 0.8, 'dyna_q_ps': 0.85, 'dyna_q_ps_de': 0.88,
             'lspi': 0.88, 'lspi_plus': 0.95}
    ordering_runs(tmp_path / 'runs.csv', level)
    out = tmp_path / 'order.json'
    assert seed_spread.main(['--runs', str(tmp_path / 'runs.csv'), '--order-at', '100',
                             '--draws', '100', '--out', str(out)]) == 0
    head, _, row = write_results.ordering_table(json.loads(out.read_text())).splitlines()
    assert head.split('|')[1:3] == [' at trial 100 ', ' Q-learning < Dyna-Q ']
    assert head.split('|')[-2].strip() == 'all six in order'
    assert row.split('|')[1].strip() == 'share of 100 draws of 20 of the 4 seeds'
    assert [c.strip() for c in row.split('|')[2:-1]] == ['1.00', '1.00', '1.00', '0.00',
                                                         '1.00', '0.00']


@pytest.mark.parametrize('drop, trial, message', [
    ('dyna_q', 100, 'needs runs of every Fig. 5 learner; none of dyna_q'),
    (None, 75, '--order-at 75: q_learning is evaluated at trials 0, 50, ... 100 only'),
])
def test_seed_spread_refuses_an_ordering_it_cannot_draw(tmp_path, capsys, drop, trial,
                                                        message) -> None:
    level = {n: 0.5 for n in ('q_learning', 'dyna_q', 'dyna_q_ps', 'dyna_q_ps_de', 'lspi',
                              'lspi_plus') if n != drop}
    ordering_runs(tmp_path / 'runs.csv', level)
    assert script('seed_spread').main(['--runs', str(tmp_path / 'runs.csv'), '--order-at',
                                       str(trial), '--out', str(tmp_path / 'o.json')]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / 'o.json').exists()


def test_seed_spread_shares_a_target_level_and_tables_it(tmp_path) -> None:
    """--share: how often a draw's median or mean at a trial reaches a level.

    LSPI's runs are at 0.95 or 0.85 by seed, so its median at 100 reaches 0.9 when two or
    three of a draw's three runs are at 0.95, half the draws; LSPI+ is flat at 0.95, so its
    mean always does.
    """
    seed_spread = script('seed_spread')
    level = {'lspi': 0.85, 'lspi_plus': 0.95}
    ordering_runs(tmp_path / 'a.csv', level, seeds=(0, 2))
    ordering_runs(tmp_path / 'b.csv', {'lspi': 0.95, 'lspi_plus': 0.95}, seeds=(1, 3))
    out = tmp_path / 'shares.json'
    assert seed_spread.main(['--runs', str(tmp_path / 'a.csv'), '--runs', str(tmp_path / 'b.csv'),
                             '--share', 'lspi:median:100:0.9', '--share', 'lspi_plus:mean:50:0.9',
                             '--sample', '3', '--draws', '4000', '--out', str(out)]) == 0
    shares = json.loads(out.read_text())['shares']
    assert shares[0]['value'] == pytest.approx(0.9) and shares[0]['runs'] == 4
    assert shares[0]['share'] == pytest.approx(0.5, abs=0.03)  # 2 or 3 of 3 at 0.95
    assert shares[1]['share'] == 1.0
    head, rule, lspi, lspi_plus = write_results.shares_table(json.loads(out.read_text())
                                                             ).splitlines()
    assert head.split('|')[2].strip() == 'over all 4 seeds'
    assert 'share of 4000 draws of 3 seeds' in head
    assert [c.strip() for c in lspi.split('|')[1:-1]][:2] == ['LSPI median at trial 100 >= 0.9',
                                                              '0.900']
    assert [c.strip() for c in lspi_plus.split('|')[1:-1]] == [
        'LSPI+ mean at trial 50 >= 0.9', '0.950', '1.00']


@pytest.mark.parametrize('share, message', [
    ('lspi:median:35', 'give NAME:STATISTIC:TRIAL:LEVEL'),
    ('dyna_q:mean:50:0.9', 'no runs of dyna_q; the files have lspi, lspi_plus'),
    ('lspi:max:50:0.9', 'the statistic must be one of mean, median'),
    ('lspi:mean:fifty:0.9', 'TRIAL must be an integer and LEVEL a number'),
    ('lspi:mean:75:0.9', 'lspi is evaluated at trials 0, 50, ... 100 only'),
])
def test_seed_spread_refuses_a_share_it_cannot_draw(tmp_path, capsys, share, message) -> None:
    ordering_runs(tmp_path / 'runs.csv', {'lspi': 0.5, 'lspi_plus': 0.9})
    assert script('seed_spread').main(['--runs', str(tmp_path / 'runs.csv'), '--share', share,
                                       '--out', str(tmp_path / 's.json')]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / 's.json').exists()


def test_first_docking_tables_its_json(tmp_path) -> None:
    """scripts/first_docking.py follows the runs learning_trace follows, and is tabled.

    Q-learning on the Fig. 5 world for 6 trials: each run's first docking and greedy success
    after every trial must be those of learning_trace on the same seed, whether or not it
    docked; the table has a row per set of seeds, one for them all and one for the rate
    needed.
    """
    first_docking = script('first_docking')
    out = tmp_path / 'first.json'
    assert first_docking.main(['--algorithm', 'q_learning', '--seeds', '2', '--set-size', '1',
                               '--trials', '6', '--at', '3', '--jobs', '1',
                               '--out', str(out)]) == 0
    record = json.loads(out.read_text())
    config, _ = parse_args(['--algorithms', 'q_learning'])
    for run in record['runs']:
        rows = learning_trace(config, 'q_learning', run['seed'], range(1, 7), toward_square,
                              first_docking.STATE)
        docked = [t for t, r in enumerate(rows, start=1) if r.outcomes.get('docked')]
        assert run['first_docking'] == (docked[0] if docked else None)
        assert run['success'] == [r.greedy_success for r in rows]
    table = write_results.first_docking_table(record).splitlines()
    assert [line.split('|')[1].strip() for line in table[2:5]] == ['0-0', '1-1', '0-1']
    assert table[5].startswith('| needed for a mean of 0.9 |')
    assert table[7].startswith('| trials after the first docking | 0 | 1 | 2 |')


@pytest.mark.parametrize('args', [['--at', '30', '--trials', '25'], ['--first-seed', '-1'],
                                  ['--seeds', '0']])
def test_first_docking_refuses_what_it_cannot_follow(args: list[str], capsys) -> None:
    first_docking = script('first_docking')
    with pytest.raises(SystemExit) as stop:
        first_docking.main(args)
    assert stop.value.code == 2
    assert 'need --first-seed >= 0' in capsys.readouterr().err


def test_first_docking_table_of_made_up_figures() -> None:
    record = {'at': 2, 'target': 0.9, 'after_first': [0.5, 0.95, 0.97],
              'sets': [{'seeds': [0, 19], 'docked_by': 16, 'seeds_n': 20, 'rate': 0.1234,
                        'mean_at': 0.871, 'expected_at': 0.8649, 'perfect_after_at': 0.9321}],
              'pooled': {'seeds': [0, 19], 'docked_by': 16, 'seeds_n': 20, 'rate': 0.1234,
                         'mean_at': 0.871, 'expected_at': 0.8649, 'perfect_after_at': 0.9321,
                         'rate_needed': 0.412}}
    table = write_results.first_docking_table(record).splitlines()
    assert table[2] == '| 0-19 | 16 of 20 | 0.123 | 0.87 | 0.86 | 0.93 |'
    assert table[4] == '| needed for a mean of 0.9 | | 0.412 | | 0.9 | |'
    assert table[8] == '| mean greedy success | 0.50 | 0.95 |'
    record['pooled']['rate_needed'] = None
    assert '| over 1 |' in write_results.first_docking_table(record)


def test_first_docking_figure_is_drawn(tmp_path) -> None:
    record = {'label': 'LSPI+', 'at': 3, 'target': 0.9, 'before_first': 0.05,
              'after_first': [0.5, 0.8, 0.95, None],
              'sets': [{'seeds': [0, 1], 'rate': 0.2, 'mean_at': 0.4}],
              'pooled': {'seeds': [0, 1], 'rate': 0.2, 'mean_at': 0.4}}
    out = tmp_path / 'first.png'
    write_results.first_docking_figure(record, out, random_rate=0.057)
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    beside = {**record, 'label': 'LSPI', 'after_first': [0.3, 0.4, None, 0.6, 0.7]}
    write_results.first_docking_figure(record, out, beside=beside)  # a longer g beside
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
