"""LSPI+ with a learned local model: the model-based part of LSPI+ made to generalise.

The literal LSPI+ (lspi_agents.LspiPlus) keeps its empirical model n, C, u on the paper's
grid, whose 10 deg cells are wider than the goal's +-5 deg, and its model-free basis cannot
tell docking from crashing either (docs/algorithms.md). This variant keeps the idea of Section
IV.B, "make the most of the available training data" by solving the Bellman equations of a
model built from all experience, but builds the model so that it generalises:

- Dynamics: a relocatable local model (the effect of an action varies smoothly over the state
  space): the next state of any state x under action a is x plus the mean displacement of the
  `neighbours` real transitions with action a that started closest to x.
- Outcomes: where a predicted next state lands decides what happens there, as in the real
  task: it gets the reward and termination of the real transition that landed closest to it.
- Solution: the model's Bellman equations on a fine grid with multilinear interpolation
  between grid points, an averager (Gordon 1995), so value iteration converges; warm-started
  from the previous solution, it needs few sweeps after each trial.

Everything is in the state box scaled to [0, 1]^d, so no unit or task constant is built in.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from scipy.spatial import cKDTree

from dock_learning.agent import Agent
from dock_learning.errors import ConfigError
from dock_learning.lspi_agents import SampleStore

__all__ = ['ModelLspiPlus', 'ModelLspiPlusConfig', 'multilinear']


@dataclasses.dataclass(frozen=True)
class ModelLspiPlusConfig:
    """Hyperparameters of LSPI+ with the learned local model."""

    gamma: float = 0.9
    """Discount per decision (the paper's 0.9)."""
    epsilon: float = 0.1
    """Probability of a uniformly random action while learning."""
    neighbours: int = 4
    """Real transitions averaged to predict a displacement."""
    grid_points: tuple[int, ...] = (81, 76)
    """Points of the planning grid per state dimension (2 deg x 0.04 m on the dock's box)."""
    tol: float = 1e-3
    """Value iteration stops when no value moves by more than this."""
    max_sweeps: int = 500
    """Cap on value-iteration sweeps per planning."""
    dense_trials: int = 20
    """Plan after every one of the first this many trials ..."""
    plan_interval: int = 5
    """... and after every plan_interval-th trial from then on, when the model changes little."""

    def __post_init__(self) -> None:
        if not 0 <= self.gamma < 1:
            raise ConfigError(f'gamma must be in [0, 1), got {self.gamma}')
        if not 0 <= self.epsilon <= 1:
            raise ConfigError(f'epsilon must be in [0, 1], got {self.epsilon}')
        if self.neighbours < 1 or self.plan_interval < 1 or self.max_sweeps < 1:
            raise ConfigError('neighbours, plan_interval and max_sweeps must be >= 1')
        if min(self.grid_points) < 2:
            raise ConfigError(f'grid_points must be >= 2 each, got {self.grid_points}')


def multilinear(table: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Interpolate table (a regular grid over [0, 1]^d) at points u (n, d), clipped to the box."""
    shape = np.array(table.shape)
    x = np.clip(u, 0.0, 1.0) * (shape - 1)
    i = np.minimum(x.astype(np.int64), shape - 2)
    f = x - i
    out = np.zeros(len(u))
    for corner in itertools.product((0, 1), repeat=len(shape)):
        c = np.array(corner)
        weight = np.prod(np.where(c == 1, f, 1.0 - f), axis=1)
        out += weight * table[tuple((i + c).T)]
    return out


class ModelLspiPlus(Agent):
    """Learn the local model from every transition; re-solve it after trials."""

    algorithm = 'lspi_plus'

    def __init__(self, config: ModelLspiPlusConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        if len(config.grid_points) != self.low.size:
            raise ConfigError(f'grid_points {config.grid_points} must have one entry per state '
                              f'dimension ({self.low.size})')
        axes = [np.linspace(0.0, 1.0, p) for p in config.grid_points]
        self.nodes = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing='ij')], axis=1)
        self.samples = SampleStore(self.low.size, 0)
        self.v = np.zeros(len(self.nodes))
        self.q = np.zeros((len(self.nodes), n_actions))
        self.sweeps = 0

    def scale(self, states: np.ndarray) -> np.ndarray:
        return (np.atleast_2d(states) - self.low) / (self.high - self.low)

    def q_values(self, states: np.ndarray) -> np.ndarray:
        u = self.scale(states)
        shape = self.config.grid_points
        return np.stack([multilinear(self.q[:, a].reshape(shape), u)
                         for a in range(self.n_actions)], axis=1)

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        self.samples.add(s=obs, a=action, r=reward, s_next=next_obs, absorbing=terminated)

    def end_trial(self) -> None:
        super().end_trial()
        c = self.config
        due = self.trials <= c.dense_trials or self.trials % c.plan_interval == 0
        if self.samples.n and due:
            self.plan()

    def model(self) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
        """Per action: predicted next state (scaled), reward and termination of every node."""
        s = self.samples
        u, u_next = self.scale(s.view('s')), self.scale(s.view('s_next'))
        a, absorbing = s.view('a'), s.view('absorbing')
        landings = cKDTree(u_next)
        nexts, rewards, ends = [], [], []
        for action in range(self.n_actions):
            # Displacements of full steps: a transition cut short by the end of the trial
            # would understate the effect, so those serve only when nothing else is known.
            mask = (a == action) & ~absorbing
            if not mask.any():
                mask = a == action
            if mask.any():
                k = min(self.config.neighbours, int(mask.sum()))
                _, j = cKDTree(u[mask]).query(self.nodes, k=k)
                j = j.reshape(len(self.nodes), k)
                step = (u_next[mask] - u[mask])[j].mean(axis=1)
            else:
                step = np.zeros_like(self.nodes)
            predicted = self.nodes + step
            _, nearest = landings.query(predicted)
            nexts.append(predicted)
            rewards.append(s.view('r')[nearest])
            ends.append(absorbing[nearest])
        return nexts, rewards, ends

    def plan(self) -> None:
        """Value iteration on the model from the previous values (Gordon's averager)."""
        c = self.config
        nexts, rewards, ends = self.model()
        shape = c.grid_points
        v = self.v
        self.sweeps = 0
        for _ in range(c.max_sweeps):
            self.sweeps += 1
            table = v.reshape(shape)
            q = np.stack([rewards[a] + c.gamma * np.where(ends[a], 0.0,
                                                          multilinear(table, nexts[a]))
                          for a in range(self.n_actions)], axis=1)
            v_new = q.max(axis=1)
            done = np.abs(v_new - v).max() < c.tol
            v = v_new
            if done:
                break
        self.v, self.q = v, q

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {'v': self.v, 'q': self.q,
                **{f'sample_{k}': x for k, x in self.samples.arrays().items()}}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.v, self.q = arrays['v'].copy(), arrays['q'].copy()
        self.samples.set_arrays({k[len('sample_'):]: x for k, x in arrays.items()
                                 if k.startswith('sample_')})
