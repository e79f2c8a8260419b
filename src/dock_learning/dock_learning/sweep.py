"""Sensitivity of Fig. 5's ordering to what the paper leaves open, one setting at a time.

From the Fig. 5 world (experiment.FIG5_ENV_KWARGS) each axis of AXES changes one thing: the
start distance or bearing range, the control period, the actuation noise, the step-reward
reading (dock_task.task.STEP_REWARD_READINGS) or the tabular learners' learning rate. For each
setting the same learners, seeds and protocol run; a row records, per learner, the mean
greedy success at `at_trial` and the trials to a sustained 80%, and whether the paper's
ordering holds there: in full (Q-learning < Dyna-Q <= Dyna-Q+PS <= Dyna-Q+PS+DE) and in its
coarse part (Q-learning below every Dyna learner).

Every (setting, learner, seed group) is one task of experiment.run_tasks, so a sweep runs on
the local process pool or, given a scheduler address, on a Dask cluster, with the same results.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Sequence

from dock_learning.algorithms import TABULAR_ALGORITHMS
from dock_learning.experiment import (ExperimentConfig, experiment_tasks, run_tasks,
                                      summarize)

__all__ = ['AXES', 'Setting', 'ordering_holds', 'q_learning_last', 'run_sweep', 'settings']


@dataclasses.dataclass(frozen=True)
class Setting:
    """One point of an axis: world keywords and learner overrides beside the Fig. 5 world's."""

    axis: str
    """What the axis varies."""
    value: str
    """This point, in words."""
    env: tuple[tuple[str, Any], ...] = ()
    """dock_sim.make_env keywords replacing the Fig. 5 world's."""
    learner: tuple[tuple[str, Any], ...] = ()
    """Hyperparameters set for every tabular learner."""
    base: bool = False
    """Whether this is the Fig. 5 world's own value."""


AXES: dict[str, list[Setting]] = {
    'start distance (m)': [
        Setting('start distance (m)', '0.4-1.0', (('start_distance_m', (0.4, 1.0)),)),
        Setting('start distance (m)', '0.6-1.5', base=True),
        Setting('start distance (m)', '0.9-2.0', (('start_distance_m', (0.9, 2.0)),)),
        Setting('start distance (m)', '1.2-2.6', (('start_distance_m', (1.2, 2.6)),)),
    ],
    'start bearing (+-deg)': [
        Setting('start bearing (+-deg)', '5', (('start_alpha_deg', 5.0),)),
        Setting('start bearing (+-deg)', '15', base=True),
        Setting('start bearing (+-deg)', '30', (('start_alpha_deg', 30.0),)),
    ],
    'control period (s)': [
        Setting('control period (s)', '0.5', (('control_period_s', 0.5),)),
        Setting('control period (s)', '1', base=True),
        Setting('control period (s)', '2', (('control_period_s', 2.0),)),
    ],
    'actuation noise (x dock_sim)': [
        Setting('actuation noise (x dock_sim)', '0', (('speed_noise', 0.0),
                                                       ('turn_noise', 0.0))),
        Setting('actuation noise (x dock_sim)', '1', base=True),
        Setting('actuation noise (x dock_sim)', '2', (('speed_noise', 0.1),
                                                       ('turn_noise', 0.2))),
    ],
    'step reward': [
        Setting('step reward', 'constant', base=True),
        Setting('step reward', 'steps_to_go', (('step_reward_reading', 'steps_to_go'),)),
    ],
    'learning rate': [
        Setting('learning rate', '0.1', learner=(('learning_rate', 0.1),)),
        Setting('learning rate', '0.2', base=True),
        Setting('learning rate', '0.5', learner=(('learning_rate', 0.5),)),
    ],
}
"""The axes of the sensitivity study; each point differs from the Fig. 5 world in one thing."""


def settings(axes: dict[str, list[Setting]] = AXES) -> list[Setting]:
    """Every distinct setting, the Fig. 5 world's once (as the first)."""
    points = [s for a in axes.values() for s in a if not s.base]
    return [Setting('Fig. 5 world', 'Fig. 5 world', base=True), *points]


def config_of(base: ExperimentConfig, setting: Setting) -> ExperimentConfig:
    """The experiment of one setting: base's env keywords with the setting's on top."""
    env = {**dict(base.env_kwargs), **dict(setting.env)}
    params = base.params + tuple((a, f, v) for a in base.algorithms
                                 for f, v in setting.learner)
    return dataclasses.replace(base, env_kwargs=tuple(env.items()), params=params)


def ordering_holds(means: dict[str, float], order: Sequence[str] = TABULAR_ALGORITHMS
                   ) -> bool:
    """The paper's ordering at a point: first strictly below the second, then <= each next."""
    values = [means[a] for a in order]
    return values[0] < values[1] and all(x <= y for x, y in zip(values[1:], values[2:]))


def q_learning_last(means: dict[str, float], order: Sequence[str] = TABULAR_ALGORITHMS
                    ) -> bool:
    """The ordering's coarse part: the model-free learner below every model-based one."""
    return all(means[order[0]] < means[a] for a in order[1:])


def run_sweep(base: ExperimentConfig, points: Sequence[Setting], at_trial: int = 100,
              jobs: int | None = None, scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run every setting's experiment as one batch of tasks; one row per setting."""
    configs = [config_of(base, p) for p in points]
    tasks, owner = [], []
    for i, config in enumerate(configs):
        for task in experiment_tasks(config):
            tasks.append(task)
            owner.append(i)
    results: list[list[Any]] = [[] for _ in configs]
    for done, (index, group) in enumerate(run_tasks(tasks, jobs, scheduler), 1):
        results[owner[index]].extend(group)
        if progress:
            progress(done, len(tasks))
    rows = []
    for point, config, runs in zip(points, configs, results):
        summary = summarize(runs, config.algorithms)['algorithms']
        at = {}
        for name, entry in summary.items():
            curve = entry['curve']
            at[name] = curve['success_mean'][curve['trials'].index(at_trial)]
        rows.append({
            'axis': point.axis, 'value': point.value, 'base': point.base,
            'env': dict(config.env_kwargs), 'learner': dict(point.learner),
            'success_at': at, 'at_trial': at_trial,
            'trials_to_80_sustained': {n: e['trials_to_80_sustained']
                                       for n, e in summary.items()},
            'final': {n: e['curve']['success_mean'][-1] for n, e in summary.items()},
            'ordering_holds': (ordering_holds(at)
                               if set(TABULAR_ALGORITHMS) <= set(at) else None),
            'q_learning_last': (q_learning_last(at)
                                if set(TABULAR_ALGORITHMS) <= set(at) else None),
            'runs': [dataclasses.asdict(r) for r in sorted(runs, key=lambda r: (
                r.algorithm, r.seed))],
        })
    return rows
