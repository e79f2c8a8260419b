"""The paper's simulated experiment (Section V.C, Fig. 5), over many seeds.

Protocol: every `eval_every` learning trials, learning stops and `eval_trials` trials run with
the greedy policy; the fraction that docked is recorded, with Fig. 3's average reward per step
and average actions to the goal. Each (algorithm, seed) run is independent, so runs go to a
process pool. Evaluation starts depend on the seed and the evaluation point only, so every
algorithm is measured on the same starts (common random numbers).

Any Gymnasium-style environment works through `--env MODULE:FACTORY` (see main()); without
`--env` the run is on the Fig. 5 world, `dock_sim.make_env(preset='vicinity')`. The state box is
`--state-low`/`--state-high` when given, else the env's `observation_low`/`observation_high`,
else a Gymnasium `observation_space` with finite bounds, else Table IV's (alpha +-80 deg,
distance 0-3 m). Runs go to a local process pool, or with `--scheduler tcp://HOST:PORT` to a
Dask distributed cluster; every seed is derived from names, so the results are the same.
"""

from __future__ import annotations

import argparse
import ast
import csv
import dataclasses
import importlib
import json
import math
import multiprocessing
import os
import pathlib
import sys
import time
import zlib
from typing import Any, Callable, Sequence

import numpy as np
from scipy import stats

from dock_task.task import TaskConfig

from dock_learning.algorithms import ALGORITHMS, label, make_agent, make_config, PAPER_ALGORITHMS
from dock_learning.errors import ConfigError

__all__ = [
    'DEFAULT_ENV', 'FIG5_ENV_KWARGS', 'ExperimentConfig', 'RunResult', 'caption_of', 'env_seed',
    'eval_seed', 'evaluate', 'evaluate_agents', 'evaluation_env', 'experiment_tasks',
    'find_ceilings', 'learn_trial', 'load_factory', 'main', 'make_run', 'plot_curves',
    'run_experiment', 'run_group', 'run_one', 'run_tasks', 'state_bounds', 'summarize',
    'trials_sustained', 'trials_to', 'write_outputs',
]

DEFAULT_ENV = 'dock_sim:make_env'
"""The environment factory when --env is not given."""
FIG5_ENV_KWARGS = (('preset', 'vicinity'),)
"""Its keywords for the Fig. 5 world (docs/fidelity.md says why this world)."""
SUSTAIN = 3
"""Evaluations in a row at or above a level for it to count as sustained."""


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    """What to run: environment, learners, seeds and the evaluation protocol."""

    env: str = DEFAULT_ENV
    """MODULE:FACTORY of a Gymnasium-style environment."""
    env_kwargs: tuple[tuple[str, Any], ...] | None = None
    """Keyword arguments of the factory as (name, value) pairs; None: the Fig. 5 world's
    (FIG5_ENV_KWARGS) for the default env, none for another."""
    algorithms: tuple[str, ...] = PAPER_ALGORITHMS
    """Registry names of the learners (algorithms.ALGORITHMS)."""
    seeds: int = 20
    """Independent runs per learner, seeds first_seed .. first_seed + seeds - 1."""
    first_seed: int = 0
    """The first seed: another set of seeds (say 20 for 20-39) repeats the experiment on
    runs independent of the reported ones (0-19), the same for every learner."""
    trials: int = 300
    """Learning trials per run."""
    eval_every: int = 5
    """Learning trials between two greedy evaluations (the paper's 5)."""
    eval_trials: int = 100
    """Greedy trials per evaluation (the paper's 100)."""
    params: tuple[tuple[str, str, Any], ...] = ()
    """Hyperparameter overrides as (algorithm, field, value)."""
    state_low: tuple[float, ...] | None = None
    """Lower state bounds when the env gives none."""
    state_high: tuple[float, ...] | None = None
    """Upper state bounds when the env gives none."""
    max_steps: int = 1000
    """Safety cap on the decisions of one trial, for envs without a time limit."""
    eval_group: int = 10
    """Seeds of one learner run side by side in one process and evaluated in one batch."""

    def __post_init__(self) -> None:
        if self.env_kwargs is None:
            object.__setattr__(self, 'env_kwargs',
                               FIG5_ENV_KWARGS if self.env == DEFAULT_ENV else ())
        unknown = [a for a in self.algorithms if a not in ALGORITHMS]
        if unknown:
            raise ConfigError(f'unknown algorithm(s) {unknown}; known: {", ".join(ALGORITHMS)}')
        if (self.seeds < 1 or self.trials < 0 or self.eval_every < 1 or self.eval_trials < 1
                or self.eval_group < 1 or self.first_seed < 0):
            raise ConfigError('seeds, eval_every, eval_trials and eval_group must be >= 1, '
                              'trials and first_seed >= 0')


