"""The experiment runner on an environment that is not dock_sim, through --env."""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

from dock_learning.algorithms import ALGORITHMS, label, LABELS
from dock_learning.errors import ConfigError
from dock_learning.experiment import (ExperimentConfig, main,
                                      parse_args, run_experiment, run_group, run_one,
                                      RunResult, state_bounds, summarize, trials_sustained,
                                      trials_to)

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[2]


def check_summary(path: pathlib.Path, algorithms: list[str], points: int) -> dict:
    """summary.json has the contract's shape; returns it."""
    summary = json.loads(path.read_text())
    assert sorted(summary['algorithms']) == sorted(algorithms)
    for entry in summary['algorithms'].values():
        for key in ('trials_to_80', 'trials_to_90'):
            assert entry[key] is None or isinstance(entry[key], int)
        curve = entry['curve']
        assert len(curve['trials']) == len(curve['success_mean']) == points
        assert len(curve['success_ci95']) == points
        assert all(0.0 <= m <= 1.0 for m in curve['success_mean'])
        assert all(c >= 0.0 for c in curve['success_ci95'])
    return summary


def test_experiment_on_a_toy_env_writes_the_contract_summary(toy_on_path, tmp_path) -> None:
    """Two learners, three seeds, two worker processes: summary, CSVs and plot appear."""
    out = tmp_path / 'out'
    code = main(['--env', 'toy_env:make_env', '--algorithms', 'q_learning,lspi',
                 '--seeds', '3', '--trials', '20', '--eval-every', '5', '--eval-trials', '10',
                 '--out', str(out), '--jobs', '2'])
    assert code == 0
    summary = check_summary(out / 'summary.json', ['q_learning', 'lspi'], 5)
    assert summary['algorithms']['lspi']['curve']['trials'] == [0, 5, 10, 15, 20]
    assert summary['algorithms']['lspi']['seeds'] == 3
    rows = (out / 'runs.csv').read_text().splitlines()
    assert len(rows) == 1 + 2 * 3 * 5
    assert (out / 'curves.csv').read_text().startswith('algorithm,trials,success_mean')
    assert (out / 'fig5.png').read_bytes()[:4] == b'\x89PNG'


def test_lspi_learns_the_toy_task(toy_on_path, tmp_path) -> None:
    """On the toy task LSPI's greedy policy docks most trials within 20 learning trials."""
    out = tmp_path / 'out'
    assert main(['--env', 'toy_env:make_env', '--algorithms', 'lspi', '--seeds', '2',
                 '--trials', '20', '--eval-every', '10', '--eval-trials', '20', '--out', str(out),
                 '--jobs', '1', '--no-plot']) == 0
    curve = json.loads((out / 'summary.json').read_text())['algorithms']['lspi']['curve']
    assert curve['success_mean'][-1] >= 0.8


def test_an_env_without_bounds_gets_table_ivs_and_the_command_line_wins(toy_on_path,
                                                                         tmp_path) -> None:
    """No observation_low/high: Table IV's box (+-80 deg, 0-3 m); --state-low/high win."""
    import toy_env
    np.testing.assert_allclose(state_bounds(toy_env.make_env(bounds=False)),
                               [[-np.radians(80), 0.0], [np.radians(80), 3.0]])
    np.testing.assert_allclose(state_bounds(toy_env.make_env(), [-0.5, 0], [0.5, 1]),
                               [[-0.5, 0.0], [0.5, 1.0]])
    with pytest.raises(ConfigError, match='below'):
        state_bounds(toy_env.make_env(), [0.5, 0], [-0.5, 1])
    args = ['--env', 'toy_env:make_env', '--env-arg', 'bounds=False', '--algorithms',
            'dyna_q', '--seeds', '1', '--trials', '5', '--eval-trials', '3', '--jobs', '1',
            '--no-plot', '--out', str(tmp_path)]
    assert main(args) == 0
    check_summary(tmp_path / 'summary.json', ['dyna_q'], 2)
    assert main(args + ['--state-low=-0.5,0', '--state-high', '0.5,1']) == 0
    assert main(args + ['--state-low=-0.5,0']) == 2


def test_no_env_means_the_fig5_world() -> None:
    """Without --env the run is on dock_sim's vicinity preset; with --env, none of it."""
    config, _ = parse_args(['--algorithms', 'q_learning'])
    assert config.env == 'dock_sim:make_env' and dict(config.env_kwargs) == {
        'preset': 'vicinity'}
    assert ExperimentConfig().env_kwargs == (('preset', 'vicinity'),)
    assert ExperimentConfig(env='toy_env:make_env').env_kwargs == ()
    config, _ = parse_args(['--env-arg', 'preset=wide'])
    assert dict(config.env_kwargs) == {'preset': 'wide'}


