"""LSPI+ with a learned local model: the model-based part of LSPI+ made to generalise.

The literal LSPI+ (lspi_agents.LspiPlus) keeps its empirical model n, C, u on the paper's
grid, whose 10 deg cells are wider than the goal's +-5 deg, and its model-free basis cannot
tell docking from crashing either (docs/algorithms.md). This variant keeps the idea of Section
IV.B, "make the most of the available training data" by solving the Bellman equations of a
model built from all experience, but builds the model so that it generalises:

- Dynamics: a relocatable local model (the effect of an action varies smoothly over the state
  space): the next state of any state x under action a is x plus the displacement of an affine
  fit (or the mean) to the `neighbours` real transitions with action a that started closest.
- Noise: each node's successors are the fitted step plus the fit's residuals at the nearest
  neighbours, so the actuation noise is planned for.
- Outcomes: with the task's reward function (`reward_model`, next states -> reward and
  termination, which dock_sim declares from Table IV; only `lspi_plus_known_task` is given
  it), the predicted step is judged by it, where it first ends the trial. Without it (the
  paper's information: `lspi_plus`), a predicted landing gets the termination of the real
  transition that landed closest, found on the way as a real trial would end, and, where that
  ended a trial, a reward blended between the nearest real ending and the nearest ending of
  another reward (LandingMap).
- Exploration before the goal is found (learned outcomes, `lsq_explorer`): while every
  ending seen has had the same reward, the model holds only failures and its plan can only
  put the end off; every other learning trial of the first 20 then follows model-free LSPI
  fitted to the same samples (Table III's LSQ step), whose basis carries a failure to every
  state with the square on the same side.
- Solution: the model's Bellman equations on a fine grid with multilinear interpolation
  between grid points, an averager (Gordon 1995), so value iteration converges; warm-started
  from the previous solution, it needs few sweeps after each trial.

Everything is in the state box scaled to [0, 1]^d, so no unit or task constant is built in.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
from typing import Callable

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from dock_learning.agent import Agent
from dock_learning.errors import ConfigError
from dock_learning.lspi_agents import Lspi, LspiConfig, SampleStore

__all__ = ['LandingMap', 'ModelLspiPlus', 'ModelLspiPlusConfig', 'RewardModel', 'cell_weights',
           'interpolation_weights', 'kd_tree', 'local_linear_steps', 'multilinear',
           'solve_small']

RewardModel = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""The task's reward function: next states (n, d) -> (reward (n,), terminated (n,))."""


