"""LSPI and LSPI+ as agents: samples are kept, policy iteration runs at the end of each trial.

LSPI (Lagoudakis & Parr 2003; the paper's Section IV.A): LSTDQ over every sample collected so
far, repeated with the greedy policy until the weights move less than `tol`. LSPI+ (Section
IV.B-D, Tables II-III): see LspiPlus and docs/algorithms.md for the readings chosen.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from dock_learning.agent import Agent
from dock_learning.errors import ConfigError
from dock_learning.features import Grid, make_basis
from dock_learning.lstdq import block_features, greedy_actions, lspi, lstdq, solve

__all__ = ['Lspi', 'LspiConfig', 'LspiPlus', 'LspiPlusConfig']


@dataclasses.dataclass(frozen=True)
class LspiConfig:
    """Hyperparameters of LSPI."""

    gamma: float = 0.9
    """Discount per decision (the paper's 0.9)."""
    epsilon: float = 0.4
    """Probability of a uniformly random action while learning (the paper's 0.4)."""
    temperature: float | None = None
    """When not uniform: the greedy action (None), or Boltzmann exploration, action a with
    probability proportional to exp(Q(s, a) / temperature), so actions whose values differ by
    much less than the temperature are tried about equally often."""
    basis: str = 'rbf'
    """State basis: paper (Eq. 3), poly, rbf, tiles or tabular (features.BASES)."""
    basis_options: tuple[tuple[str, Any], ...] = ()
    """Keyword arguments of the basis, as (name, value) pairs, e.g. (('degree', 3),)."""
    tol: float = 1e-3
    """Policy iteration stops when ||w_(i+1) - w_i|| falls below this (the paper's 0.001)."""
    max_iterations: int = 20
    """Cap on LSTDQ solves per policy iteration, for when policies cycle."""
    ridge: float = 1e-3
    """Tikhonov term added to G before solving, so a singular G still gives finite weights."""
    dense_trials: int = 20
    """Policy iteration after every one of the first this many trials ..."""
    update_interval: int = 5
    """... then after every update_interval-th trial (1: after every trial, as the paper) ..."""
    late_trials: int | None = None
    """... until this many trials (None: for ever), then ..."""
    late_interval: int = 25
    """... after every late_interval-th trial, when a few more trials barely move the weights."""

    def __post_init__(self) -> None:
        if not 0 <= self.gamma < 1:
            raise ConfigError(f'gamma must be in [0, 1), got {self.gamma}')
        if not 0 <= self.epsilon <= 1:
            raise ConfigError(f'epsilon must be in [0, 1], got {self.epsilon}')
        if self.max_iterations < 1:
            raise ConfigError(f'max_iterations must be >= 1, got {self.max_iterations}')
        if self.temperature is not None and not self.temperature > 0:
            raise ConfigError(f'temperature must be > 0 or None, got {self.temperature}')
        if self.ridge < 0 or self.tol <= 0:
            raise ConfigError('ridge must be >= 0 and tol > 0')
        if self.update_interval < 1 or self.late_interval < 1:
            raise ConfigError('update_interval and late_interval must be >= 1')


class SampleStore:
    """Growing arrays of (s, a, r, s', absorbing) with the state features cached."""

    def __init__(self, d: int, k: int) -> None:
        self.n = 0
        self.s = np.zeros((64, d))
        self.a = np.zeros(64, dtype=np.int64)
        self.r = np.zeros(64)
        self.s_next = np.zeros((64, d))
        self.absorbing = np.zeros(64, dtype=bool)
        self.psi = np.zeros((64, k))
        self.psi_next = np.zeros((64, k))

    names = ('s', 'a', 'r', 's_next', 'absorbing', 'psi', 'psi_next')

    def add(self, **values: Any) -> None:
        if self.n == len(self.a):
            for name in self.names:
                old = getattr(self, name)
                new = np.zeros((2 * len(old),) + old.shape[1:], dtype=old.dtype)
                new[:self.n] = old[:self.n]
                setattr(self, name, new)
        for name, value in values.items():
            getattr(self, name)[self.n] = value
        self.n += 1

    def view(self, name: str) -> np.ndarray:
        return getattr(self, name)[:self.n]

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: self.view(name) for name in self.names}

    def set_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.n = len(arrays['a'])
        for name in self.names:
            setattr(self, name, arrays[name].copy())


