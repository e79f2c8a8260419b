"""The paper's tabular baselines on its grid: Q-learning, Dyna-Q, Dyna-Q+PS, Dyna-Q+PS+DE.

The grid is Table IV's (alpha every 10 deg, distance every 0.2 m; see features.Grid). The
model of the Dyna learners is Sutton & Barto's (Section 8.2, 8.4): for each state-action pair
the last observed reward, next cell and whether the trial terminated there.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dock_learning.agent import Agent
from dock_learning.errors import ConfigError
from dock_learning.features import Grid

__all__ = [
    'DynaQ', 'DynaQConfig', 'DynaQPS', 'DynaQPSConfig', 'DynaQPSDE', 'DynaQPSDEConfig',
    'QLearning', 'QLearningConfig',
]


@dataclasses.dataclass(frozen=True)
class QLearningConfig:
    """Hyperparameters of tabular Q-learning."""

    gamma: float = 0.9
    """Discount per decision (the paper's 0.9)."""
    epsilon: float = 0.4
    """Probability of a uniformly random action while learning (the paper's 0.4)."""
    learning_rate: float = 0.5
    """Step size of the temporal-difference update."""
    grid_points: tuple[int, ...] = (17, 16)
    """Sample points per state dimension: (17, 16) is Table IV's 10 deg x 0.2 m grid."""

    def __post_init__(self) -> None:
        if not 0 <= self.gamma <= 1:
            raise ConfigError(f'gamma must be in [0, 1], got {self.gamma}')
        if not 0 <= self.epsilon <= 1:
            raise ConfigError(f'epsilon must be in [0, 1], got {self.epsilon}')
        if not 0 < self.learning_rate <= 1:
            raise ConfigError(f'learning_rate must be in (0, 1], got {self.learning_rate}')


@dataclasses.dataclass(frozen=True)
class DynaQConfig(QLearningConfig):
    """Hyperparameters of Dyna-Q."""

    planning_steps: int = 10
    """Simulated updates from the model after every real step."""


@dataclasses.dataclass(frozen=True)
class DynaQPSConfig(DynaQConfig):
    """Hyperparameters of Dyna-Q with prioritized sweeping."""

    theta: float = 1e-3
    """Priority threshold: pairs whose |TD error| is at most this are not queued."""


@dataclasses.dataclass(frozen=True)
class DynaQPSDEConfig(DynaQPSConfig):
    """Hyperparameters of Dyna-Q+PS with the directed exploration of Eq. 2."""

    bonus: float = 1.0
    """epsilon of Eq. 2: the bonus is bonus * sqrt(m(s,a) / n(s,a))."""


class QLearning(Agent):
    """Watkins' Q-learning on the grid."""

    algorithm = 'q_learning'

    def __init__(self, config: QLearningConfig, low: np.ndarray, high: np.ndarray,
                 n_actions: int, rng: np.random.Generator) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.grid = Grid(self.low, self.high, config.grid_points)
        self.q = np.zeros((self.grid.n_cells, n_actions))

    def q_values(self, states: np.ndarray) -> np.ndarray:
        return self.q[self.grid.index(states)]

    def cell(self, obs: np.ndarray) -> int:
        return self.grid.index_one(obs)

    def exploration_scores(self, obs: np.ndarray) -> np.ndarray:
        return self.q[self.cell(obs)]

    def target(self, reward: float, next_cell: int, terminated: bool) -> float:
        """Return r + gamma max_a Q(s', a), without the bootstrap at an absorbing state."""
        if terminated:
            return reward
        # max() of a short Python list: numpy's ndarray.max costs microseconds per call.
        return reward + self.config.gamma * max(self.q[next_cell].tolist())

    def update(self, cell: int, action: int, reward: float, next_cell: int,
               terminated: bool) -> None:
        """One TD step of Q(s, a) toward the target."""
        target = self.target(reward, next_cell, terminated)
        self.q[cell, action] += self.config.learning_rate * (target - self.q[cell, action])

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        self.update(self.cell(obs), action, reward, self.cell(next_obs), terminated)

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {'q': self.q}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.q = arrays['q'].copy()


class DynaQ(QLearning):
    """Dyna-Q (Sutton & Barto, Section 8.2): Q-learning plus uniform planning from the model."""

    algorithm = 'dyna_q'

    def __init__(self, config: DynaQConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        shape = (self.grid.n_cells, n_actions)
        self.model_seen = np.zeros(shape, dtype=bool)
        self.model_reward = np.zeros(shape)
        self.model_next = np.zeros(shape, dtype=np.int64)
        self.model_terminated = np.zeros(shape, dtype=bool)

    def remember(self, cell: int, action: int, reward: float, next_cell: int,
                 terminated: bool) -> None:
        """Model(s, a) <- (r, s', terminated), the last observation (deterministic model)."""
        self.model_seen[cell, action] = True
        self.model_reward[cell, action] = reward
        self.model_next[cell, action] = next_cell
        self.model_terminated[cell, action] = terminated

    def model_update(self, cell: int, action: int) -> None:
        """The TD step of Q(s, a) with the model's transition."""
        self.update(cell, action, self.model_reward[cell, action],
                    int(self.model_next[cell, action]), bool(self.model_terminated[cell, action]))

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        cell, next_cell = self.cell(obs), self.cell(next_obs)
        self.update(cell, action, reward, next_cell, terminated)
        self.remember(cell, action, reward, next_cell, terminated)
        seen = np.flatnonzero(self.model_seen)
        for flat in self.rng.choice(seen, size=self.config.planning_steps):
            self.model_update(*divmod(int(flat), self.n_actions))

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {'q': self.q, 'model_seen': self.model_seen, 'model_reward': self.model_reward,
                'model_next': self.model_next, 'model_terminated': self.model_terminated}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        for name, value in arrays.items():
            setattr(self, name, value.copy())


class DynaQPS(DynaQ):
    """Prioritized sweeping (Sutton & Barto, Section 8.4) with the Dyna-Q model.

    The queue is an array of priorities over state-action pairs (0 = not queued): a pop takes
    the largest, and queueing a pair already queued keeps the larger priority, as the book's
    "insert S, A into PQueue with priority P" does.
    """

    algorithm = 'dyna_q_ps'

    def __init__(self, config: DynaQPSConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.priority = np.zeros((self.grid.n_cells, n_actions))
        self._predecessors: dict[int, set[int]] | None = None

    def predecessors(self, cell: int) -> list[int]:
        """Flat pairs whose model leads to cell and does not terminate, ascending.

        The same pairs as a scan of the model would find, kept as an index rebuilt from the
        model arrays when needed (after a load) and updated by remember().
        """
        if self._predecessors is None:
            self._predecessors = {}
            for flat in np.flatnonzero(self.model_seen & ~self.model_terminated):
                self._predecessors.setdefault(int(self.model_next.flat[flat]), set()).add(
                    int(flat))
        return sorted(self._predecessors.get(cell, ()))

    def remember(self, cell: int, action: int, reward: float, next_cell: int,
                 terminated: bool) -> None:
        index = self._predecessors
        if index is not None:
            flat = cell * self.n_actions + action
            if self.model_seen[cell, action] and not self.model_terminated[cell, action]:
                index[int(self.model_next[cell, action])].discard(flat)
            if not terminated:
                index.setdefault(next_cell, set()).add(flat)
        super().remember(cell, action, reward, next_cell, terminated)

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        super().set_state_arrays(arrays)
        self._predecessors = None

    def push(self, cell: int, action: int, reward: float, next_cell: int,
             terminated: bool) -> None:
        """Queue (s, a) if |r + gamma max Q(s') - Q(s, a)| exceeds theta."""
        p = abs(self.target(reward, next_cell, terminated) - self.q[cell, action])
        if p > self.config.theta:
            self.priority[cell, action] = max(self.priority[cell, action], p)

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        cell, next_cell = self.cell(obs), self.cell(next_obs)
        self.remember(cell, action, reward, next_cell, terminated)
        self.push(cell, action, reward, next_cell, terminated)
        for _ in range(self.config.planning_steps):
            flat = int(self.priority.argmax())
            if self.priority.flat[flat] <= 0:
                break
            self.priority.flat[flat] = 0.0
            s, a = divmod(flat, self.n_actions)
            self.model_update(s, a)
            # Predecessors: pairs the model predicts lead to s (and do not end there).
            for pred in self.predecessors(s):
                ps, pa = divmod(pred, self.n_actions)
                self.push(ps, pa, self.model_reward[ps, pa], s, False)

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {**super().state_arrays(), 'priority': self.priority}


class DynaQPSDE(DynaQPS):
    """Dyna-Q+PS choosing actions by Q plus the exploration bonus of Eq. 2.

    m(s, a) counts decisions since a was first tried in s; for an action never tried in s it
    counts from the first visit of s, and n(s, a) = 0 is replaced by one (Eq. 2's text), so an
    untried action gets the largest bonus. The bonus steers act() only; greedy() is plain Q.
    """

    algorithm = 'dyna_q_ps_de'

    def __init__(self, config: DynaQPSDEConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.tries = np.zeros((self.grid.n_cells, n_actions), dtype=np.int64)
        self.first_tried = np.full((self.grid.n_cells, n_actions), -1, dtype=np.int64)
        self.first_visit = np.full(self.grid.n_cells, -1, dtype=np.int64)

    def bonus(self, cell: int) -> np.ndarray:
        """Eq. 2's bonus epsilon * sqrt(m / n) of every action in cell, at the current step."""
        start = self.first_visit[cell] if self.first_visit[cell] >= 0 else self.steps
        first = np.where(self.first_tried[cell] >= 0, self.first_tried[cell], start)
        m = self.steps - first
        n = np.maximum(self.tries[cell], 1)
        return self.config.bonus * np.sqrt(m / n)

    def exploration_scores(self, obs: np.ndarray) -> np.ndarray:
        cell = self.cell(obs)
        return self.q[cell] + self.bonus(cell)

    def act(self, obs) -> int:
        cell = self.cell(self.check_obs(obs))
        if self.first_visit[cell] < 0:
            self.first_visit[cell] = self.steps
        return super().act(obs)

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        cell = self.cell(obs)
        # observe() has counted this step already: the action was tried at step steps - 1.
        if self.first_tried[cell, action] < 0:
            self.first_tried[cell, action] = self.steps - 1
        if self.first_visit[cell] < 0:
            self.first_visit[cell] = self.steps - 1
        self.tries[cell, action] += 1
        super().learn(obs, action, reward, next_obs, terminated, truncated)

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {**super().state_arrays(), 'tries': self.tries, 'first_tried': self.first_tried,
                'first_visit': self.first_visit}