@dataclasses.dataclass
class RunResult:
    """One learner on one seed: the metrics at every evaluation point."""

    algorithm: str
    seed: int
    trials: list[int]
    success: list[float]
    reward_per_step: list[float]
    steps_to_goal: list[float]
    seconds: float


def load_factory(spec: str) -> Callable[..., Any]:
    """Import MODULE:FACTORY and return the factory."""
    module, sep, name = spec.partition(':')
    if not sep or not module or not name:
        raise ConfigError(f'--env must be MODULE:FACTORY, got {spec!r}')
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as e:
        raise ConfigError(f'cannot load environment factory {spec!r}: {e}') from e
    if not callable(factory):
        raise ConfigError(f'{spec!r} is not callable')
    return factory


def state_bounds(env: Any, low: Sequence[float] | None = None,
                 high: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The state box: explicit bounds first, then the env's, else Table IV's."""
    if (low is None) != (high is None):
        raise ConfigError('give both --state-low and --state-high, or neither')
    if low is not None and high is not None:
        low, high = np.asarray(low, float), np.asarray(high, float)
        if low.shape != high.shape or not (high > low).all():
            raise ConfigError(f'--state-low {low.tolist()} must be below --state-high '
                              f'{high.tolist()} in every dimension')
        return low, high
    if hasattr(env, 'observation_low') and hasattr(env, 'observation_high'):
        return np.asarray(env.observation_low, float), np.asarray(env.observation_high, float)
    space = getattr(env, 'observation_space', None)
    if space is not None and hasattr(space, 'low') and hasattr(space, 'high'):
        lo, hi = np.asarray(space.low, float), np.asarray(space.high, float)
        if np.isfinite(lo).all() and np.isfinite(hi).all():
            return lo, hi
    task = TaskConfig()
    return task.observation_low, task.observation_high


def _seed_of(*parts: Any) -> int:
    """A stable 32-bit seed from the parts (hash() of a str varies between processes)."""
    return zlib.crc32(repr(parts).encode())


def evaluate(env: Any, agent: Any, n: int, seed: int, max_steps: int) -> tuple[float, ...]:
    """Run n greedy trials: (success fraction, reward per step, mean actions of docked trials).

    Uses env.batch(n) when the env has it, else runs the trials one after another on env.
    """
    return evaluate_agents(env, [agent], n, [seed], max_steps)[0]


def evaluate_agents(env: Any, agents: Sequence[Any], n: int, seeds: Sequence[int],
                    max_steps: int) -> list[tuple[float, float, float]]:
    """evaluate() for several agents at once: n greedy trials each, the metrics per agent.

    With env.batch, every agent's n robots are stepped in one batch of n * len(agents), reset
    with seeds[0] (numpy's per-call cost dominates batches of 100, so this is nearly as fast
    as one agent's evaluation); otherwise each agent runs its trials on env from its seed.
    """
    m = len(agents)
    if hasattr(env, 'batch'):
        batch = env.batch(n * m)
        obs, _ = batch.reset(seed=seeds[0])
        done = np.zeros(n * m, dtype=bool)
        docked = np.zeros(n * m, dtype=bool)
        steps = np.zeros(n * m)
        total = np.zeros(n * m)
        for _ in range(max_steps):
            actions = np.concatenate([agent.greedy_batch(obs[i * n:(i + 1) * n])
                                      for i, agent in enumerate(agents)])
            obs, reward, terminated, truncated, info = batch.step(actions)
            steps += ~done
            total += np.where(done, 0.0, reward)
            docked |= np.asarray(info['docked'], dtype=bool) & ~done
            done |= np.asarray(terminated, dtype=bool) | np.asarray(truncated, dtype=bool)
            if done.all():
                break
        docked, steps, total = (x.reshape(m, n) for x in (docked, steps, total))
    else:
        docked = np.zeros((m, n), dtype=bool)
        steps = np.zeros((m, n))
        total = np.zeros((m, n))
        for j, agent in enumerate(agents):
            for i in range(n):
                obs, _ = env.reset(seed=seeds[j] if i == 0 else None)
                for _ in range(max_steps):
                    obs, reward, terminated, truncated, info = env.step(agent.greedy(obs))
                    steps[j, i] += 1
                    total[j, i] += float(reward)
                    if terminated or truncated:
                        docked[j, i] = bool(info.get('docked', False))
                        break
    out = []
    for j in range(m):
        to_goal = float(steps[j][docked[j]].mean()) if docked[j].any() else math.nan
        out.append((float(docked[j].mean()), float(total[j].sum()) / max(steps[j].sum(), 1.0),
                    to_goal))
    return out


def env_seed(seed: int) -> int:
    """The seed of a run's env at its first learning trial (its later trials go on from it)."""
    return _seed_of('env', seed)


def eval_seed(seed: int, trials: int) -> int:
    """The seed of the evaluation after `trials` learning trials of a run evaluated alone."""
    return _seed_of('eval', seed, trials)


def make_run(config: ExperimentConfig, algorithm: str, seed: int) -> tuple[Any, Any]:
    """The env and the untrained agent of one (algorithm, seed) run, seeded by their names."""
    env = load_factory(config.env)(**dict(config.env_kwargs))
    low, high = state_bounds(env, config.state_low, config.state_high)
    overrides = {f: v for a, f, v in config.params if a == algorithm}
    rng = np.random.default_rng(_seed_of('agent', algorithm, seed))
    # The task's reward function, when the env declares one (dock_sim: Table IV's).
    agent = make_agent(algorithm, low, high, int(getattr(env, 'n_actions', 2)), rng,
                       getattr(env, 'reward_model', None), **overrides)
    return env, agent


def evaluation_env(config: ExperimentConfig, env: Any) -> Any:
    """The env a run's greedy evaluations use.

    env itself when it has batch() (evaluations step a batch of their own), else a second
    instance, so that evaluating does not reset the env the learning trials go on in.
    """
    return env if hasattr(env, 'batch') else load_factory(config.env)(**dict(config.env_kwargs))


def run_one(config: ExperimentConfig, algorithm: str, seed: int) -> RunResult:
    """Learn with one algorithm on one seed, evaluating as the protocol says."""
    return run_group(config, algorithm, (seed,))[0]


def run_group(config: ExperimentConfig, algorithm: str, seeds: Sequence[int]
              ) -> list[RunResult]:
    """Learn with one algorithm on several seeds side by side, evaluating them together.

    Each seed has its own env, agent and generators, as run alone; between evaluation points
    every seed learns its eval_every trials, then all are evaluated in one batch
    (evaluate_agents). Evaluation starts come from the evaluation point and the group's seeds
    only, so every algorithm meets the same starts (common random numbers).
    """
    envs, agents, results, elapsed = [], [], [], []
    eval_env = None
    for seed in seeds:
        start = time.perf_counter()
        env, agent = make_run(config, algorithm, seed)
        if eval_env is None:
            eval_env = evaluation_env(config, env)
        envs.append(env)
        agents.append(agent)
        results.append(RunResult(algorithm, seed, [], [], [], [], 0.0))
        elapsed.append(time.perf_counter() - start)

    def record(trials: int) -> None:
        start = time.perf_counter()
        eval_seeds = ([eval_seed(seeds[0], trials)] if len(seeds) == 1 else
                      [_seed_of('eval', tuple(seeds), trials)])
        if not hasattr(eval_env, 'batch'):
            eval_seeds = [eval_seed(s, trials) for s in seeds]
        metrics = evaluate_agents(eval_env, agents, config.eval_trials, eval_seeds,
                                  config.max_steps)
        share = (time.perf_counter() - start) / len(seeds)
        for i, (result, values) in enumerate(zip(results, metrics)):
            result.trials.append(trials)
            for series, value in zip((result.success, result.reward_per_step,
                                      result.steps_to_goal), values):
                series.append(value)
            elapsed[i] += share

    record(0)
    env_seeds = [env_seed(seed) for seed in seeds]
    for first in range(1, config.trials + 1, config.eval_every):
        last = min(first + config.eval_every - 1, config.trials)
        for i, (env, agent) in enumerate(zip(envs, agents)):
            start = time.perf_counter()
            for trial in range(first, last + 1):
                learn_trial(config, env, agent, env_seeds[i] if trial == 1 else None)
            elapsed[i] += time.perf_counter() - start
        if last % config.eval_every == 0:
            record(last)
    for result, seconds in zip(results, elapsed):
        result.seconds = seconds
    return results


def learn_trial(config: ExperimentConfig, env: Any, agent: Any, seed: int | None
                ) -> tuple[int, dict[str, Any]]:
    """One learning trial: act, observe every transition, end the trial.

    Returns its number of decisions and the last step's info.
    """
    obs, _ = env.reset(seed=seed)
    info: dict[str, Any] = {}
    step = -1
    for step in range(config.max_steps):
        action = agent.act(obs)
        next_obs, reward, terminated, truncated, info = env.step(action)
        truncated = bool(truncated) or step == config.max_steps - 1
        agent.observe(obs, action, reward, next_obs, terminated, truncated)
        obs = next_obs
        if terminated or truncated:
            break
    agent.end_trial()
    return step + 1, info


def _run_task(indexed: tuple[int, tuple[ExperimentConfig, str, tuple[int, ...]]]
              ) -> tuple[int, list[RunResult]]:
    index, task = indexed
    return index, run_group(*task)


def trials_to(trials: Sequence[int], mean: Sequence[float], level: float) -> int | None:
    """The first evaluation point whose mean success reaches level, or None."""
    for t, m in zip(trials, mean):
        if m >= level - 1e-12:
            return int(t)
    return None


def trials_sustained(trials: Sequence[int], mean: Sequence[float], level: float,
                     run: int = SUSTAIN) -> int | None:
    """The first evaluation point from which `run` evaluations in a row reach level, or None."""
    for i in range(len(mean) - run + 1):
        if all(m >= level - 1e-12 for m in mean[i:i + run]):
            return int(trials[i])
    return None


def _ci95(values: np.ndarray) -> np.ndarray:
    """Half-width of the 95% Student-t interval of the mean over axis 0."""
    n = len(values)
    if n < 2:
        return np.zeros(values.shape[1:])
    return stats.t.ppf(0.975, n - 1) * values.std(axis=0, ddof=1) / math.sqrt(n)


def _clean(values: Any) -> list[Any]:
    """Floats for JSON, NaN as null."""
    return [None if (isinstance(v, float) and math.isnan(v)) else v
            for v in np.asarray(values, dtype=float).tolist()]


def summarize(results: Sequence[RunResult], algorithms: Sequence[str]) -> dict[str, Any]:
    """The contract's summary.json content, plus medians and Fig. 3's metrics."""
    out: dict[str, Any] = {}
    for name in algorithms:
        runs = sorted((r for r in results if r.algorithm == name), key=lambda r: r.seed)
        if not runs:
            continue
        trials = runs[0].trials
        success = np.array([r.success for r in runs])
        mean = success.mean(axis=0)
        median = np.median(success, axis=0)
        reward = np.array([r.reward_per_step for r in runs]).mean(axis=0)
        to_goal = np.array([r.steps_to_goal for r in runs])
        # Actions to the goal average over the seeds that docked at all at that point.
        found = np.isfinite(to_goal)
        to_goal = np.where(found.any(axis=0), np.where(found, to_goal, 0.0).sum(axis=0)
                           / np.maximum(found.sum(axis=0), 1), math.nan)
        out[name] = {
            'label': label(name),
            'trials_to_80': trials_to(trials, mean, 0.8),
            'trials_to_80_sustained': trials_sustained(trials, mean, 0.8),
            'trials_to_90': trials_to(trials, mean, 0.9),
            'trials_to_95_median': trials_to(trials, median, 0.95),
            'curve': {
                'trials': list(trials),
                'success_mean': _clean(mean),
                'success_ci95': _clean(_ci95(success)),
                'success_median': _clean(median),
                # A mean over seeds hides how it is made: one seed stuck at 0 moves it by 0.05.
                'seeds_below_half': (success < 0.5).sum(axis=0).tolist(),
                'reward_per_step_mean': _clean(reward),
                'actions_to_goal_mean': _clean(to_goal),
            },
            'seeds': len(runs),
            'seconds_per_run': float(np.mean([r.seconds for r in runs])),
        }
    return {'algorithms': out}


def write_outputs(out_dir: pathlib.Path, summary: dict[str, Any],
                  results: Sequence[RunResult], ceilings: dict[str, float], plot: bool,
                  caption: str = '') -> None:
    """summary.json, curves.csv (means), runs.csv (every seed) and fig5.png."""
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n')
    with open(out_dir / 'curves.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['algorithm', 'trials', 'success_mean', 'success_ci95', 'success_median',
                    'reward_per_step_mean', 'actions_to_goal_mean'])
        for name, entry in summary['algorithms'].items():
            c = entry['curve']
            for row in zip(c['trials'], c['success_mean'], c['success_ci95'],
                           c['success_median'], c['reward_per_step_mean'],
                           c['actions_to_goal_mean']):
                w.writerow([name, *row])
    with open(out_dir / 'runs.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['algorithm', 'seed', 'trials', 'success', 'reward_per_step',
                    'actions_to_goal'])
        for r in sorted(results, key=lambda r: (r.algorithm, r.seed)):
            for row in zip(r.trials, r.success, r.reward_per_step, r.steps_to_goal):
                w.writerow([r.algorithm, r.seed, *row])
    if plot:
        plot_curves(summary, out_dir / 'fig5.png', ceilings, caption)


