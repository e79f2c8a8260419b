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
from scipy import sparse
from scipy.spatial import cKDTree

from dock_learning.agent import Agent
from dock_learning.errors import ConfigError
from dock_learning.lspi_agents import SampleStore

__all__ = ['ModelLspiPlus', 'ModelLspiPlusConfig', 'interpolation_weights', 'multilinear']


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
    bootstrap: bool = True
    """Act on the model of a bootstrap resample of the transitions (Thompson-style exploration)."""

    def __post_init__(self) -> None:
        if not 0 <= self.gamma < 1:
            raise ConfigError(f'gamma must be in [0, 1), got {self.gamma}')
        if not 0 <= self.epsilon <= 1:
            raise ConfigError(f'epsilon must be in [0, 1], got {self.epsilon}')
        if self.neighbours < 1 or self.plan_interval < 1 or self.max_sweeps < 1:
            raise ConfigError('neighbours, plan_interval and max_sweeps must be >= 1')
        if min(self.grid_points) < 2:
            raise ConfigError(f'grid_points must be >= 2 each, got {self.grid_points}')


def interpolation_weights(shape: tuple[int, ...], u: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Flat grid indices and weights, both (n, 2^d), of points u (n, d) clipped to [0, 1]^d.

    The grid is regular over [0, 1]^d with `shape` points; the value at u is
    sum(values.ravel()[index] * weight, axis=1).
    """
    dims = np.array(shape)
    x = np.clip(u, 0.0, 1.0) * (dims - 1)
    i = np.minimum(x.astype(np.int64), dims - 2)
    f = x - i
    corners = np.array(list(itertools.product((0, 1), repeat=len(shape))))
    index = np.ravel_multi_index(tuple(np.moveaxis(i[:, None, :] + corners[None], 2, 0)),
                                 shape)
    weight = np.prod(np.where(corners[None] == 1, f[:, None, :], 1.0 - f[:, None, :]), axis=2)
    return index, weight


def multilinear(table: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Interpolate table (a regular grid over [0, 1]^d) at points u (n, d), clipped to the box."""
    index, weight = interpolation_weights(table.shape, u)
    return np.sum(table.ravel()[index] * weight, axis=1)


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
        self.v_act, self.q_act = self.v, self.q
        self.sweeps = 0

    def scale(self, states: np.ndarray) -> np.ndarray:
        return (np.atleast_2d(states) - self.low) / (self.high - self.low)

    def interpolate(self, q: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Q tabulated on the nodes, (nodes, actions), at states (n, d): (n, actions)."""
        index, weight = interpolation_weights(self.config.grid_points, self.scale(states))
        return np.einsum('nk,nka->na', weight, q[index])

    def q_values(self, states: np.ndarray) -> np.ndarray:
        return self.interpolate(self.q, states)

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        self.samples.add(s=obs, a=action, r=reward, s_next=next_obs, absorbing=terminated)

    def end_trial(self) -> None:
        super().end_trial()
        c = self.config
        due = self.trials <= c.dense_trials or self.trials % c.plan_interval == 0
        if self.samples.n and due:
            self.plan()

    def model(self, rows: np.ndarray | None = None
              ) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
        """Per action: predicted next state (scaled), reward and termination of every node.

        rows selects (with repetition) the transitions the model is built from; all by default.
        """
        s = self.samples
        rows = np.arange(s.n) if rows is None else rows
        u, u_next = self.scale(s.view('s')[rows]), self.scale(s.view('s_next')[rows])
        a, absorbing, r = s.view('a')[rows], s.view('absorbing')[rows], s.view('r')[rows]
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
            rewards.append(r[nearest])
            ends.append(absorbing[nearest])
        return nexts, rewards, ends

    def plan(self) -> None:
        """Solve the model of all transitions for greedy(); a resample's for act()."""
        self.v, self.q = self.solve(self.model(), self.v)
        if self.config.bootstrap:
            rows = self.rng.integers(0, self.samples.n, self.samples.n)
            self.v_act, self.q_act = self.solve(self.model(rows), self.v_act)
        else:
            self.v_act, self.q_act = self.v, self.q

    def exploration_scores(self, obs: np.ndarray) -> np.ndarray:
        return self.interpolate(self.q_act, obs)[0]

    def solve(self, model: tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]],
              v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value iteration on a model from values v (Gordon's averager): (V, Q)."""
        c = self.config
        nexts, rewards, ends = model
        # The landings stay put during the sweeps: their interpolation weights are computed
        # once, with the discount and the termination folded in.
        n = len(self.nodes)
        backup = []
        for a in range(self.n_actions):
            index, weight = interpolation_weights(c.grid_points, nexts[a])
            weight = c.gamma * weight * ~ends[a][:, None]
            indptr = np.arange(0, index.size + 1, index.shape[1])
            backup.append(sparse.csr_matrix((weight.ravel(), index.ravel(), indptr), (n, n)))
        self.sweeps = 0
        for _ in range(c.max_sweeps):
            self.sweeps += 1
            q = np.stack([rewards[a] + backup[a] @ v for a in range(self.n_actions)], axis=1)
            v_new = q.max(axis=1)
            done = np.abs(v_new - v).max() < c.tol
            v = v_new
            if done:
                break
        return v, q

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {'v': self.v, 'q': self.q, 'v_act': self.v_act, 'q_act': self.q_act,
                **{f'sample_{k}': x for k, x in self.samples.arrays().items()}}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.v, self.q = arrays['v'].copy(), arrays['q'].copy()
        self.v_act, self.q_act = arrays['v_act'].copy(), arrays['q_act'].copy()
        self.samples.set_arrays({k[len('sample_'):]: x for k, x in arrays.items()
                                 if k.startswith('sample_')})