@dataclasses.dataclass(frozen=True)
class ModelLspiPlusConfig:
    """Hyperparameters of LSPI+ with the learned local model."""

    gamma: float = 0.9
    """Discount per decision (the paper's 0.9)."""
    epsilon: float = 0.1
    """Probability of a uniformly random action while learning."""
    neighbours: int = 12
    """Real transitions (nearest to a node) its displacement is fitted to."""
    grid_points: tuple[int, ...] = (81, 76)
    """Points of the planning grid per state dimension (2 deg x 0.04 m on the dock's box)."""
    tol: float = 1e-3
    """Value iteration stops when no value moves by more than this."""
    max_sweeps: int = 500
    """Cap on value-iteration sweeps per planning."""
    dense_trials: int = 10
    """Plan after every one of the first this many trials ..."""
    plan_interval: int = 5
    """... and after every plan_interval-th trial from then on, when the model changes little,"""
    late_trials: int | None = 50
    """... until this many trials (None: for ever); after that ..."""
    late_interval: int = 25
    """... after every late_interval-th trial, when a few more trials barely move it."""
    bootstrap: bool | None = None
    """Act on the model of a bootstrap resample of the transitions (Thompson-style exploration);
    None: only when learning the outcomes (no reward function), where it is needed."""
    dynamics: str = 'local_linear'
    """Displacement model: local_linear (affine fit to the neighbours) or mean (their mean)."""
    known_rewards: bool = True
    """Use the task's reward function when the env declares one (else learned outcomes)."""
    event_substeps: int = 20
    """Points along a predicted step at which the end of the trial is looked for."""
    noise_samples: int = 12
    """Successors per node and action: the fitted step plus its nearest residuals (0: none)."""
    linear_ridge: float = 0.1
    """Ridge of the local affine fit, relative to the neighbours' spread (shrinks to the mean)."""
    outcome_raster: tuple[int, ...] = (161, 151)
    """With learned outcomes: points per dimension of the raster on which the nearest real
    landing is looked up (1 deg x 0.02 m on the dock's box)."""
    lsq_explorer: bool = False
    """With learned outcomes, while every ending seen has had one reward (on the dock: no
    docking yet), the 1st, 3rd, 5th ... learning trial act on the greedy policy of model-free
    LSPI over the same samples instead of on the model (see the module); greedy() stays the
    model's ..."""
    lsq_trials: int = 20
    """... within the first this many learning trials at most: a seed not docked by then may
    be one whose LSPI policy has settled on putting the end off, as one of seeds 40-139 was,
    and the bootstrap model alone then found the goal (docs/algorithms.md)."""
    lsq_basis: str = 'bin_levels'
    """That LSPI's state basis (features.BASES): the `lspi` learner's."""
    lsq_ridge: float = 1.0
    """That LSPI's ridge: the `lspi` learner's."""
    blend_endings: bool = True
    """With learned outcomes: a terminal landing's reward blended between the nearest real
    ending and the nearest ending of another reward, by distance (LandingMap); False: the
    nearest real ending's reward alone."""

    def __post_init__(self) -> None:
        if not 0 <= self.gamma < 1:
            raise ConfigError(f'gamma must be in [0, 1), got {self.gamma}')
        if not 0 <= self.epsilon <= 1:
            raise ConfigError(f'epsilon must be in [0, 1], got {self.epsilon}')
        if min(self.neighbours, self.plan_interval, self.late_interval, self.max_sweeps) < 1:
            raise ConfigError('neighbours, plan_interval, late_interval and max_sweeps must be '
                              '>= 1')
        if self.dynamics not in ('local_linear', 'mean'):
            raise ConfigError(f'dynamics must be local_linear or mean, got {self.dynamics!r}')
        if self.event_substeps < 1 or self.linear_ridge < 0:
            raise ConfigError('event_substeps must be >= 1 and linear_ridge >= 0')
        if min(self.grid_points) < 2 or min(self.outcome_raster) < 2:
            raise ConfigError(f'grid_points and outcome_raster must be >= 2 each, got '
                              f'{self.grid_points} and {self.outcome_raster}')


