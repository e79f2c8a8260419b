"""The docking task of the paper's Table IV as a fast, seeded simulation.

The world: the orange square marks the docking station at the origin of the floor plane, hung on
a wall along the y axis whose front faces +x. The robot, a unicycle at pose (x, y, theta), drives
forward at a constant speed and turns left or right at a fixed rate: the paper's two actions.
The state is what the camera measures: alpha, the bearing of the square from the heading
(positive to the left, REP-103), and the distance from the robot's centre to the square.

For a point target the range and bearing obey d' = -v cos(alpha), alpha' = v sin(alpha) / d -
omega, so (alpha, distance) is a Markov state, exactly as the paper models it. The wall is
scenery for the camera only: the robot's body is not collided with it (see docs/simulator.md).

Within one control period the action is constant, so the pose follows a circular arc in closed
form; the arc is sampled every `substep_s` to find the first moment a trial ends (the goal, the
edge of the state space), so an event between two decisions is not missed.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from dock_task.starts import START_PRESETS, StartDistribution
from dock_task.task import Control, Outcome, task_reward, TaskConfig

__all__ = [
    'BatchDockEnv', 'DockEnv', 'LEFT', 'Outcome', 'RIGHT', 'WorldConfig', 'arc_poses',
    'make_env', 'state_of', 'task_reward',
]
# Outcome and task_reward are dock_task's, re-exported for the world's users.

LEFT = 0
RIGHT = 1


_DOCKED, _LEFT_STATE_SPACE, _TIMED_OUT, _MISSED = (
    int(Outcome.DOCKED), int(Outcome.LEFT_STATE_SPACE), int(Outcome.TIMED_OUT),
    int(Outcome.MISSED))


@dataclasses.dataclass(frozen=True)
class WorldConfig(StartDistribution, Control, TaskConfig):
    """The simulated docking task: Table IV's (dock_task) and the world's own dynamics.

    The task, control and start fields come from dock_task; the rest are the world's dynamics
    and sensing. docs/simulator.md says why each value.
    """

    substep_s: float = 0.05
    """Sampling of the arc inside a period when looking for the end of a trial."""
    max_steps: int = 60
    """Decisions before a trial is cut off (truncated, not terminated)."""
    speed_noise: float = 0.05
    """Relative standard deviation of the speed, drawn once per decision (wheel slip)."""
    turn_noise: float = 0.1
    """Relative standard deviation of the turn rate, drawn once per decision."""
    alpha_noise_deg: float = 0.0
    """Standard deviation of the observed alpha (state mode's stand-in for perception)."""
    alpha_bias_deg: float = 0.0
    """Bias of the observed alpha."""
    distance_noise: float = 0.0
    """Relative standard deviation of the observed distance."""
    distance_bias_m: float = 0.0
    """Bias of the observed distance."""
    dropout: float = 0.0
    """Probability that a decision gets no new observation (the previous one is repeated)."""

    def __post_init__(self) -> None:
        TaskConfig.__post_init__(self)
        Control.__post_init__(self)
        StartDistribution.__post_init__(self)
        if not self.substep_s > 0:
            raise ValueError(f'substep_s must be positive, got {self.substep_s}')
        if self.max_steps < 1:
            raise ValueError(f'max_steps must be at least 1, got {self.max_steps}')
        low, high = self.start_distance_m
        if not self.goal_distance_m < low <= high <= self.distance_limit_m:
            raise ValueError(
                f'start_distance_m {self.start_distance_m} must lie between goal_distance_m '
                f'{self.goal_distance_m} and distance_limit_m {self.distance_limit_m}')
        if not 0 <= self.start_alpha_deg < self.alpha_limit_deg:
            raise ValueError(f'start_alpha_deg must be in [0, alpha_limit_deg), got '
                             f'{self.start_alpha_deg}')
        if not 0 <= self.dropout < 1:
            raise ValueError(f'dropout must be in [0, 1), got {self.dropout}')

    @property
    def substeps(self) -> int:
        """Arc samples per control period."""
        return max(1, round(self.control_period_s / self.substep_s))


def state_of(x: np.ndarray, y: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (alpha, distance) of robots at poses (x, y, theta) for the square at the origin."""
    alpha = np.arctan2(-y, -x) - theta
    alpha = (alpha + np.pi) % (2 * np.pi) - np.pi
    return alpha, np.hypot(x, y)


def arc_poses(x: np.ndarray, y: np.ndarray, theta: np.ndarray, speed: np.ndarray,
              omega: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses after driving a circular arc for times t (broadcast: robots x times).

    The chord of an arc of angle w t is v t sinc(w t / 2), along the mean heading: exact, and
    finite when omega is zero.
    """
    half = omega * t / 2
    chord = speed * t * np.sinc(half / np.pi)
    heading = theta + half
    return x + chord * np.cos(heading), y + chord * np.sin(heading), theta + 2 * half


class BatchDockEnv:
    """Many independent robots stepped at once with numpy.

    A robot whose trial ended stays ended (reward 0, observation frozen) until the next reset,
    so `n` trials run to completion by stepping until `done.all()`.
    """

    def __init__(self, n: int, config: WorldConfig | None = None,
                 rng: np.random.Generator | None = None) -> None:
        if n < 1:
            raise ValueError(f'a batch needs at least one robot, got n={n}')
        self.n = n
        self.config = config or WorldConfig()
        self.rng = rng if rng is not None else np.random.default_rng()
        self.n_actions = 2
        self.observation_low = self.config.observation_low
        self.observation_high = self.config.observation_high
        self._t = self.config.control_period_s * np.arange(1, self.config.substeps + 1) \
            / self.config.substeps
        self.pose = np.zeros((3, n))
        self.steps = np.zeros(n, dtype=np.int64)
        self.outcome = np.zeros(n, dtype=np.int8)
        self.state = np.zeros((2, n))
        self.obs = np.zeros((n, 2))

    @property
    def done(self) -> np.ndarray:
        """Which robots' trials have ended."""
        return self.outcome != Outcome.RUNNING

    def sample_poses(self, n: int) -> np.ndarray:
        """Draw n start poses, shape (3, n), from the start distribution."""
        c = self.config
        d = self.rng.uniform(*c.start_distance_m, size=n)
        phi = np.radians(self.rng.uniform(-c.start_position_deg, c.start_position_deg, size=n))
        alpha = np.radians(self.rng.uniform(-c.start_alpha_deg, c.start_alpha_deg, size=n))
        x, y = d * np.cos(phi), d * np.sin(phi)
        return np.stack([x, y, np.arctan2(-y, -x) - alpha])

    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a new trial for every robot; options={'poses': (3, n) array} fixes the starts."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        poses = (options or {}).get('poses')
        if poses is None:
            self.pose = self.sample_poses(self.n)
        else:
            poses = np.asarray(poses, dtype=float)
            if poses.shape != (3, self.n):
                raise ValueError(f'options poses must have shape (3, {self.n}), got '
                                 f'{poses.shape}')
            self.pose = poses.copy()
        self.steps[:] = 0
        self.outcome[:] = Outcome.RUNNING
        self.state = np.stack(state_of(*self.pose))
        self.obs = self._observe(*self.state)
        return self.obs.copy(), {'state': self.state.T.copy()}

    def reset_done(self) -> np.ndarray:
        """Start a new trial for every robot whose trial ended; return their indices."""
        idx = np.flatnonzero(self.done)
        if idx.size:
            self.pose[:, idx] = self.sample_poses(idx.size)
            self.steps[idx] = 0
            self.outcome[idx] = Outcome.RUNNING
            self.state[:, idx] = state_of(*self.pose[:, idx])
            self.obs[idx] = self._observe(*self.state[:, idx])
        return idx

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict[str, Any]]:
        """Apply one decision to every robot still running."""
        actions = np.asarray(actions)
        if actions.shape != (self.n,):
            raise ValueError(f'actions must have shape ({self.n},), got {actions.shape}')
        if actions.size and (actions.min() < LEFT or actions.max() > RIGHT
                             or not np.issubdtype(actions.dtype, np.integer)):
            raise ValueError(f'actions must be 0 (left) or 1 (right), got {np.unique(actions)}')
        c = self.config
        idx = np.flatnonzero(~self.done)
        m = idx.size
        if m == self.n:
            idx = slice(None)
        noise = self.rng.standard_normal((2, m))
        speed = c.forward_speed_m_s * (1 + c.speed_noise * noise[0])
        omega = math.radians(c.turn_rate_deg_s) * (1 - 2 * actions[idx]) \
            * (1 + c.turn_noise * noise[1])
        pose, end_alpha, end_distance, arrived, outside = self._advance(
            self.pose[:, idx], self.state[0, idx], speed, omega)
        self.pose[:, idx] = pose
        self.state[:, idx] = end_alpha, end_distance
        ended = arrived | outside
        docked = arrived & (np.abs(end_alpha) <= math.radians(c.goal_alpha_deg))
        outcome = np.zeros(m, dtype=np.int8)
        outcome[outside] = _LEFT_STATE_SPACE
        outcome[arrived] = _MISSED
        outcome[docked] = _DOCKED
        self.steps[idx] += 1
        timed_out = ~ended & (self.steps[idx] >= c.max_steps)
        outcome[timed_out] = _TIMED_OUT

        reward = np.zeros(self.n)
        reward[idx] = np.where(docked, c.goal_reward,
                               np.where(ended, c.fail_reward, c.step_reward_at(end_distance)))
        terminated = np.zeros(self.n, dtype=bool)
        terminated[idx] = ended
        truncated = np.zeros(self.n, dtype=bool)
        truncated[idx] = timed_out
        self.outcome[idx] = outcome
        self.obs[idx] = self._observe(end_alpha, end_distance, previous=self.obs[idx])
        docked_all = np.zeros(self.n, dtype=bool)
        docked_all[idx] = docked
        return self.obs.copy(), reward, terminated, truncated, {
            'docked': docked_all, 'outcome': self.outcome.copy(), 'state': self.state.T.copy()}

    def _advance(self, pose: np.ndarray, alpha0: np.ndarray, speed: np.ndarray,
                 omega: np.ndarray) -> tuple[np.ndarray, ...]:
        """Drive one control period; return the end pose, alpha, distance, arrived, outside.

        The period ends early at the first arc sample where the robot arrives at the goal
        distance or leaves the state space. Only robots that could meet such an event are
        sampled along the arc: inside the state space the distance only falls, and alpha
        changes by at most (|omega| + v / d) per second, so a robot that ends the period far
        from the goal distance and from the edges met no event on the way.
        """
        c = self.config
        period = c.control_period_s
        x0, y0, th0 = pose
        end = np.stack(arc_poses(x0, y0, th0, speed, omega, period))
        alpha, distance = state_of(*end)
        fastest = float(speed.max(initial=0.0))
        reach = fastest * period
        near_goal = distance <= c.goal_distance_m + reach
        swing = (float(np.abs(omega).max(initial=0.0))
                 + fastest / (c.goal_distance_m + reach)) * period
        near_edge = (np.maximum(np.abs(alpha0), np.abs(alpha))
                     > math.radians(c.alpha_limit_deg) - swing) | (
            distance > c.distance_limit_m - reach)
        arrived = np.zeros(alpha.size, dtype=bool)
        outside = np.zeros(alpha.size, dtype=bool)
        sample = np.flatnonzero(near_goal | near_edge)
        if sample.size:
            x, y, th = arc_poses(x0[sample, None], y0[sample, None], th0[sample, None],
                                 speed[sample, None], omega[sample, None], self._t[None, :])
            a, d = state_of(x, y, th)
            at_goal = d <= c.goal_distance_m
            out = (np.abs(a) > math.radians(c.alpha_limit_deg)) | (d > c.distance_limit_m)
            event = at_goal | out
            k = np.where(event.any(axis=1), event.argmax(axis=1), self._t.size - 1)
            rows = np.arange(sample.size)
            end[:, sample] = np.stack([x[rows, k], y[rows, k], th[rows, k]])
            alpha[sample], distance[sample] = a[rows, k], d[rows, k]
            arrived[sample], outside[sample] = at_goal[rows, k], out[rows, k]
        return end, alpha, distance, arrived, outside

    def _observe(self, alpha: np.ndarray, distance: np.ndarray,
                 previous: np.ndarray | None = None) -> np.ndarray:
        """Apply the observation-noise model to true states; a dropout repeats `previous`."""
        c = self.config
        n = alpha.size
        obs = np.stack([alpha, distance], axis=1)
        if c.alpha_noise_deg or c.alpha_bias_deg:
            obs[:, 0] += math.radians(c.alpha_bias_deg) + math.radians(
                c.alpha_noise_deg) * self.rng.standard_normal(n)
        if c.distance_noise or c.distance_bias_m:
            obs[:, 1] = np.maximum(0.0, obs[:, 1] * (
                1 + c.distance_noise * self.rng.standard_normal(n)) + c.distance_bias_m)
        if c.dropout and previous is not None:
            lost = self.rng.random(n) < c.dropout
            obs[lost] = previous[lost]
        return obs


class DockEnv:
    """One robot, with the Gymnasium API: obs = [alpha_rad, distance_m], actions 0 left, 1 right.

    The reference implementation, in scalar Python (fast for one robot, where numpy's per-call
    cost dominates); BatchDockEnv is its vectorised twin, and a test holds the two to the same
    trajectories, random draws included, step for step.
    """

    def __init__(self, config: WorldConfig | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.config = config or WorldConfig()
        self.rng = rng if rng is not None else np.random.default_rng()
        self.n_actions = 2
        self.observation_low = self.config.observation_low
        self.observation_high = self.config.observation_high
        self.reward_model = self.config.reward_model
        self._pose = (0.0, 0.0, 0.0)
        self._state = (0.0, 0.0)
        self._obs = np.zeros(2)
        self._steps = 0
        self._outcome = Outcome.RUNNING

    @property
    def pose(self) -> np.ndarray:
        """The robot's pose (x, y, theta) in the world frame."""
        return np.array(self._pose)

    def batch(self, n: int, seed: int | None = None) -> BatchDockEnv:
        """A batched env of n robots with this env's configuration, for fast evaluation."""
        return BatchDockEnv(n, self.config, np.random.default_rng(seed))

    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a trial; options={'pose': (x, y, theta)} fixes the start pose."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        pose = (options or {}).get('pose')
        if pose is None:
            c = self.config
            d = self.rng.uniform(*c.start_distance_m)
            phi = math.radians(self.rng.uniform(-c.start_position_deg, c.start_position_deg))
            alpha = math.radians(self.rng.uniform(-c.start_alpha_deg, c.start_alpha_deg))
            x, y = d * math.cos(phi), d * math.sin(phi)
            pose = (x, y, math.atan2(-y, -x) - alpha)
        if len(pose) != 3:
            raise ValueError(f'options pose must be (x, y, theta), got {pose!r}')
        self._pose = tuple(float(v) for v in pose)
        self._steps = 0
        self._outcome = Outcome.RUNNING
        self._state = _state_one(*self._pose)
        self._obs = self._observe(*self._state)
        return self._obs.copy(), {'state': np.array(self._state)}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one decision."""
        if self._outcome != Outcome.RUNNING:
            raise RuntimeError('the trial has ended: call reset() before step()')
        if action not in (LEFT, RIGHT):
            raise ValueError(f'action must be 0 (left) or 1 (right), got {action!r}')
        c = self.config
        speed_noise, turn_noise = self.rng.standard_normal(2)
        speed = c.forward_speed_m_s * (1 + c.speed_noise * speed_noise)
        omega = math.radians(c.turn_rate_deg_s) * (1 - 2 * action) * (1 + c.turn_noise
                                                                        * turn_noise)
        arrived, outside = self._advance(speed, omega)
        alpha = self._state[0]
        docked = arrived and abs(alpha) <= math.radians(c.goal_alpha_deg)
        self._steps += 1
        if docked:
            self._outcome, reward = Outcome.DOCKED, c.goal_reward
        elif arrived:
            self._outcome, reward = Outcome.MISSED, c.fail_reward
        elif outside:
            self._outcome, reward = Outcome.LEFT_STATE_SPACE, c.fail_reward
        else:
            reward = c.step_reward_at(self._state[1])
            if self._steps >= c.max_steps:
                self._outcome = Outcome.TIMED_OUT
        self._obs = self._observe(*self._state, previous=self._obs)
        terminated = arrived or outside
        return self._obs.copy(), reward, terminated, self._outcome == Outcome.TIMED_OUT, {
            'docked': docked, 'outcome': self._outcome.name.lower(),
            'state': np.array(self._state), 'steps': self._steps}

    def _advance(self, speed: float, omega: float) -> tuple[bool, bool]:
        """Drive one control period, stopping at the first event; see BatchDockEnv._advance."""
        c = self.config
        x0, y0, th0 = self._pose
        alpha0 = self._state[0]
        period = c.control_period_s
        pose = _arc_one(x0, y0, th0, speed, omega, period)
        alpha, distance = _state_one(*pose[:2], pose[2])
        reach = speed * period
        swing = (abs(omega) + speed / (c.goal_distance_m + reach)) * period
        limit = math.radians(c.alpha_limit_deg)
        arrived = outside = False
        if (distance <= c.goal_distance_m + reach
                or max(abs(alpha0), abs(alpha)) > limit - swing
                or distance > c.distance_limit_m - reach):
            k = c.substeps
            for i in range(1, k + 1):
                pose = _arc_one(x0, y0, th0, speed, omega, period * i / k)
                alpha, distance = _state_one(*pose)
                arrived = distance <= c.goal_distance_m
                outside = abs(alpha) > limit or distance > c.distance_limit_m
                if arrived or outside:
                    break
        self._pose = pose
        self._state = (alpha, distance)
        return arrived, outside

    def _observe(self, alpha: float, distance: float,
                 previous: np.ndarray | None = None) -> np.ndarray:
        """Apply the observation-noise model; draws in BatchDockEnv._observe's order."""
        c = self.config
        if c.alpha_noise_deg or c.alpha_bias_deg:
            alpha += math.radians(c.alpha_bias_deg) + math.radians(
                c.alpha_noise_deg) * self.rng.standard_normal(1)[0]
        if c.distance_noise or c.distance_bias_m:
            distance = max(0.0, distance * (1 + c.distance_noise * self.rng.standard_normal(
                1)[0]) + c.distance_bias_m)
        if c.dropout and previous is not None and self.rng.random(1)[0] < c.dropout:
            return previous.copy()
        return np.array([alpha, distance])


def _state_one(x: float, y: float, theta: float) -> tuple[float, float]:
    alpha = math.atan2(-y, -x) - theta
    return (alpha + math.pi) % (2 * math.pi) - math.pi, math.hypot(x, y)


def _arc_one(x: float, y: float, theta: float, speed: float, omega: float,
             t: float) -> tuple[float, float, float]:
    half = omega * t / 2
    chord = speed * t * (math.sin(half) / half if half else 1.0)
    heading = theta + half
    return x + chord * math.cos(heading), y + chord * math.sin(heading), theta + 2 * half


def make_env(**overrides: Any) -> DockEnv:
    """Return the project's docking environment; keyword arguments override WorldConfig fields.

    `seed=` seeds the environment's generator; `preset=` names a start distribution of
    dock_task.starts.START_PRESETS (its fields can still be overridden one by one).
    """
    seed = overrides.pop('seed', None)
    preset = overrides.pop('preset', None)
    if preset is not None:
        if preset not in START_PRESETS:
            raise TypeError(f'unknown preset {preset!r}; known: {sorted(START_PRESETS)}')
        overrides = {**dataclasses.asdict(START_PRESETS[preset]), **overrides}
    names = {f.name for f in dataclasses.fields(WorldConfig)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise TypeError(f'unknown WorldConfig field(s) {unknown}; known: {sorted(names)}')
    return DockEnv(WorldConfig(**overrides), np.random.default_rng(seed))