def test_sustained_means_three_evaluations_in_a_row() -> None:
    """trials_to_80_sustained: the first of three evaluations in a row at 80% or more."""
    trials = [0, 5, 10, 15, 20, 25]
    mean = [0.1, 0.85, 0.7, 0.8, 0.9, 0.81]
    assert trials_to(trials, mean, 0.8) == 5
    assert trials_sustained(trials, mean, 0.8) == 15
    assert trials_sustained(trials, mean[:5], 0.8) is None


def test_never_reached_prints_never(toy_on_path, tmp_path, capsys) -> None:
    """A level never reached prints as 'never', and labels name the learners."""
    assert main(['--env', 'toy_env:make_env', '--algorithms', 'dyna_q_ps', '--seeds', '1',
                 '--trials', '0', '--eval-trials', '3', '--jobs', '1', '--no-plot', '--out',
                 str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert 'never' in out and 'None' not in out and 'Dyna-Q+PS' in out


def test_every_learner_has_its_own_label_and_only_lspi_plus_is_lspi_plus() -> None:
    """Labels are distinct; the learner that knows the task is never labelled plain LSPI+."""
    names = set(ALGORITHMS) | set(LABELS)
    labels = [label(n) for n in names]
    assert len(set(labels)) == len(labels)
    assert [n for n in names if label(n) == 'LSPI+'] == ['lspi_plus']
    assert label('lspi_plus_known_task') == 'LSPI+ (knows the task)'


def run_both_ways(config: ExperimentConfig) -> tuple[list, list]:
    """The runs of config on a local pool of 2 and on an in-process Dask cluster."""
    from dask.distributed import LocalCluster
    _, local = run_experiment(config, jobs=2)
    with LocalCluster(processes=False, n_workers=2, threads_per_worker=1,
                      dashboard_address=None) as cluster:
        _, dask = run_experiment(config, scheduler=cluster.scheduler_address)

    def key(runs):
        return sorted((r.algorithm, r.seed, r.trials, r.success, r.reward_per_step)
                      for r in runs)
    return key(local), key(dask)


def test_a_dask_cluster_gives_the_local_pools_results() -> None:
    """The same seeds give the same curves on the process pool and on a Dask cluster."""
    config = ExperimentConfig(algorithms=('q_learning', 'dyna_q_ps'), seeds=3, trials=10,
                              eval_trials=20, eval_group=2)
    local, dask = run_both_ways(config)
    assert local == dask and len(local) == 6
    assert any(s > 0 for run in local for s in run[3])


@pytest.mark.parametrize('args, message', [
    (['--algorithms', 'sarsa'], "unknown algorithm.*'sarsa'"),
    (['--env', 'no_such_module:make_env'], 'cannot load environment factory'),
    (['--env', 'toy_env'], 'MODULE:FACTORY'),
    (['--param', 'lspi.planning_steps=3', '--algorithms', 'lspi'], 'has no hyperparameter'),
])
def test_bad_arguments_exit_2_with_a_message(toy_on_path, tmp_path, capsys, args,
                                             message) -> None:
    """Bad names fail before any work, with exit code 2 and a readable reason."""
    base = ['--env', 'toy_env:make_env', '--seeds', '1', '--trials', '1', '--out',
            str(tmp_path)]
    assert main(base + args) == 2
    assert re.search(message, capsys.readouterr().err)


def test_trials_to_is_the_first_point_reaching_the_level() -> None:
    """trials_to_X: the first evaluation point whose mean reaches X, None if never."""
    assert trials_to([0, 5, 10], [0.1, 0.8, 0.95], 0.8) == 5
    assert trials_to([0, 5, 10], [0.1, 0.5, 0.7], 0.8) is None


def test_summary_mean_and_interval() -> None:
    """The mean over seeds, the Student-t 95% half-width and the seeds below 0.5 of two runs."""
    runs = [RunResult('q_learning', s, [0, 5, 10], [0.0, v, 0.5], [0.0] * 3, [np.nan, 3.0, 3.0],
                      1.0) for s, v in enumerate([0.4, 1.0])]
    curve = summarize(runs, ['q_learning'])['algorithms']['q_learning']['curve']
    assert curve['success_mean'] == [0.0, pytest.approx(0.7), 0.5]
    assert curve['seeds_below_half'] == [2, 1, 0]
    assert curve['success_ci95'][1] == pytest.approx(12.7062 * 0.3, rel=1e-4)
    assert curve['actions_to_goal_mean'] == [None, 3.0, 3.0]


def test_installed_executable_runs(tmp_path) -> None:
    """install/dock_learning/lib/dock_learning/experiment runs the toy env end to end."""
    exe = ROOT / 'install' / 'dock_learning' / 'lib' / 'dock_learning' / 'experiment'
    if not exe.exists():
        pytest.skip('dock_learning is not built')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(HERE), os.environ.get('PYTHONPATH', '')]))
    result = subprocess.run(
        [sys.executable, str(exe), '--env', 'toy_env:make_env', '--algorithms', 'q_learning',
         '--seeds', '1', '--trials', '5', '--eval-trials', '5', '--out', str(tmp_path),
         '--no-plot'], capture_output=True, text=True, env=env, timeout=120)
    assert result.returncode == 0, result.stderr
    check_summary(tmp_path / 'summary.json', ['q_learning'], 2)
    assert 'Q-learning' in result.stdout