def interpolation_weights(shape: tuple[int, ...], u: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Flat grid indices and weights, both (n, 2^d), of points u (n, d) clipped to [0, 1]^d.

    The grid is regular over [0, 1]^d with `shape` points; the value at u is
    sum(values.ravel()[index] * weight, axis=1).
    """
    base, offsets, weights = cell_weights(shape, u)
    return base[:, None] + offsets, np.stack(weights, axis=1)


def cell_weights(shape: tuple[int, ...], u: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """interpolation_weights() by cell: the cell, its corners' offsets and their weights.

    Returns the flat index of each point's cell (its lowest corner), (n,), the corners'
    offsets from it (2^d,) and the 2^d corners' weights, each (n,).
    """
    d = u.shape[1]
    strides = [int(np.prod(shape[j + 1:])) for j in range(d)]  # C order, as ravel()
    # One dimension at a time on contiguous columns: numpy is slow on a short trailing axis.
    base, low, high = 0, [], []
    for j, column in enumerate(np.ascontiguousarray(u.T)):
        x = np.clip(column, 0.0, 1.0) * (shape[j] - 1)
        i = np.minimum(x.astype(np.int64), shape[j] - 2)
        f = x - i
        base = base + i * strides[j]
        low.append(1.0 - f)
        high.append(f)
    offsets, weights = [], []
    for corner in itertools.product((0, 1), repeat=d):
        offsets.append(sum(s for s, up in zip(strides, corner) if up))
        w = high[0] if corner[0] else low[0]
        for j in range(1, d):
            w = w * (high[j] if corner[j] else low[j])
        weights.append(w)
    return base, np.array(offsets), weights


def multilinear(table: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Interpolate table (a regular grid over [0, 1]^d) at points u (n, d), clipped to the box."""
    index, weight = interpolation_weights(table.shape, u)
    return np.sum(table.ravel()[index] * weight, axis=1)


def kd_tree(points: np.ndarray) -> cKDTree:
    """A k-d tree of points for exact nearest-neighbour queries.

    Split at the sliding midpoint rather than the median: the same neighbours, found about a
    fifth faster on the planner's queries (a grid of nodes or a raster).
    """
    return cKDTree(points, balanced_tree=False)


def local_linear_steps(u: np.ndarray, step: np.ndarray, nodes: np.ndarray, k: int,
                       ridge: float) -> tuple[np.ndarray, np.ndarray]:
    """Displacement at each node from an affine fit to its k nearest transitions (u, step).

    The fit is ridge-regularised toward the neighbours' mean step (ridge relative to their
    spread), and evaluated at the node clipped to the neighbours' bounding box: linear
    interpolation inside the data, the nearest edge's value beyond it, never a long
    extrapolation. Returns the fitted steps (m, d) and the fit's residuals at the neighbours
    (m, k, d), nearest first, inflated by sqrt(k / (k - d - 1)) for the parameters fitted.
    """
    k, d, m = min(k, len(u)), u.shape[1], len(nodes)
    _, j = kd_tree(u).query(nodes, k=k)
    # Laid out (d, k, m), the nodes last: numpy reduces over the neighbours far faster than
    # over a short trailing axis, and the d x d normal equations are a few such sums.
    xy = np.take(np.concatenate([u.T, step.T]), j.reshape(m, k).T, axis=1)
    x, y = xy[:d], xy[d:]
    mean = y.mean(axis=1)
    yc = y - mean[:, None]
    if k <= d + 1:
        return mean.T, yc.transpose(2, 1, 0)
    centre = x.mean(axis=1)
    xc = x - centre[:, None]
    a, b = np.empty((m, d, d)), np.empty((m, d, d))
    for p in range(d):
        for q in range(d):
            if q >= p:
                a[:, p, q] = a[:, q, p] = (xc[p] * xc[q]).sum(axis=0)
            b[:, p, q] = (xc[p] * yc[q]).sum(axis=0)
    scale = np.trace(a, axis1=1, axis2=2) / d
    a += (ridge * scale + 1e-12)[:, None, None] * np.eye(d)
    slope = solve_small(a, b)
    offset = np.clip(nodes.T, x.min(axis=1), x.max(axis=1)) - centre
    fitted, residual = mean.copy(), yc.copy()
    for p in range(d):
        for q in range(d):
            fitted[q] += offset[p] * slope[:, p, q]
            residual[q] -= xc[p] * slope[:, p, q]
    residual *= np.sqrt(k / (k - d - 1))
    return fitted.T, residual.transpose(2, 1, 0)


def solve_small(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.solve(a, b) for a stack of small systems a (m, d, d), b (m, d, e).

    For d = 2 by Cramer's rule, several times faster than LAPACK on tiny matrices.
    """
    if a.shape[1] != 2:
        return np.linalg.solve(a, b)
    a00, a01, a10, a11 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
    det = a00 * a11 - a01 * a10
    b0, b1 = b[:, 0], b[:, 1]
    out = np.empty(b.shape)
    out[:, 0] = (a11[:, None] * b0 - a01[:, None] * b1) / det[:, None]
    out[:, 1] = (a00[:, None] * b1 - a10[:, None] * b0) / det[:, None]
    return out


class LandingMap:
    """The outcome (reward, termination) of a point, learned from the real landings near it.

    A point ends the trial where the real landing nearest to it did. Its reward is that
    landing's, except (blend) where two kinds of ending meet: a real ending tells where its
    reward holds, and the border to an ending of another reward lies somewhere between the
    two. Taken equally likely anywhere on the way from the nearest ending (reward r1, at
    distance d1) to the nearest ending of another reward (r2, at d2), the point lies on r1's
    side with probability d2 / (d1 + d2), so its expected reward is (d2 r1 + d1 r2) / (d1 +
    d2). The nearest ending alone (blend False) draws the border half-way, and a plan that
    cannot tell how near the border is aims anywhere inside it, at its edge as often as not;
    blended, the reward falls toward the border, and the plan aims where the endings were
    docked.

    The outcome is found once for every point of a regular raster over the unit box (k-d tree
    queries); a point is then judged by its nearest raster point, an array lookup, so the
    planner can judge hundreds of thousands of predicted landings cheaply.
    """

    def __init__(self, landings: np.ndarray, rewards: np.ndarray, absorbing: np.ndarray,
                 shape: tuple[int, ...], blend: bool = False) -> None:
        axes = [np.linspace(0.0, 1.0, p) for p in shape]
        self.raster = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing='ij')], axis=1)
        # Real endings lie just outside the box when the robot left it: clip them onto it.
        self.landings = np.clip(landings, 0.0, 1.0)
        self.rewards, self.absorbing = rewards, absorbing
        self.blend = blend
        self.kept = np.ones(len(landings), dtype=bool)
        """The landings the map is made of (a resample leaves some out)."""
        _, nearest = kd_tree(self.landings).query(self.raster)
        self.shape = np.array(shape)
        self.strides = [float(np.prod(shape[j + 1:])) for j in range(len(shape))]
        self.look_up(nearest)

    def look_up(self, nearest: np.ndarray) -> None:
        """Judge each raster point by the landing nearest[point] (blended: see the class)."""
        self.nearest = nearest
        self.reward, self.end = self.rewards[nearest], self.absorbing[nearest]
        if self.blend:
            self.reward = self.blended_rewards()

    def blended_rewards(self) -> np.ndarray:
        """The raster's rewards, each terminal point's blended with another reward's ending."""
        reward = self.reward.copy()
        points = np.flatnonzero(self.end)
        endings = np.flatnonzero(self.kept & self.absorbing)
        # A point judged terminal has a terminal nearest landing: the nearest ending.
        own = self.nearest[points]
        for value in np.unique(self.rewards[endings]):
            others = endings[self.rewards[endings] != value]
            group = np.flatnonzero(self.rewards[own] == value)
            if not others.size or not group.size:
                continue
            at = self.raster[points[group]]
            d2, j = kd_tree(self.landings[others]).query(at)
            d1 = np.linalg.norm(at - self.landings[own[group]], axis=1)
            total = d1 + d2
            # Coincident endings of two rewards: half each.
            share = np.where(total > 0, d2 / np.where(total > 0, total, 1.0), 0.5)
            reward[points[group]] = share * value + (1.0 - share) * self.rewards[others][j]
        return reward

    def resample(self, rows: np.ndarray) -> LandingMap:
        """The map of the landings rows selects (with repetition), from this one.

        It equals LandingMap(landings[rows], rewards[rows], absorbing[rows], shape): a raster
        point whose nearest landing is selected keeps it, only the others are looked up again,
        among the selected landings (a resample leaves out about a third of them).
        """
        chosen = np.zeros(len(self.landings), dtype=bool)
        chosen[rows] = True
        kept = np.flatnonzero(chosen)
        nearest = self.nearest.copy()
        lost = np.flatnonzero(~chosen[nearest])
        if lost.size:
            _, j = kd_tree(self.landings[kept]).query(self.raster[lost])
            nearest[lost] = kept[j]
        out = copy.copy(self)
        out.kept = chosen
        out.look_up(nearest)
        return out

    def __call__(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(reward, terminated) of the nearest real landing to each point (n, d), in the box."""
        # The flat index summed in floating point (exact: integers far below 2^53), a column
        # at a time: numpy is slow on a short trailing axis.
        flat = np.zeros(len(points))
        for j, (size, stride) in enumerate(zip(self.shape.tolist(), self.strides)):
            flat += np.rint(np.clip(points[:, j], 0.0, 1.0) * (size - 1)) * stride
        flat = flat.astype(np.int64)
        return self.reward[flat], self.end[flat]


class ModelLspiPlus(Agent):
    """Learn the local model from every transition; re-solve it after trials."""

    algorithm = 'lspi_plus'
    accepts_reward_model = True

    @classmethod
    def takes_reward_model(cls, config: ModelLspiPlusConfig) -> bool:
        """Only a configuration that plans with the known rewards is given the function."""
        return config.known_rewards

    def __init__(self, config: ModelLspiPlusConfig, low, high, n_actions, rng,
                 reward_model: RewardModel | None = None) -> None:
        super().__init__(config, low, high, n_actions, rng)
        self.reward_model = reward_model if config.known_rewards else None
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
        self.lsq = (Lspi(LspiConfig(gamma=config.gamma, epsilon=0.0, basis=config.lsq_basis,
                                    ridge=config.lsq_ridge, update_interval=1),
                         low, high, n_actions, rng)
                    if config.lsq_explorer and self.reward_model is None else None)
        self.ending_rewards: set[float] = set()
        """The rewards of the endings seen so far."""

    def explorer_on(self) -> bool:
        """Whether the LSPI explorer acts and learns (one ending reward yet, early trials)."""
        return (self.lsq is not None and len(self.ending_rewards) < 2
                and self.trials < self.config.lsq_trials)

    def scale(self, states: np.ndarray) -> np.ndarray:
        return (np.atleast_2d(states) - self.low) / (self.high - self.low)

    def interpolate(self, q: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Q tabulated on the nodes, (nodes, actions), at states (n, d): (n, actions)."""
        index, weight = interpolation_weights(self.config.grid_points, self.scale(states))
        return np.einsum('nk,nka->na', weight, q[index])

    def q_values(self, states: np.ndarray) -> np.ndarray:
        return self.interpolate(self.q, states)

    def act(self, obs) -> int:
        if self.explorer_on() and self.trials % 2 == 0:
            return self.lsq.act(obs)
        return super().act(obs)

    def learn(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        self.samples.add(s=obs, a=action, r=reward, s_next=next_obs, absorbing=terminated)
        if self.explorer_on():
            self.lsq.learn(obs, action, reward, next_obs, terminated, truncated)
        if terminated:
            self.ending_rewards.add(reward)

    def end_trial(self) -> None:
        super().end_trial()
        c = self.config
        late = c.late_trials is not None and self.trials > c.late_trials
        due = self.trials <= c.dense_trials or self.trials % (
            c.late_interval if late else c.plan_interval) == 0
        if self.samples.n and due:
            self.plan()
        if self.explorer_on():
            self.lsq.end_trial()

    def model(self, rows: np.ndarray | None = None, landings: LandingMap | None = None
              ) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
        """Per action: predicted next states (scaled), rewards and terminations of every node.

        Each node has a few equally likely successors, shapes (nodes, successors, d) and
        (nodes, successors). rows selects (with repetition) the transitions the model is built
        from; all by default. The successors are the fitted step plus the fit's residuals at
        the nearest `noise_samples` neighbours (the actuation noise as observed; 0: the fitted
        step alone). The outcome is where the reward function says the step first ends the
        trial or, without it, that of the real landing nearest to where the step first comes
        near a real ending (landing_outcomes); landings is landing_map(), when already made.
        """
        s = self.samples
        c = self.config
        select = np.arange(s.n) if rows is None else rows
        u, u_next = self.scale(s.view('s')[select]), self.scale(s.view('s_next')[select])
        a, absorbing = s.view('a')[select], s.view('absorbing')[select]
        known = self.reward_model is not None
        if not known:
            landings = self.landing_map() if landings is None else landings
            landings = landings if rows is None else landings.resample(rows)
        nexts, rewards, ends = [], [], []
        for action in range(self.n_actions):
            # Displacements of full steps: a transition cut short by the end of the trial
            # would understate the effect, so those serve only when nothing else is known.
            mask = (a == action) & ~absorbing
            if not mask.any():
                mask = a == action
            if mask.any():
                step, residual = self.steps_at(u[mask], u_next[mask] - u[mask])
            else:
                step = np.zeros_like(self.nodes)
                residual = np.zeros((len(self.nodes), 1, self.low.size))
            if c.noise_samples:
                step = step[:, None, :] + residual[:, :c.noise_samples]
            else:
                step = step[:, None, :]
            if known:
                predicted, reward, end = self.events(step)
            else:
                predicted, reward, end = self.landing_outcomes(step, landings)
            nexts.append(predicted)
            rewards.append(reward)
            ends.append(end)
        return nexts, rewards, ends

    def steps_at(self, u: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The displacement model at every node from transitions starting at u (scaled).

        Returns the predicted steps (nodes, d) and residuals (nodes, neighbours, d).
        """
        c = self.config
        if c.dynamics == 'local_linear':
            return local_linear_steps(u, step, self.nodes, c.neighbours, c.linear_ridge)
        k = min(c.neighbours, len(u))
        _, j = kd_tree(u).query(self.nodes, k=k)
        near = step[j.reshape(len(self.nodes), k)]
        mean = near.mean(axis=1)
        return mean, near - mean[:, None]

    def events(self, step: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Walk each node's predicted steps (nodes, successors, d) with the reward function.

        Returns the landings (scaled), rewards and whether the trial ended there, each per
        node and successor. A step whose end the reward function calls terminal is sampled at
        event_substeps points, as a real step is, and judged at the first terminal one: an
        arrival part-way through a step counts where it happens, not where the step would
        have ended. (A step that ends in a non-terminal state is taken not to have crossed a
        terminal region on the way, true of the dock's goal and bounds.)
        """
        n, k, d = step.shape
        points = (self.nodes[:, None, :] + step).reshape(-1, d)
        reward, terminated = self.judge(points)
        self.walk_to_first_end(points, reward, terminated, k, self.judge)
        return points.reshape(n, k, d), reward.reshape(n, k), terminated.reshape(n, k)

    def landing_outcomes(self, step: np.ndarray, landings: 'LandingMap'
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The learned outcomes of each node's predicted steps (nodes, successors, d).

        A landing gets the reward and termination of the real transition that landed nearest
        to it. A real trial ends where the robot first reaches a terminal state, so a step
        whose end is judged terminal is walked at event_substeps points and judged at the
        first one judged terminal, as events() does with the reward function.
        """
        n, k, d = step.shape
        points = (self.nodes[:, None, :] + step).reshape(-1, d)
        reward, end = landings(points)
        self.walk_to_first_end(points, reward, end, k, landings)
        return points.reshape(n, k, d), reward.reshape(n, k), end.reshape(n, k)

    def walk_to_first_end(self, points: np.ndarray, reward: np.ndarray, end: np.ndarray,
                          k: int, judge: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
                          ) -> None:
        """Move each terminal landing to where its step first ends the trial, in place.

        points (nodes * k, d) are the landings of k steps per node, reward and end their
        judgement. A step whose landing is terminal is sampled at t = 1/m, 2/m, ..., 1 of the
        way (m = event_substeps) and judged at its first terminal sample; should none be
        (rounding at t = 1), at its first. As most steps end early, the samples are judged in
        blocks of t (1, 2-3, 4-7, ...), each only for the steps still walking.
        """
        m = self.config.event_substeps
        hit = np.flatnonzero(end)
        if not hit.size or m <= 1:
            return
        d = points.shape[1]
        # Laid out (dimension, step) and (sample, step): long inner loops for numpy.
        start = np.ascontiguousarray(self.nodes[hit // k].T)
        delta = points[hit].T - start
        walking = np.arange(hit.size)
        low = 1
        while low <= m:
            t = np.arange(low, min(2 * low, m + 1)) / m
            sample = np.empty((t.size, walking.size, d))
            for j in range(d):
                sample[:, :, j] = start[j, walking] + t[:, None] * delta[j, walking]
            r, ended = judge(sample.reshape(-1, d))
            r, ended = r.reshape(t.size, walking.size), ended.reshape(t.size, walking.size)
            if low == 1:
                first, first_reward = sample[0], r[0]
            found = np.flatnonzero(ended.any(axis=0))
            at = ended[:, found].argmax(axis=0)
            done = hit[walking[found]]
            points[done], reward[done] = sample[at, found], r[at, found]
            walking = np.delete(walking, found)
            if not walking.size:
                return
            low *= 2
        points[hit[walking]], reward[hit[walking]] = first[walking], first_reward[walking]

    def judge(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The reward function at scaled points (n, d): (reward, terminated) as arrays."""
        real = self.low + points * (self.high - self.low)
        reward, terminated = self.reward_model(real)
        return (np.array(reward, dtype=float).reshape(len(points)),
                np.array(terminated, dtype=bool).reshape(len(points)))

    def landing_map(self) -> LandingMap:
        """The LandingMap of every transition's landing (scaled)."""
        s = self.samples
        return LandingMap(self.scale(s.view('s_next')), s.view('r'), s.view('absorbing'),
                          self.config.outcome_raster, self.config.blend_endings)

    def plan(self) -> None:
        """Solve the model of all transitions for greedy(); a resample's for act()."""
        landings = None if self.reward_model is not None else self.landing_map()
        self.v, self.q = self.solve(self.model(landings=landings), self.v)
        bootstrap = self.config.bootstrap
        if bootstrap is None:
            bootstrap = self.reward_model is None
        if bootstrap:
            rows = self.rng.integers(0, self.samples.n, self.samples.n)
            self.v_act, self.q_act = self.solve(self.model(rows, landings), self.v_act)
        else:
            self.v_act, self.q_act = self.v, self.q

    def exploration_scores(self, obs: np.ndarray) -> np.ndarray:
        return self.interpolate_one(self.q_act, obs)

    def interpolate_one(self, q: np.ndarray, state: np.ndarray) -> np.ndarray:
        """interpolate() at one state, in plain Python (numpy's per-call cost dominates)."""
        cells = []
        for x, low, high, points in zip(state.tolist(), self.low.tolist(), self.high.tolist(),
                                        self.config.grid_points):
            u = min(max((x - low) / (high - low), 0.0), 1.0) * (points - 1)
            i = min(int(u), points - 2)
            cells.append((i, u - i, points))
        out = np.zeros(q.shape[1])
        for corner in itertools.product((0, 1), repeat=len(cells)):
            index, weight = 0, 1.0
            for (i, f, points), up in zip(cells, corner):
                index = index * points + i + up
                weight *= f if up else 1.0 - f
            out += weight * q[index]
        return out

    def solve(self, model: tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]],
              v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value iteration on a model from values v (Gordon's averager): (V, Q)."""
        c = self.config
        nexts, rewards, ends = model
        n, d = self.nodes.shape
        # The landings stay put during the sweeps: their interpolation weights are computed
        # once, with the discount and the termination folded in, as one matrix whose rows are
        # (action, node), so that a sweep is one sparse product.
        data, indices, lengths, reward = [], [], [], []
        for a in range(self.n_actions):
            k = nexts[a].shape[1]
            base, offsets, weights = cell_weights(c.grid_points, nexts[a].reshape(-1, d))
            keep = (c.gamma / k) * ~ends[a].reshape(-1)
            # A node's successors in one cell share its corners: summed per cell (its
            # successors sorted by cell) they make a few entries per row, where summing all
            # duplicates of the sparse matrix would sort every row's entries.
            order = (np.argsort(base.reshape(n, k), axis=1, kind='stable')
                     + np.arange(0, n * k, k)[:, None]).ravel()
            cells = base[order]
            first = np.ones(n * k, dtype=bool)
            first[1:] = cells[1:] != cells[:-1]
            first[::k] = True
            starts = np.flatnonzero(first)
            keep = keep[order]
            data.append(np.stack([np.add.reduceat(w[order] * keep, starts) for w in weights],
                                 axis=1).ravel())
            indices.append((cells[starts][:, None] + offsets).ravel())
            lengths.append(np.bincount(starts // k, minlength=n) * len(offsets))
            reward.append(rewards[a].mean(axis=1))
        indptr = np.concatenate([[0], np.cumsum(np.concatenate(lengths))])
        backup = sparse.csr_matrix((np.concatenate(data), np.concatenate(indices), indptr),
                                   (self.n_actions * n, n))
        reward = np.concatenate(reward)
        self.sweeps = 0
        for _ in range(c.max_sweeps):
            self.sweeps += 1
            q = reward + backup @ v
            # The actions' rows are contiguous blocks: a maximum over them, not over a short
            # trailing axis.
            v_new = q.reshape(self.n_actions, n).max(axis=0)
            done = np.abs(v_new - v).max() < c.tol
            v = v_new
            if done:
                break
        return v, q.reshape(self.n_actions, n).T.copy()

    def state_arrays(self) -> dict[str, np.ndarray]:
        # Once off, the explorer is never used again: saved only while on.
        explorer = ({f'lsq_{k}': x for k, x in self.lsq.state_arrays().items()}
                    if self.explorer_on() else {})
        return {'v': self.v, 'q': self.q, 'v_act': self.v_act, 'q_act': self.q_act,
                **explorer, **{f'sample_{k}': x for k, x in self.samples.arrays().items()}}

    def set_state_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.v, self.q = arrays['v'].copy(), arrays['q'].copy()
        self.v_act, self.q_act = arrays['v_act'].copy(), arrays['q_act'].copy()
        self.samples.set_arrays({k[len('sample_'):]: x for k, x in arrays.items()
                                 if k.startswith('sample_')})
        s = self.samples
        self.ending_rewards = set(s.view('r')[s.view('absorbing')].tolist())
        if self.explorer_on():
            self.lsq.set_state_arrays({k[len('lsq_'):]: x for k, x in arrays.items()
                                       if k.startswith('lsq_')})
