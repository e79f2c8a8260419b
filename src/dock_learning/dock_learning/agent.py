"""The interface every learner shares, with checking, exploration and atomic save/load.

An agent sees a trial as a stream of transitions: `act(obs)` picks the exploratory action,
`observe(...)` learns from the transition that followed, `end_trial()` closes the trial (the
batch learners, LSPI and LSPI+, do their policy iteration there), and `greedy(obs)` or
`greedy_batch(obs)` is the learned policy, with no exploration and no learning, as the
evaluation trials of the paper's protocol use it.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import tempfile
from typing import Any, ClassVar

import numpy as np

from dock_learning.errors import SampleError

__all__ = ['Agent', 'read_saved', 'write_atomic']


class Agent:
    """Base of every learner: argument checks, epsilon-greedy exploration and persistence."""

    algorithm: ClassVar[str]
    """The name the registry and saved files use."""
    accepts_reward_model: ClassVar[bool] = False
    """Whether the constructor takes the task's reward function (reward_model=)."""

    @classmethod
    def takes_reward_model(cls, config: Any) -> bool:
        """Whether a learner of this class with this configuration is given the reward function."""
        return cls.accepts_reward_model

    def __init__(self, config: Any, low: np.ndarray, high: np.ndarray, n_actions: int,
                 rng: np.random.Generator) -> None:
        self.config = config
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        self.n_actions = int(n_actions)
        self.rng = rng
        self.steps = 0
        self.trials = 0

    def q_values(self, states: np.ndarray) -> np.ndarray:
        """Q(s, a) for a batch of states (n, d) as an (n, n_actions) array."""
        raise NotImplementedError

    def learn(self, obs: np.ndarray, action: int, reward: float, next_obs: np.ndarray,
              terminated: bool, truncated: bool) -> None:
        """Learn from one checked transition."""
        raise NotImplementedError

    def state_arrays(self) -> dict[str, np.ndarray]:
        """Every learned quantity, for save(); load() gives them back to set_state_arrays()."""
        raise NotImplementedError

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore what state_arrays() returned."""
        raise NotImplementedError

    def exploration_scores(self, obs: np.ndarray) -> np.ndarray:
        """The values act() maximises when it does not explore at random: Q by default."""
        return self.q_values(obs[None])[0]

    def check_obs(self, obs: Any) -> np.ndarray:
        """Return obs as a float vector of the state's dimension, or raise SampleError."""
        arr = np.asarray(obs, dtype=float)
        if arr.shape != self.low.shape:
            raise SampleError(f'observation must have shape {self.low.shape}, got {arr.shape}')
        if not np.isfinite(arr).all():
            raise SampleError(f'observation must be finite, got {arr}')
        return arr

    def act(self, obs: Any) -> int:
        """Exploratory action: uniform with probability epsilon, else choose()'s."""
        obs = self.check_obs(obs)
        if self.rng.random() < self.config.epsilon:
            return int(self.rng.integers(self.n_actions))
        return self.choose(self.exploration_scores(obs))

    def choose(self, scores: np.ndarray) -> int:
        """The action act() takes when it does not explore uniformly: the best, ties at random."""
        best = np.flatnonzero(scores == scores.max())
        return int(best[0] if best.size == 1 else self.rng.choice(best))

    def greedy(self, obs: Any) -> int:
        """The learned policy's action at obs (ties to the lowest action)."""
        return int(self.greedy_batch(self.check_obs(obs)[None])[0])

    def greedy_batch(self, obs: np.ndarray) -> np.ndarray:
        """The learned policy at every row of obs (n, d)."""
        obs = np.asarray(obs, dtype=float)
        if obs.ndim != 2 or obs.shape[1] != self.low.size:
            raise SampleError(f'observations must have shape (n, {self.low.size}), got '
                              f'{obs.shape}')
        return np.argmax(self.q_values(obs), axis=1)

    def observe(self, obs: Any, action: int, reward: float, next_obs: Any,
                terminated: bool, truncated: bool = False) -> None:
        """Learn from a transition; terminated means next_obs is absorbing (no bootstrap)."""
        obs, next_obs = self.check_obs(obs), self.check_obs(next_obs)
        if not (isinstance(action, (int, np.integer)) and 0 <= action < self.n_actions):
            raise SampleError(f'action must be an int in [0, {self.n_actions}), got {action!r}')
        reward = float(reward)
        if not np.isfinite(reward):
            raise SampleError(f'reward must be finite, got {reward}')
        self.steps += 1
        self.learn(obs, int(action), reward, next_obs, bool(terminated), bool(truncated))

    def end_trial(self) -> None:
        """Close the current trial; batch learners update their policy here."""
        self.trials += 1

    def save(self, path: str | os.PathLike) -> None:
        """Write the agent to path (.npz) atomically: a temporary file, then os.replace."""
        meta = {
            'algorithm': self.algorithm,
            'config': dataclasses.asdict(self.config),
            'low': self.low.tolist(), 'high': self.high.tolist(),
            'n_actions': self.n_actions, 'steps': self.steps, 'trials': self.trials,
            'rng': self.rng.bit_generator.state,
        }
        arrays = {f'state_{k}': v for k, v in self.state_arrays().items()}
        arrays['meta'] = np.array(json.dumps(meta))
        write_atomic(path, arrays)

    def restore(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        """Set counters, generator and learned state from what save() wrote."""
        self.steps, self.trials = meta['steps'], meta['trials']
        self.rng.bit_generator.state = meta['rng']
        self.set_state_arrays(arrays)


def write_atomic(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> None:
    """np.savez to a temporary file beside path, then rename it over path."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix='.tmp')
    try:
        with os.fdopen(fd, 'wb') as f:
            np.savez(f, **arrays)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def read_saved(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read what Agent.save() wrote: (meta, state arrays)."""
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data['meta']))
        arrays = {k[len('state_'):]: data[k] for k in data.files if k.startswith('state_')}
    return meta, arrays