def test_the_runner_gives_the_envs_reward_model_to_the_learners_that_take_it(
        toy_on_path, monkeypatch) -> None:
    """lspi_plus_known_task on an env that declares its reward function gets it; lspi not."""
    import toy_env
    from dock_learning import experiment
    seen = []
    real = experiment.make_agent

    def spy(name, low, high, n_actions, rng, reward_model=None, **overrides):
        agent = real(name, low, high, n_actions, rng, reward_model, **overrides)
        seen.append((name, reward_model, getattr(agent, 'reward_model', None)))
        return agent

    monkeypatch.setattr(experiment, 'make_agent', spy)
    toy_env.CALLS.clear()
    config = ExperimentConfig(env='toy_env:make_env', env_kwargs=(('rewards', True),),
                              algorithms=('lspi_plus_known_task', 'lspi'), trials=3,
                              eval_trials=5,
                              params=(('lspi_plus_known_task', 'grid_points', (11, 11)),))
    result = run_one(config, 'lspi_plus_known_task', 0)
    run_one(config, 'lspi', 0)
    assert seen[0][1] is toy_env.reward_model and seen[0][2] is toy_env.reward_model
    assert seen[1][0] == 'lspi' and seen[1][1] is toy_env.reward_model
    assert toy_env.CALLS, 'the planner never asked the reward function'
    # Without the declaration the same learner falls back to learning the outcomes.
    plain = dataclasses.replace(config, env_kwargs=())
    seen.clear()
    run_one(plain, 'lspi_plus_known_task', 0)
    assert seen[0][1] is None and seen[0][2] is None
    assert result.trials == [0]


def test_first_seed_runs_the_later_seeds_of_a_longer_experiment(tmp_path) -> None:
    """--first-seed 2 --seeds 2 gives seeds 2-3 exactly as --seeds 4 does (groups of 2)."""
    base = ['--algorithms', 'q_learning', '--trials', '5', '--eval-trials', '20',
            '--eval-group', '2', '--jobs', '1', '--no-plot']
    assert main(base + ['--seeds', '4', '--out', str(tmp_path / 'all')]) == 0
    assert main(base + ['--seeds', '2', '--first-seed', '2', '--out',
                        str(tmp_path / 'later')]) == 0
    later = (tmp_path / 'later' / 'runs.csv').read_text().splitlines()
    rows = (tmp_path / 'all' / 'runs.csv').read_text().splitlines()
    assert {r.split(',')[1] for r in later[1:]} == {'2', '3'}
    assert sorted(later[1:]) == sorted(r for r in rows[1:] if r.split(',')[1] in ('2', '3'))
    summary = json.loads((tmp_path / 'later' / 'summary.json').read_text())
    assert summary['config']['first_seed'] == 2 and summary['algorithms']['q_learning'][
        'seeds'] == 2
    with pytest.raises(ConfigError, match='first_seed >= 0'):
        ExperimentConfig(first_seed=-1)


def test_a_group_of_seeds_learns_as_each_seed_alone(toy_on_path) -> None:
    """Seeds in a group keep their own env, agent and generators.

    Seed 1's curve is the same alone and beside seed 0 (an env without batch() evaluates each
    agent from its own seed).
    """
    config = ExperimentConfig(env='toy_env:make_env', algorithms=('q_learning',), trials=10,
                              eval_trials=4)
    alone = run_one(config, 'q_learning', 1)
    grouped = run_group(config, 'q_learning', (0, 1))[1]
    assert grouped.seed == 1 and grouped.trials == alone.trials == [0, 5, 10]
    assert grouped.success == alone.success