class Lspi(Agent):
    """Model-free LSPI over all samples so far, run at the end of every trial."""

    algorithm = 'lspi'

    def __init__(self, config: LspiConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.basis = make_basis(config.basis, self.low, self.high, **dict(config.basis_options))
        self.k = self.basis.n_features
        self.w = np.zeros(n_actions * self.k)  # the paper's zero initial weights
        self.samples = SampleStore(self.low.size, self.k)
        self.iterations = 0
        self._psi_key: bytes | None = None
        self._psi = np.zeros(self.k)

    def q_values(self, states: np.ndarray) -> np.ndarray:
        return self.basis(states) @ self.w.reshape(self.n_actions, self.k).T

    def psi_one(self, obs: np.ndarray) -> np.ndarray:
        """psi(obs) of one state, remembered: a step's next state is the next act()'s state."""
        key = obs.tobytes()
        if key != self._psi_key:
            self._psi_key, self._psi = key, self.basis(obs[None])[0]
        return self._psi

    def exploration_scores(self, obs: np.ndarray) -> np.ndarray:
        return self.w.reshape(self.n_actions, self.k) @ self.psi_one(obs)

    def choose(self, scores: np.ndarray) -> int:
        if self.config.temperature is None:
            return super().choose(scores)
        weights = np.exp((scores - scores.max()) / self.config.temperature)
        return int(self.rng.choice(self.n_actions, p=weights / weights.sum()))

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        psi = self.psi_one(obs)
        self.samples.add(s=obs, a=action, r=reward, s_next=next_obs, absorbing=terminated,
                         psi=psi, psi_next=self.psi_one(next_obs))

    def end_trial(self) -> None:
        super().end_trial()
        c = self.config
        late = c.late_trials is not None and self.trials > c.late_trials
        due = self.trials <= c.dense_trials or self.trials % (
            c.late_interval if late else c.update_interval) == 0
        if self.samples.n and due:
            self.improve()

    def improve(self) -> None:
        """Policy iteration over the stored samples, from the current weights."""
        c, s = self.config, self.samples
        result = lspi(s.view('psi'), s.view('a'), s.view('r'), s.view('psi_next'),
                      s.view('absorbing'), self.n_actions, c.gamma, self.w, c.tol,
                      c.max_iterations, c.ridge)
        self.w, self.iterations = result.w, result.iterations

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {'w': self.w, **{f'sample_{k}': v for k, v in self.samples.arrays().items()}}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.w = arrays['w'].copy()
        self.samples.set_arrays({k[len('sample_'):]: v for k, v in arrays.items()
                                 if k.startswith('sample_')})


@dataclasses.dataclass(frozen=True)
class LspiPlusConfig(LspiConfig):
    """Hyperparameters of LSPI+ (Tables II-III)."""

    model_iterations: int = 2
    """N of Table III: LSQModel solves after each model-free LSQ."""
    theta: float = 0.0
    """Eq. 13's threshold: a model pair enters LSQModel only if its priority exceeds this."""
    grid_points: tuple[int, ...] = (17, 16)
    """Cells of the empirical model n, C, u (Table IV's grid by default)."""


class LspiPlus(Lspi):
    """LSPI+ read literally from Tables II-III.

    The empirical model (Section IV.B) counts, per state-action pair of the grid, n(s, a)
    visits, C(s, a, s') transitions to each next cell and u(s, a) summed reward; transitions
    into absorbing states go to no next cell. LSQModel is LSTDQ on that model, G = Phi^T
    (N - gamma C Pi) Phi and b = Phi^T u (Eq. 10, with the discount and the policy that Eq. 5
    has), over the pairs whose Eq. 13 priority exceeds theta. Table III alternates one
    model-free LSQ on the samples with model_iterations LSQModel solves until the weights
    settle.
    """

    algorithm = 'lspi_plus_paper'

    def __init__(self, config: LspiPlusConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.grid = Grid(self.low, self.high, config.grid_points)
        cells = self.grid.n_cells
        self.psi_cells = self.basis(self.grid.centres())
        self.n = np.zeros((cells, n_actions))
        self.C = np.zeros((cells, n_actions, cells))
        self.u = np.zeros((cells, n_actions))
        self.visits = np.zeros(cells)

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        super().learn(obs, action, reward, next_obs, terminated, truncated)
        cell = int(self.grid.index(obs)[0])
        self.visits[cell] += 1  # Eq. 13's state-priority: +1 per visit
        self.n[cell, action] += 1
        self.u[cell, action] += reward
        if not terminated:
            self.C[cell, action, int(self.grid.index(next_obs)[0])] += 1

    def priorities(self, w: np.ndarray) -> np.ndarray:
        """Eq. 13: p = reward + (gamma Q(s', a') - Q(s, a)) * state-priority, per model pair.

        reward is the model's mean reward and Q(s', a') the expectation over its next cells
        under the greedy policy of w; the magnitude is compared with theta.
        """
        q = self.psi_cells @ w.reshape(self.n_actions, self.k).T
        v_next = q.max(axis=1)
        seen = np.maximum(self.n, 1)
        expected = (self.C @ v_next) / seen
        p = self.u / seen + (self.config.gamma * expected - q) * self.visits[:, None]
        return np.where(self.n > 0, np.abs(p), 0.0)

    def lsq_model(self, w: np.ndarray) -> np.ndarray:
        """Table II: LSTDQ on the prioritized pairs of the empirical model."""
        cells, actions = np.nonzero(self.priorities(w) > self.config.theta)
        if cells.size == 0:
            return w
        phi = block_features(self.psi_cells[cells], actions, self.n_actions)
        pi = greedy_actions(self.psi_cells, w, self.n_actions)
        phi_pi = block_features(self.psi_cells, pi, self.n_actions)
        counts = self.n[cells, actions]
        G = phi.T @ (counts[:, None] * phi
                     - self.config.gamma * (self.C[cells, actions] @ phi_pi))  # Eq. 10-11
        b = phi.T @ self.u[cells, actions]  # Eq. 10, 12
        return solve(G, b, self.config.ridge)

    def improve(self) -> None:
        c, s = self.config, self.samples
        w = self.w
        self.iterations = 0
        for _ in range(c.max_iterations):
            self.iterations += 1
            w_new = lstdq(s.view('psi'), s.view('a'), s.view('r'), s.view('psi_next'),
                          greedy_actions(s.view('psi_next'), w, self.n_actions),
                          s.view('absorbing'), self.n_actions, c.gamma, c.ridge)
            for _ in range(c.model_iterations):
                w_new = self.lsq_model(w_new)
            converged = np.linalg.norm(w_new - w) < c.tol
            w = w_new
            if converged:
                break
        self.w = w

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {**super().state_arrays(), 'n': self.n, 'C': self.C, 'u': self.u,
                'visits': self.visits}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        super().set_state_arrays(arrays)
        for name in ('n', 'C', 'u', 'visits'):
            setattr(self, name, arrays[name].copy())
