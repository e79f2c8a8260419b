"""The sensitivity sweep: its settings, the ordering test, and Dask against the local pool."""

from __future__ import annotations

from dock_learning.experiment import ExperimentConfig
from dock_learning.sweep import (AXES, config_of, ordering_holds, q_learning_last, run_sweep,
                                 settings, Setting)


def test_each_setting_changes_one_thing_of_the_fig5_world() -> None:
    """A point's config is the Fig. 5 world with its own keywords or learner fields on top."""
    base = ExperimentConfig(algorithms=('q_learning', 'dyna_q'))
    points = settings()
    assert points[0].base and sum(p.base for p in points) == 1
    assert len(points) == 1 + sum(len(a) - 1 for a in AXES.values())
    for p in points[1:]:
        config = config_of(base, p)
        env = dict(config.env_kwargs)
        assert env == {'preset': 'vicinity', **dict(p.env)}
        assert bool(p.env) != bool(p.learner)
        assert len(config.params) == 2 * len(p.learner)
    slow = config_of(base, Setting('learning rate', '0.5', learner=(('learning_rate', 0.5),)))
    assert slow.params == (('q_learning', 'learning_rate', 0.5),
                           ('dyna_q', 'learning_rate', 0.5))


def test_ordering_is_the_papers() -> None:
    """Q-learning strictly last, then Dyna-Q <= +PS <= +PS+DE."""
    names = ('q_learning', 'dyna_q', 'dyna_q_ps', 'dyna_q_ps_de')
    assert ordering_holds(dict(zip(names, (0.5, 0.7, 0.7, 0.8))))
    assert not ordering_holds(dict(zip(names, (0.7, 0.7, 0.8, 0.9))))
    assert not ordering_holds(dict(zip(names, (0.5, 0.8, 0.7, 0.9))))
    assert q_learning_last(dict(zip(names, (0.5, 0.8, 0.7, 0.9))))
    assert not q_learning_last(dict(zip(names, (0.7, 0.8, 0.7, 0.9))))


def test_a_small_sweep_on_an_in_process_dask_cluster_equals_the_local_pool() -> None:
    """Two settings x two learners x two seeds: identical rows either way."""
    from dask.distributed import LocalCluster
    base = ExperimentConfig(algorithms=('q_learning', 'dyna_q'), seeds=2, trials=10,
                            eval_trials=20)
    points = [settings()[0], AXES['control period (s)'][0]]
    local = run_sweep(base, points, at_trial=10, jobs=2)
    with LocalCluster(processes=False, n_workers=2, threads_per_worker=1,
                      dashboard_address=None) as cluster:
        dask = run_sweep(base, points, at_trial=10, scheduler=cluster.scheduler_address)

    def strip(rows):
        # Wall time differs; NaN (no docked trial) is not equal to itself.
        keep = ('algorithm', 'seed', 'trials', 'success', 'reward_per_step')
        return [{**r, 'runs': [{k: run[k] for k in keep} for run in r['runs']]} for r in rows]
    assert strip(local) == strip(dask)
    assert [r['value'] for r in local] == ['Fig. 5 world', '0.5']
    assert local[1]['env']['control_period_s'] == 0.5
    assert len(local[0]['runs']) == 4
