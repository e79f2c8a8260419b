"""The paper's tabular baselines on Table IV's grid: Q-learning, Dyna-Q, Dyna-Q+PS, +PS+DE.

The grid (dock_task.grids) is Table IV's "sampled every 10 degrees / 0.2 m" read as bins with
edges on the multiples (0 an edge) by default, or as the nearest sample point (`grid=
'nearest'`). In a stochastic world seen through coarse cells, one pair (cell, action) leads to
many next cells; the model of the Dyna learners therefore keeps outcome counts (Sutton & Barto,
Section 8.5, "expected updates"; Moore & Atkeson's prioritized sweeping): for each pair the
visits n, the summed reward, the transitions that terminated, and a count per next cell. A
planning update replaces Q(s, a) by the model's expected target, the mean over every observed
outcome of r + gamma max Q(s'). The real transition is a Q-learning step of size
`learning_rate` in all four learners; Dyna-Q plans on pairs drawn uniformly, Dyna-Q+PS on the
pairs of largest expected change, Dyna-Q+PS+DE acts on Q plus the bonus of Eq. 2.
"""

from __future__ import annotations

import dataclasses
import heapq

import numpy as np

from dock_task.grids import BinGrid, Grid, GRID_READINGS

from dock_learning.agent import Agent
from dock_learning.errors import ConfigError

__all__ = [
    'DynaQ', 'DynaQConfig', 'DynaQPS', 'DynaQPSConfig', 'DynaQPSDE', 'DynaQPSDEConfig',
    'QLearning', 'QLearningConfig', 'make_cells',
]


@dataclasses.dataclass(frozen=True)
class QLearningConfig:
    """Hyperparameters of tabular Q-learning."""

    gamma: float = 0.9
    """Discount per decision (the paper's 0.9)."""
    epsilon: float = 0.4
    """Probability of a uniformly random action while learning (the paper's 0.4)."""
    learning_rate: float = 0.2
    """Step size of the real transition's temporal-difference update (all four learners)."""
    grid: str = 'bins'
    """Reading of Table IV's sampling: 'bins' (edges on the multiples) or 'nearest' point."""
    grid_cells: tuple[int, ...] = (16, 15)
    """Bins per state dimension ('nearest': one point more): (16, 15) is 10 deg x 0.2 m."""

    def __post_init__(self) -> None:
        if not 0 <= self.gamma <= 1:
            raise ConfigError(f'gamma must be in [0, 1], got {self.gamma}')
        if not 0 <= self.epsilon <= 1:
            raise ConfigError(f'epsilon must be in [0, 1], got {self.epsilon}')
        if not 0 < self.learning_rate <= 1:
            raise ConfigError(f'learning_rate must be in (0, 1], got {self.learning_rate}')
        if self.grid not in GRID_READINGS:
            raise ConfigError(f'grid must be one of {GRID_READINGS}, got {self.grid!r}')
        if min(self.grid_cells, default=0) < 1:
            raise ConfigError(f'grid_cells must be >= 1 each, got {self.grid_cells}')


@dataclasses.dataclass(frozen=True)
class DynaQConfig(QLearningConfig):
    """Hyperparameters of Dyna-Q."""

    planning_steps: int = 5
    """Expected updates from the model after every real step (Sutton & Barto's Dyna maze: 5)."""


@dataclasses.dataclass(frozen=True)
class DynaQPSConfig(DynaQConfig):
    """Hyperparameters of Dyna-Q with prioritized sweeping."""

    theta: float = 1e-3
    """Priority threshold: pairs whose expected change is at most this are not queued."""


@dataclasses.dataclass(frozen=True)
class DynaQPSDEConfig(DynaQPSConfig):
    """Hyperparameters of Dyna-Q+PS with the directed exploration of Eq. 2."""

    bonus: float = 1.0
    """epsilon of Eq. 2: the bonus is bonus * sqrt(m(s,a) / n(s,a))."""


def make_cells(reading: str, low: np.ndarray, high: np.ndarray,
               cells: tuple[int, ...]) -> BinGrid | Grid:
    """The grid of a reading with `cells` intervals per dimension over [low, high]."""
    if len(cells) != np.asarray(low).size:
        raise ConfigError(f'grid_cells {cells} must have one entry per state dimension')
    if reading == 'bins':
        return BinGrid(low, high, cells)
    return Grid(low, high, tuple(c + 1 for c in cells))


class QLearning(Agent):
    """Watkins' Q-learning on the grid."""

    algorithm = 'q_learning'

    def __init__(self, config: QLearningConfig, low: np.ndarray, high: np.ndarray,
                 n_actions: int, rng: np.random.Generator) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.grid = make_cells(config.grid, self.low, self.high, config.grid_cells)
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
        """One TD step of Q(s, a) toward the sample's target."""
        target = self.target(reward, next_cell, terminated)
        self.q[cell, action] += self.config.learning_rate * (target - self.q[cell, action])

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        self.update(self.cell(obs), action, reward, self.cell(next_obs), terminated)

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {'q': self.q}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.q = arrays['q'].copy()


