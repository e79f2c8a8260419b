"""The physical limit of the docking task: the best success rate any policy can reach.

Dynamic programming on a fine (alpha, distance) grid of the known model finds, for every state,
the largest probability of docking. The transitions are the simulator's own (BatchDockEnv, with
its actuation noise sampled `noise_samples` times per state and action), the value between grid
points is interpolated bilinearly, and the greedy policy of the result is an oracle controller.
Its success rate, measured in the simulator from the start distribution, is the ceiling that
learners are measured against: a learner cannot do better than the best policy there is.

A tabular learner can do no better than the best policy constant on its grid's cells:
`grid_ceiling` estimates it for a reading of Table IV's grid (dock_task.grids) by projecting the
optimal policy onto the cells (majority vote of its actions at the fine grid's points in each
cell), then improving the table cell by cell, keeping a flipped action where the simulator,
on the same seed, docks more often.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from dock_task.grids import make_grid

from dock_sim.world import BatchDockEnv, LEFT, Outcome, RIGHT, WorldConfig

__all__ = ['Ceiling', 'GridCeiling', 'GridPolicy', 'ceiling', 'evaluate_policy', 'grid_ceiling',
           'optimal_policy', 'random_policy', 'toward_square']


@dataclasses.dataclass(frozen=True)
class GridPolicy:
    """Greedy policy of action values tabulated on an (alpha, distance) grid."""

    alpha: np.ndarray
    """Grid of alpha, radians, ascending."""
    distance: np.ndarray
    """Grid of distance, metres, ascending."""
    q: np.ndarray
    """Value of each action at each grid point, shape (2, len(alpha), len(distance))."""

    def values(self, obs: np.ndarray) -> np.ndarray:
        """Interpolated action values at observations of shape (n, 2); returns (n, 2)."""
        return _interpolate(self.q, self.alpha, self.distance, obs[:, 0], obs[:, 1]).T

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions for observations of shape (n, 2)."""
        return self.values(np.atleast_2d(obs)).argmax(axis=1)


@dataclasses.dataclass(frozen=True)
class Ceiling:
    """The best success rate of the task, and how it was measured."""

    success: float
    """Success rate of the optimal policy in the simulator, from the start distribution."""
    ci95: float
    """Half-width of its 95% interval (normal approximation)."""
    model_success: float
    """The same rate as the dynamic programme predicts it (mean value over the starts)."""
    trials: int
    """Simulated trials behind `success`."""
    policy: GridPolicy
    """The optimal policy itself: an oracle controller."""


