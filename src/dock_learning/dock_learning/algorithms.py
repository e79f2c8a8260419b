"""The registry of learners by name, with hyperparameter overrides and loading saved agents."""

from __future__ import annotations

import dataclasses
import os
import typing
from typing import Any

import numpy as np

from dock_learning.agent import Agent, read_saved
from dock_learning.errors import ConfigError
from dock_learning.lspi_agents import Lspi, LspiConfig, LspiPlus, LspiPlusConfig
from dock_learning.model_based import ModelLspiPlus, ModelLspiPlusConfig, RewardModel
from dock_learning.tabular import (DynaQ, DynaQConfig, DynaQPS, DynaQPSConfig, DynaQPSDE,
                                   DynaQPSDEConfig, QLearning, QLearningConfig)

__all__ = ['ALGORITHMS', 'LABELS', 'PAPER_ALGORITHMS', 'TABULAR_ALGORITHMS', 'label', 'load_agent',
           'make_agent', 'make_config']

ALGORITHMS: dict[str, tuple[type[Agent], Any]] = {
    # The paper's information: learns the rewards and the dynamics (never given the reward
    # function). It explores by acting on a bootstrap resample's model alone (no epsilon),
    # drawn anew after every trial up to 50: each resample is another guess of where docking
    # lies (docs/results.md measures both choices). Until it has docked, every other one of
    # its first 20 trials follows greedy LSPI over the same samples instead (lsq_explorer).
    'lspi_plus': (ModelLspiPlus, ModelLspiPlusConfig(
        known_rewards=False, bootstrap=True, epsilon=0.0, dense_trials=50, lsq_explorer=True)),
    # Knows the task: plans with the env's declared reward function, learns the dynamics only.
    'lspi_plus_known_task': (ModelLspiPlus, ModelLspiPlusConfig()),
    # Indicators of Table IV's bins (alpha = 0 an edge) and of the square's side at any
    # distance; ridge 1 (a pseudo-sample) lets the side speak where the bins have no data.
    # Boltzmann exploration at temperature 4, what delaying a -50 ending by one decision is
    # worth (50 x (1 - 0.9) - 1): turns whose values differ by about that, as when only
    # failures have been seen, are both tried, so a policy fitted to failing later does not
    # keep the robot from docking (docs/algorithms.md).
    'lspi': (Lspi, LspiConfig(basis='bin_levels', ridge=1.0, epsilon=0.0, temperature=4.0,
                              late_trials=50)),
    'q_learning': (QLearning, QLearningConfig()),
    # The three Dyna learners plan alike: 5 expected updates per real step.
    'dyna_q': (DynaQ, DynaQConfig()),
    'dyna_q_ps': (DynaQPS, DynaQPSConfig()),
    'dyna_q_ps_de': (DynaQPSDE, DynaQPSDEConfig()),
    # The paper's own settings exactly: Eq. 3's basis, epsilon 0.4, gamma 0.9.
    'lspi_paper': (Lspi, LspiConfig(basis='paper', update_interval=1)),
    'lspi_plus_paper': (LspiPlus, LspiPlusConfig(basis='paper', update_interval=1)),
    'lspi_plus_literal': (LspiPlus, LspiPlusConfig(epsilon=0.1)),
    # The learned local model learning the outcomes too (the previous lspi_plus).
    'lspi_plus_learned': (ModelLspiPlus, ModelLspiPlusConfig(
        neighbours=4, dynamics='mean', known_rewards=False, bootstrap=True, noise_samples=0,
        dense_trials=20, late_trials=None, blend_endings=False)),
}
"""name -> (agent class, default configuration)."""

PAPER_ALGORITHMS = ('lspi_plus', 'lspi', 'q_learning', 'dyna_q', 'dyna_q_ps', 'dyna_q_ps_de')
"""The six learners of the paper's Fig. 5, what `--algorithms all` runs."""

TABULAR_ALGORITHMS = ('q_learning', 'dyna_q', 'dyna_q_ps', 'dyna_q_ps_de')
"""The paper's tabular baselines (tabular.py), in the order Fig. 5 ranks them."""

LABELS: dict[str, str] = {
    'lspi_plus': 'LSPI+',
    'lspi_plus_known_task': 'LSPI+ (knows the task)',
    'lspi': 'LSPI',
    'q_learning': 'Q-learning',
    'dyna_q': 'Dyna-Q',
    'dyna_q_ps': 'Dyna-Q+PS',
    'dyna_q_ps_de': 'Dyna-Q+PS+DE',
    'lspi_paper': "LSPI (paper's settings)",
    'lspi_plus_paper': "LSPI+ (paper's settings)",
    'lspi_plus_literal': 'LSPI+ (literal reading)',
    'lspi_plus_learned': 'LSPI+ (learned local model)',
}
"""name -> the label tables and plots use; a learner given the task's reward function says so."""


def label(name: str) -> str:
    """The label of learner name in tables and plots (the name itself if it has none)."""
    return LABELS.get(name, name)


def _coerce(value: Any, hint: Any) -> Any:
    """Turn JSON or command-line values (lists) back into a field's tuple type."""
    if typing.get_origin(hint) is tuple and isinstance(value, (list, tuple)):
        return tuple(tuple(v) if isinstance(v, list) else v for v in value)
    return value


def make_config(name: str, **overrides: Any) -> Any:
    """The default configuration of algorithm name with some fields replaced."""
    if name not in ALGORITHMS:
        raise ConfigError(f'unknown algorithm {name!r}; known: {", ".join(ALGORITHMS)}')
    default = ALGORITHMS[name][1]
    hints = typing.get_type_hints(type(default))
    unknown = sorted(set(overrides) - set(hints))
    if unknown:
        raise ConfigError(f'{name} has no hyperparameter(s) {unknown}; known: {sorted(hints)}')
    return dataclasses.replace(default, **{k: _coerce(v, hints[k])
                                           for k, v in overrides.items()})


def make_agent(name: str, low: np.ndarray, high: np.ndarray, n_actions: int,
               rng: np.random.Generator, reward_model: RewardModel | None = None,
               **overrides: Any) -> Agent:
    """A fresh learner called name for the state box [low, high] and n_actions actions.

    reward_model, the task's reward function (next states -> reward, terminated), goes to
    the learners that use it (`takes_reward_model`); the others learn the rewards.
    """
    config = make_config(name, **overrides)
    if n_actions < 2:
        raise ConfigError(f'a learner needs at least 2 actions, got {n_actions}')
    cls = ALGORITHMS[name][0]
    extra = {'reward_model': reward_model} if cls.takes_reward_model(config) else {}
    agent = cls(config, low, high, n_actions, rng, **extra)
    agent.algorithm = name
    return agent


def load_agent(path: str | os.PathLike, reward_model: RewardModel | None = None) -> Agent:
    """The agent Agent.save() wrote to path, generator state included.

    A reward function is code, not saved state: give it again for a learner that uses one.
    """
    meta, arrays = read_saved(path)
    agent = make_agent(meta['algorithm'], np.array(meta['low']), np.array(meta['high']),
                       meta['n_actions'], np.random.default_rng(), reward_model,
                       **meta['config'])
    agent.restore(meta, arrays)
    return agent