def caption_of(config: ExperimentConfig) -> str:
    """The world, seeds, trials and protocol of a run, for a figure's caption."""
    kwargs = ', '.join(f'{k}={v!r}' for k, v in config.env_kwargs)
    seeds = (f'{config.seeds} seeds' if not config.first_seed else
             f'{config.seeds} seeds ({config.first_seed}-{config.first_seed + config.seeds - 1})')
    return (f'{config.env}({kwargs}); mean of {seeds}, shaded: 95% interval of '
            f'the mean; {config.trials} learning trials, after every {config.eval_every} a '
            f'greedy evaluation of {config.eval_trials} trials (same starts for every learner)')


def plot_curves(summary: dict[str, Any], path: pathlib.Path, ceilings: dict[str, float],
                caption: str = '') -> None:
    """Fig. 5's style: % successful docking against learning trials, 95% bands.

    The legend sits beside the axes, off the data; each ceiling is a labelled dashed line.
    """
    import matplotlib
    matplotlib.use('Agg')
    import textwrap
    from matplotlib import pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 5))
    for name, entry in summary['algorithms'].items():
        c = entry['curve']
        t = np.array(c['trials'])
        m = 100 * np.array(c['success_mean'], dtype=float)
        h = 100 * np.array(c['success_ci95'], dtype=float)
        ax.plot(t, m, label=entry.get('label', label(name)), linewidth=1.5)
        ax.fill_between(t, m - h, m + h, alpha=0.15)
    for (text, value), style in zip(ceilings.items(), ('--', ':', '-.')):
        ax.axhline(100 * value, color='k', linestyle=style, linewidth=1,
                   label=f'{text} ({100 * value:.1f}%)')
    ax.set_xlabel('learning trials')
    ax.set_ylabel('successful docking (%)')
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    if caption:
        fig.text(0.01, 0.01, textwrap.fill(caption, 120), fontsize=7, va='bottom')
    fig.tight_layout(rect=(0, 0.08 if caption else 0, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def find_ceilings(config: ExperimentConfig, grid: bool = True) -> dict[str, float]:
    """The ceilings of a dock_sim env by label; {} for another env.

    The optimal policy's and, with grid, that of the best policy constant on the tabular
    learners' bins (dock_sim.ceiling).
    """
    if config.env.partition(':')[0].partition('.')[0] != 'dock_sim':
        return {}
    try:
        from dock_sim.ceiling import ceiling, grid_ceiling
    except ImportError:
        return {}
    world = load_factory(config.env)(**dict(config.env_kwargs)).config
    best = ceiling(world)
    out = {'optimal policy': float(best.success)}
    if grid:
        out['best policy on the bins'] = float(
            grid_ceiling(world, 'bins', best.policy).success)
    return out


def run_tasks(tasks: Sequence[tuple[ExperimentConfig, str, tuple[int, ...]]],
              jobs: int | None = None, scheduler: str | None = None):
    """Run (config, algorithm, seeds) groups; yield (task index, results) as each finishes.

    On a local pool of `jobs` processes (default all cores), or, given a scheduler address
    (tcp://HOST:PORT, or any address dask.distributed.Client takes), on that Dask cluster.
    A group's results depend on its config, algorithm and seeds only, so both give the same.
    """
    if scheduler:
        from dask.distributed import as_completed, Client
        with Client(scheduler) as client:
            futures = client.map(_run_task, list(enumerate(tasks)), pure=False)
            for future in as_completed(futures):
                yield future.result()
        return
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(tasks)))
    if jobs == 1:
        yield from map(_run_task, enumerate(tasks))
        return
    pool = multiprocessing.get_context('fork').Pool(jobs)
    try:
        yield from pool.imap_unordered(_run_task, enumerate(tasks))
    finally:
        pool.close()
        pool.join()