def _interpolate(table: np.ndarray, xs: np.ndarray, ys: np.ndarray, x: np.ndarray,
                 y: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of table[..., i, j] at points (x, y), clamped to the grid."""
    fx = np.clip((x - xs[0]) / (xs[1] - xs[0]), 0, xs.size - 1 - 1e-9)
    fy = np.clip((y - ys[0]) / (ys[1] - ys[0]), 0, ys.size - 1 - 1e-9)
    i, j = fx.astype(np.intp), fy.astype(np.intp)
    u, v = fx - i, fy - j
    return (table[..., i, j] * (1 - u) * (1 - v) + table[..., i + 1, j] * u * (1 - v)
            + table[..., i, j + 1] * (1 - u) * v + table[..., i + 1, j + 1] * u * v)


def optimal_policy(config: WorldConfig | None = None, alpha_step_deg: float = 1.0,
                   distance_step_m: float = 0.02, noise_samples: int = 8,
                   seed: int = 0) -> GridPolicy:
    """Solve for the policy that maximises the probability of docking."""
    c = config or WorldConfig()
    alpha = np.radians(np.arange(-c.alpha_limit_deg, c.alpha_limit_deg + 1e-9, alpha_step_deg))
    distance = np.arange(c.goal_distance_m, c.distance_limit_m + distance_step_m / 2,
                         distance_step_m)
    grid_a, grid_d = (g.ravel() for g in np.meshgrid(alpha, distance, indexing='ij'))
    samples = noise_samples if (c.speed_noise or c.turn_noise) else 1
    n = grid_a.size * samples
    env = BatchDockEnv(n, dataclasses.replace(c, alpha_noise_deg=0.0, alpha_bias_deg=0.0,
                                              distance_noise=0.0, distance_bias_m=0.0,
                                              dropout=0.0, max_steps=2),
                       np.random.default_rng(seed))
    a0, d0 = np.tile(grid_a, samples), np.tile(grid_d, samples)
    # The square sits at the origin; a robot at (d, 0) facing pi - alpha sees it at alpha.
    poses = np.stack([d0, np.zeros(n), math.pi - a0])
    docked, alive, next_state = [], [], []
    for action in (LEFT, RIGHT):
        env.reset(options={'poses': poses})
        _, _, _, _, info = env.step(np.full(n, action))
        outcome = info['outcome']
        docked.append((outcome == Outcome.DOCKED).reshape(samples, -1))
        alive.append((outcome == Outcome.RUNNING).reshape(samples, -1))
        next_state.append(info['state'].reshape(samples, -1, 2))
    shape = (alpha.size, distance.size)
    value = np.zeros(shape)
    q = np.zeros((2,) + shape)
    for _ in range(c.max_steps):
        for action in (LEFT, RIGHT):
            nxt = next_state[action]
            future = _interpolate(value, alpha, distance, nxt[..., 0], nxt[..., 1])
            q[action] = np.where(docked[action], 1.0,
                                 np.where(alive[action], future, 0.0)).mean(0).reshape(shape)
        new_value = q.max(axis=0)
        if np.abs(new_value - value).max() < 1e-6:
            value = new_value
            break
        value = new_value
    return GridPolicy(alpha, distance, q)


def evaluate_policy(policy, config: WorldConfig | None = None, trials: int = 10_000,
                    seed: int = 1) -> np.ndarray:
    """Run `trials` trials of policy(obs (n, 2)) -> actions (n,); return the outcome of each."""
    env = BatchDockEnv(trials, config or WorldConfig(), np.random.default_rng(seed))
    obs, _ = env.reset()
    while not env.done.all():
        obs, *_ = env.step(np.asarray(policy(obs), dtype=np.int64))
    return env.outcome.copy()


def toward_square(obs: np.ndarray) -> np.ndarray:
    """The simplest controller: turn toward the square (left when alpha > 0)."""
    return np.where(np.atleast_2d(obs)[:, 0] > 0, LEFT, RIGHT)


def ceiling(config: WorldConfig | None = None, trials: int = 10_000, seed: int = 1,
            **grid) -> Ceiling:
    """Solve the optimal policy and measure its success rate from the start distribution."""
    c = config or WorldConfig()
    policy = optimal_policy(c, **grid)
    outcomes = evaluate_policy(policy, c, trials, seed)
    success = float(np.mean(outcomes == Outcome.DOCKED))
    starts = BatchDockEnv(trials, c, np.random.default_rng(seed)).reset()[1]['state']
    model = float(policy.values(starts).max(axis=1).mean())
    return Ceiling(success, 1.96 * math.sqrt(success * (1 - success) / trials), model, trials,
                   policy)


def random_policy(seed: int = 0):
    """A policy of uniformly random actions (what a learner does before it knows anything)."""
    rng = np.random.default_rng(seed)
    return lambda obs: rng.integers(0, 2, size=len(np.atleast_2d(obs)))


@dataclasses.dataclass(frozen=True)
class GridCeiling:
    """The best policy constant on the cells of a grid reading, as found and measured."""

    reading: str
    """The grid reading (dock_task.grids.GRID_READINGS)."""
    success: float
    """Success rate of the improved cell policy, on trials of a seed not used to improve it."""
    ci95: float
    """Half-width of its 95% interval (normal approximation)."""
    projected_success: float
    """Success rate of the optimal policy projected onto the cells, before improvement."""
    trials: int
    """Simulated trials behind `success`."""
    table: np.ndarray
    """The action of every cell, in the order of the grid's index()."""
    flips: int
    """Cells whose projected action the improvement changed."""


def _cell_policy(grid, table: np.ndarray):
    return lambda obs: table[grid.index(obs)]


def _success_and_visits(grid, table: np.ndarray, config: WorldConfig, trials: int,
                        seed: int) -> tuple[float, np.ndarray]:
    """Success rate of the cell policy and how many decisions each cell saw."""
    env = BatchDockEnv(trials, config, np.random.default_rng(seed))
    obs, _ = env.reset()
    visits = np.zeros(grid.n_cells, dtype=np.int64)
    while not env.done.all():
        cells = grid.index(obs)
        visits += np.bincount(cells[~env.done], minlength=grid.n_cells)
        obs, *_ = env.step(table[cells].astype(np.int64))
    return float(np.mean(env.outcome == Outcome.DOCKED)), visits


def grid_ceiling(config: WorldConfig | None = None, reading: str = 'bins',
                 policy: GridPolicy | None = None, trials: int = 4000, rounds: int = 2,
                 final_trials: int = 10_000, seed: int = 1, alpha_step_deg: float = 10.0,
                 distance_step_m: float = 0.2) -> GridCeiling:
    """The best policy constant on the cells of Table IV's grid read as `reading`.

    The optimal policy (given, or solved) is projected onto the cells by majority vote over
    its fine grid's points; then, for `rounds` passes over the cells the policy visits (most
    visited first), a cell's action is flipped and kept if `trials` trials on seed `seed`
    dock more often. The result is measured on `final_trials` trials of another seed. The
    steps default to Table IV's spacing; finer ones tell how much a finer grid would allow.
    """
    c = config or WorldConfig()
    grid = make_grid(reading, c.observation_low, c.observation_high, alpha_step_deg,
                     distance_step_m)
    policy = policy or optimal_policy(c)
    points = np.stack([g.ravel() for g in np.meshgrid(policy.alpha, policy.distance,
                                                       indexing='ij')], axis=1)
    votes = np.bincount(grid.index(points) * 2 + policy(points), minlength=2 * grid.n_cells)
    table = votes.reshape(-1, 2).argmax(axis=1)
    projected = table.copy()
    best, visits = _success_and_visits(grid, table, c, trials, seed)
    for _ in range(rounds):
        changed = False
        for cell in np.argsort(-visits, kind='stable'):
            if visits[cell] == 0:
                break
            table[cell] ^= 1
            rate, new_visits = _success_and_visits(grid, table, c, trials, seed)
            if rate > best:
                best, visits, changed = rate, new_visits, True
            else:
                table[cell] ^= 1
        if not changed:
            break
    final = evaluate_policy(_cell_policy(grid, table), c, final_trials, seed + 1)
    success = float(np.mean(final == Outcome.DOCKED))
    start = evaluate_policy(_cell_policy(grid, projected), c, final_trials, seed + 1)
    return GridCeiling(reading, success,
                       1.96 * math.sqrt(success * (1 - success) / final_trials),
                       float(np.mean(start == Outcome.DOCKED)), final_trials, table,
                       int((table != projected).sum()))