class DynaQ(QLearning):
    """Dyna-Q (Sutton & Barto, Section 8.2) with a model of outcome counts.

    After the real step's TD update, `planning_steps` pairs drawn uniformly from those seen
    get the model's expected update.
    """

    algorithm = 'dyna_q'

    def __init__(self, config: DynaQConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.visits = np.zeros((self.grid.n_cells, n_actions), dtype=np.int64)
        self.reset_model_lists()

    def reset_model_lists(self) -> None:
        """Plain-Python mirrors for the planning loops (numpy's per-element cost dominates)."""
        pairs = self.grid.n_cells * self.n_actions
        self.n_list = self.visits.ravel().tolist()
        self.reward_sums = [0.0] * pairs
        # Next-cell counts of each flat pair, {next cell: count}.
        self.successors: list[dict[int, int]] = [{} for _ in range(pairs)]
        # (pair, next cell) in order of first observation: saved, it restores the dicts'
        # order, so sums over them, and a loaded agent, repeat the original bit for bit.
        self.edges: list[tuple[int, int]] = []
        self.seen: list[int] = []
        self.v = self.q.max(axis=1).tolist()

    def set_q(self, cell: int, action: int, value: float) -> float:
        """Q(s, a) <- value; return how much max_a Q(s, a) changed."""
        self.q[cell, action] = value
        old, new = self.v[cell], max(self.q[cell].tolist())
        self.v[cell] = new
        return new - old

    def update(self, cell: int, action: int, reward: float, next_cell: int,
               terminated: bool) -> float:
        """The TD step of QLearning.update; return the change of V(s)."""
        target = reward if terminated else reward + self.config.gamma * self.v[next_cell]
        q = float(self.q[cell, action])
        return self.set_q(cell, action, q + self.config.learning_rate * (target - q))

    def remember(self, cell: int, action: int, reward: float, next_cell: int,
                 terminated: bool) -> None:
        """Count the outcome: n(s, a), the summed reward and the next cell (none if terminal)."""
        flat = cell * self.n_actions + action
        if self.n_list[flat] == 0:
            self.seen.append(flat)
        self.n_list[flat] += 1
        self.visits[cell, action] += 1
        self.reward_sums[flat] += reward
        if not terminated:
            counts = self.successors[flat]
            if next_cell not in counts:
                counts[next_cell] = 0
                self.edges.append((flat, next_cell))
            counts[next_cell] += 1

    def expected_target(self, cell: int, action: int) -> float:
        """The model's mean of r + gamma max Q(s') over every outcome seen from (s, a)."""
        flat = cell * self.n_actions + action
        v = self.v
        future = 0.0
        for nxt, count in self.successors[flat].items():
            future += count * v[nxt]
        return (self.reward_sums[flat] + self.config.gamma * future) / self.n_list[flat]

    def model_update(self, cell: int, action: int) -> float:
        """The expected update Q(s, a) <- the model's expected target; the change of V(s)."""
        return self.set_q(cell, action, self.expected_target(cell, action))

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        cell, next_cell = self.cell(obs), self.cell(next_obs)
        self.remember(cell, action, reward, next_cell, terminated)
        self.plan(cell, action, self.update(cell, action, reward, next_cell, terminated))

    def plan(self, cell: int, action: int, delta: float) -> None:
        """planning_steps expected updates of pairs drawn uniformly from those seen.

        (cell, action) is the pair just learned from and delta the change of V(cell) it made.
        """
        seen = self.seen
        for i in self.rng.integers(len(seen), size=self.config.planning_steps).tolist():
            self.model_update(*divmod(seen[i], self.n_actions))

    def state_arrays(self) -> dict[str, np.ndarray]:
        edges = np.array([(f, n, self.successors[f][n]) for f, n in self.edges],
                         dtype=np.int64).reshape(-1, 3)
        return {'q': self.q, 'visits': self.visits, 'reward_sum': np.array(self.reward_sums),
                'successor_counts': edges, 'seen': np.array(self.seen, dtype=np.int64)}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.q = arrays['q'].copy()
        self.visits = arrays['visits'].copy()
        self.reset_model_lists()
        self.reward_sums = arrays['reward_sum'].tolist()
        for flat, nxt, count in arrays['successor_counts'].tolist():
            self.successors[flat][nxt] = count
            self.edges.append((flat, nxt))
        self.seen = arrays['seen'].tolist()


class DynaQPS(DynaQ):
    """Prioritized sweeping (Moore & Atkeson 1993; Sutton & Barto, Section 8.4), count model.

    The real step is the same TD update as Dyna-Q's; then the pair is queued by how much its
    expected update would change it, and the `planning_steps` pairs of largest priority get
    their expected update. When an update changes V(s) = max_a Q(s, a) by delta, each
    predecessor (a pair with an observed non-terminal transition into s) is queued with
    priority gamma p(s | pair) |delta|, how much that change moves its expected target. The
    queue holds one priority per pair (0 = not queued); queueing a queued pair keeps the
    larger priority, and a pop takes the largest (the lowest pair among equals). It is a heap
    of (-priority, pair) whose entries outdated by a raise are skipped when popped.
    """

    algorithm = 'dyna_q_ps'

    def __init__(self, config: DynaQPSConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.priorities = [0.0] * (self.grid.n_cells * n_actions)
        self.heap: list[tuple[float, int]] = []
        self.predecessor_sets: list[dict[int, None]] = [{} for _ in range(self.grid.n_cells)]

    def remember(self, cell: int, action: int, reward: float, next_cell: int,
                 terminated: bool) -> None:
        if not terminated:
            self.predecessor_sets[next_cell][cell * self.n_actions + action] = None
        super().remember(cell, action, reward, next_cell, terminated)

    def predecessors(self, cell: int) -> list[int]:
        """Flat pairs with an observed non-terminal transition into cell, ascending."""
        return sorted(self.predecessor_sets[cell])

    @property
    def priority(self) -> np.ndarray:
        """The queue's priority of every pair, (cells, actions); 0 = not queued."""
        return np.array(self.priorities).reshape(self.grid.n_cells, self.n_actions)

    def queue(self, flat: int, p: float) -> None:
        """Queue flat pair with priority p if p exceeds theta and its current priority."""
        if p > self.config.theta and p > self.priorities[flat]:
            self.priorities[flat] = p
            heapq.heappush(self.heap, (-p, flat))

    def pop(self) -> int | None:
        """Take the pair of largest priority off the queue; None if it is empty."""
        heap, priorities = self.heap, self.priorities
        while heap:
            p, flat = heapq.heappop(heap)
            if priorities[flat] == -p:
                priorities[flat] = 0.0
                return flat
        return None

    def push_predecessors(self, cell: int, delta: float) -> None:
        """Queue the pairs leading into cell after V(cell) changed by delta."""
        if delta == 0.0:
            return
        scale = self.config.gamma * abs(delta)
        for pred in self.predecessor_sets[cell]:
            self.queue(pred, scale * self.successors[pred][cell] / self.n_list[pred])

    def plan(self, cell: int, action: int, delta: float) -> None:
        self.push_predecessors(cell, delta)
        self.queue(cell * self.n_actions + action,
                   abs(self.expected_target(cell, action) - float(self.q[cell, action])))
        for _ in range(self.config.planning_steps):
            flat = self.pop()
            if flat is None:
                break
            s, a = divmod(flat, self.n_actions)
            self.push_predecessors(s, self.model_update(s, a))

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {**super().state_arrays(), 'priority': self.priority}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        super().set_state_arrays(arrays)
        self.priorities = arrays['priority'].ravel().tolist()
        self.heap = [(-p, f) for f, p in enumerate(self.priorities) if p > 0]
        heapq.heapify(self.heap)
        self.predecessor_sets = [{} for _ in range(self.grid.n_cells)]
        for flat, nxt in self.edges:
            self.predecessor_sets[nxt][flat] = None


class DynaQPSDE(DynaQPS):
    """Dyna-Q+PS choosing actions by Q plus the exploration bonus of Eq. 2.

    m(s, a) counts decisions since a was first tried in s; for an action never tried in s it
    counts from the first visit of s, and n(s, a) = 0 is replaced by one (Eq. 2's text), so an
    untried action gets the largest bonus. The bonus steers act() only; greedy() is plain Q.
    """

    algorithm = 'dyna_q_ps_de'

    def __init__(self, config: DynaQPSDEConfig, low, high, n_actions, rng) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.first_tried = np.full((self.grid.n_cells, n_actions), -1, dtype=np.int64)
        self.first_visit = np.full(self.grid.n_cells, -1, dtype=np.int64)

    def bonus(self, cell: int) -> np.ndarray:
        """Eq. 2's bonus epsilon * sqrt(m / n) of every action in cell, at the current step."""
        start = self.first_visit[cell] if self.first_visit[cell] >= 0 else self.steps
        first = np.where(self.first_tried[cell] >= 0, self.first_tried[cell], start)
        m = self.steps - first
        n = np.maximum(self.visits[cell], 1)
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
        super().learn(obs, action, reward, next_obs, terminated, truncated)

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {**super().state_arrays(), 'first_tried': self.first_tried,
                'first_visit': self.first_visit}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        super().set_state_arrays(arrays)
        self.first_tried = arrays['first_tried'].copy()
        self.first_visit = arrays['first_visit'].copy()