def experiment_tasks(config: ExperimentConfig
                     ) -> list[tuple[ExperimentConfig, str, tuple[int, ...]]]:
    """The (config, algorithm, seed group) tasks of one experiment."""
    size, first, end = config.eval_group, config.first_seed, config.first_seed + config.seeds
    groups = [tuple(range(i, min(i + size, end))) for i in range(first, end, size)]
    return [(config, a, g) for a in config.algorithms for g in groups]


def run_experiment(config: ExperimentConfig, jobs: int | None = None,
                   progress: Callable[[int, int, RunResult], None] | None = None,
                   scheduler: str | None = None) -> tuple[dict[str, Any], list[RunResult]]:
    """Every (algorithm, seed) run, on a local pool or a Dask cluster; (summary, runs)."""
    total = len(config.algorithms) * config.seeds
    results: list[RunResult] = []
    for _, group in run_tasks(experiment_tasks(config), jobs, scheduler):
        for result in group:
            results.append(result)
            if progress:
                progress(len(results), total, result)
    return summarize(results, config.algorithms), results


def _literal(text: str) -> Any:
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def _floats(text: str | None) -> tuple[float, ...] | None:
    return None if text is None else tuple(float(v) for v in text.split(','))


def _never(value: int | None) -> str:
    return 'never' if value is None else str(value)


def parse_args(argv: Sequence[str] | None) -> tuple[ExperimentConfig, argparse.Namespace]:
    p = argparse.ArgumentParser(
        prog='experiment', description=__doc__.split('\n\n')[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument('--env', default=None,
                   help=f'MODULE:FACTORY of the env (default: {DEFAULT_ENV} with '
                        f'{dict(FIG5_ENV_KWARGS)}, the Fig. 5 world)')
    p.add_argument('--env-arg', action='append', default=[], metavar='NAME=VALUE',
                   help='keyword argument of the factory (repeatable); e.g. preset=wide for '
                        'the harder world')
    p.add_argument('--algorithms', default='all',
                   help=f'comma-separated names or all ({",".join(PAPER_ALGORITHMS)}); also '
                        f'known: {",".join(a for a in ALGORITHMS if a not in PAPER_ALGORITHMS)}')
    p.add_argument('--seeds', type=int, default=20, help='runs per algorithm')
    p.add_argument('--first-seed', type=int, default=0,
                   help='seed of the first run (20 with --seeds 20: seeds 20-39)')
    p.add_argument('--trials', type=int, default=300, help='learning trials per run')
    p.add_argument('--eval-every', type=int, default=5, help='learning trials between evaluations')
    p.add_argument('--eval-trials', type=int, default=100, help='greedy trials per evaluation')
    p.add_argument('--out', default='results/experiment', help='output directory')
    p.add_argument('--jobs', type=int, default=None, help='worker processes (default: all cores)')
    p.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='run on the Dask cluster of this scheduler (tcp://HOST:PORT) instead of '
                        'a local process pool')
    p.add_argument('--eval-group', type=int, default=10,
                   help='seeds of a learner run in one process and evaluated in one batch')
    p.add_argument('--param', action='append', default=[], metavar='ALGO.FIELD=VALUE',
                   help='hyperparameter override, e.g. lspi.basis=poly (repeatable)')
    p.add_argument('--state-low', help='comma-separated lower state bounds (default: the '
                                       "env's, else Table IV's)")
    p.add_argument('--state-high', help='comma-separated upper state bounds')
    p.add_argument('--ceiling', type=float, help='success fraction of the optimal policy to draw')
    p.add_argument('--no-plot', action='store_true', help='skip fig5.png')
    args = p.parse_args(argv)
    names: list[str] = []
    for a in (a.strip() for a in args.algorithms.split(',')):
        for name in PAPER_ALGORITHMS if a == 'all' else (a,) if a else ():
            if name not in names:
                names.append(name)
    params = []
    for item in args.param:
        key, sep, value = item.partition('=')
        algo, dot, field = key.partition('.')
        if not sep or not dot:
            p.error(f'--param must be ALGO.FIELD=VALUE, got {item!r}')
        params.append((algo, field, _literal(value)))
    env_kwargs = dict(FIG5_ENV_KWARGS) if args.env is None else {}
    for item in args.env_arg:
        key, sep, value = item.partition('=')
        if not sep:
            p.error(f'--env-arg must be NAME=VALUE, got {item!r}')
        env_kwargs[key] = _literal(value)
    config = ExperimentConfig(
        env=args.env or DEFAULT_ENV, env_kwargs=tuple(env_kwargs.items()),
        algorithms=tuple(names), seeds=args.seeds, first_seed=args.first_seed,
        trials=args.trials, eval_every=args.eval_every, eval_trials=args.eval_trials,
        eval_group=args.eval_group,
        params=tuple(params), state_low=_floats(args.state_low),
        state_high=_floats(args.state_high))
    return config, args


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: run the experiment, print a table, write the outputs under --out."""
    try:
        config, args = parse_args(argv)
        # Fail fast in this process on a bad env or bad overrides, not in every worker.
        run_check = dataclasses.replace(config, seeds=1, trials=0, eval_trials=1,
                                        algorithms=config.algorithms[:1])
        for name in config.algorithms:
            make_config(name, **{f: v for a, f, v in config.params if a == name})
        run_one(run_check, run_check.algorithms[0], 0)
    except ConfigError as e:
        print(f'experiment: error: {e}', file=sys.stderr)
        return 2
    tty = sys.stderr.isatty()
    started = time.perf_counter()

    def progress(done: int, total: int, r: RunResult) -> None:
        elapsed = time.perf_counter() - started
        line = (f'[{done}/{total}] {r.algorithm} seed {r.seed}: final success '
                f'{r.success[-1]:.2f} ({r.seconds:.1f} s), {elapsed:.0f} s elapsed')
        if tty:
            bar = '#' * int(30 * done / total)
            print(f'\r[{bar:<30}] {line[:70]:<70}', end='' if done < total else '\n',
                  file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)

    summary, results = run_experiment(config, args.jobs, progress, args.scheduler)
    wall = time.perf_counter() - started
    summary['wall_seconds'] = wall
    summary['config'] = dataclasses.asdict(config)
    if args.ceiling is not None:
        ceilings = {'optimal policy': args.ceiling}
    else:
        tabular = any(ALGORITHMS[a][0].__module__.endswith('tabular') for a in config.algorithms)
        ceilings = find_ceilings(config, grid=tabular and not args.no_plot)
    summary['ceiling'] = ceilings.get('optimal policy')
    summary['ceilings'] = ceilings
    out = pathlib.Path(args.out)
    write_outputs(out, summary, results, ceilings, not args.no_plot, caption_of(config))
    print(f'{"algorithm":<24} {"to 80%":>7} {"80% held":>9} {"to 90%":>7} {"final":>6} '
          f'{"median final":>13}')
    for e in summary['algorithms'].values():
        c = e['curve']
        print(f'{e["label"]:<24} {_never(e["trials_to_80"]):>7} '
              f'{_never(e["trials_to_80_sustained"]):>9} {_never(e["trials_to_90"]):>7} '
              f'{c["success_mean"][-1]:>6.2f} {c["success_median"][-1]:>13.2f}')
    print(f'wall time {wall:.1f} s; wrote {out}/summary.json, curves.csv, runs.csv'
          + ('' if args.no_plot else ', fig5.png'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
