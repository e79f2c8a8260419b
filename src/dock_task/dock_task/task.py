"""Table IV: the state space, the goal, the rewards, the control variables, the outcomes.

Table IV of the paper, as this project reads it (docs/algorithms.md has every reading):

| Table IV | here |
|---|---|
| Alpha: [-80, 80] deg | `alpha_limit_deg` = 80 |
| Distance: [0, 3] m | `distance_limit_m` = 3.0 |
| Goal: alpha [-5, 5] deg, distance [0, 180] mm | `goal_alpha_deg` 5, `goal_distance_m` 0.18 |
| reward = 100 at the goal | `goal_reward` = 100 |
| reward = -50 if it finishes outside the state space | `fail_reward` = -50 |
| a per-step value that decreases as the steps to the goal increase | `step_reward` = -1 (below) |
| Vr fixed to either -5 deg/s or 5 deg/s | `Control.turn_rate_deg_s` = 5 |

The robot arrives when its distance falls to the goal distance: docked if the bearing is then
within the goal's, missed otherwise (a failure, rewarded as leaving the state space). A bump
ends a trial at the state dead-reckoned from the newest sight (`contact_state`): docked if that
is at the goal, missed otherwise.
The step reward has two readings (`step_reward_reading`): -1 every decision ('constant', the
default), or -1 times the share of the steps still to go ('steps_to_go').
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

__all__ = ['Control', 'Outcome', 'STEP_REWARD_READINGS', 'Search', 'TaskConfig', 'contact_state',
           'task_reward', 'terminal_outcome']

STEP_REWARD_READINGS = ('constant', 'steps_to_go')
"""Readings of Table IV's step reward, "decreases as the number of the steps to the goal
increases": a constant cost per step (the return falls with the steps taken), or a cost that
grows with the steps still to go (a function of the state, so still Markov)."""


class Outcome(enum.IntEnum):
    """How a trial stands or ended, numbered as dock_interfaces/TrialEvent's OUTCOME_*.

    RUNNING and STARTED are one value: a trial event with it says the trial started.
    """

    RUNNING = 0
    STARTED = 0
    DOCKED = 1
    LEFT_STATE_SPACE = 2
    TIMED_OUT = 3
    INTERRUPTED = 4
    MISSED = 5
    RESET_FAILED = 6


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """The task of Table IV: the state space, the goal and the rewards."""

    alpha_limit_deg: float = 80.0
    """State space: |alpha| <= this (Table IV)."""
    distance_limit_m: float = 3.0
    """State space: distance <= this (Table IV)."""
    goal_alpha_deg: float = 5.0
    """Goal: |alpha| <= this when the robot arrives (Table IV)."""
    goal_distance_m: float = 0.18
    """Goal: the robot arrives when its distance falls to this (Table IV)."""
    goal_reward: float = 100.0
    """Reward on docking (Table IV)."""
    fail_reward: float = -50.0
    """Reward on leaving the state space or arriving off the goal's bearing (Table IV)."""
    step_reward: float = -1.0
    """Reward of every other decision, so the return falls as the steps to the goal grow."""
    step_reward_reading: str = 'constant'
    """'constant': step_reward each decision; 'steps_to_go': step_reward times the share of
    the steps still to go, (distance - goal distance) / (distance limit - goal distance), a
    function of the state (at constant speed the steps to go are proportional to it)."""

    def __post_init__(self) -> None:
        for name in ('alpha_limit_deg', 'distance_limit_m', 'goal_alpha_deg',
                     'goal_distance_m'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value}')
        if not self.goal_alpha_deg < self.alpha_limit_deg:
            raise ValueError(f'goal_alpha_deg {self.goal_alpha_deg} must be below '
                             f'alpha_limit_deg {self.alpha_limit_deg}')
        if not self.goal_distance_m < self.distance_limit_m:
            raise ValueError(f'goal_distance_m {self.goal_distance_m} must be below '
                             f'distance_limit_m {self.distance_limit_m}')
        for name in ('goal_reward', 'fail_reward', 'step_reward'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'{name} must be finite, got {getattr(self, name)}')
        if self.step_reward_reading not in STEP_REWARD_READINGS:
            raise ValueError(f'step_reward_reading must be one of {STEP_REWARD_READINGS}, got '
                             f'{self.step_reward_reading!r}')

    def step_reward_at(self, distance):
        """The reward of a decision that ends, not terminal, at distance (float or array)."""
        if self.step_reward_reading == 'constant':
            return self.step_reward + 0.0 * distance  # a float or an array, as distance is
        share = (distance - self.goal_distance_m) / (self.distance_limit_m
                                                     - self.goal_distance_m)
        return self.step_reward * share

    @property
    def observation_low(self) -> np.ndarray:
        """Lower bounds of (alpha_rad, distance_m)."""
        return np.array([-math.radians(self.alpha_limit_deg), 0.0])

    @property
    def observation_high(self) -> np.ndarray:
        """Upper bounds of (alpha_rad, distance_m)."""
        return np.array([math.radians(self.alpha_limit_deg), self.distance_limit_m])

    def reward_model(self, next_obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reward and termination for arriving at states (n, 2): (reward, terminated).

        The task is the designer's, known before any learning: a model-based learner may use
        it and learn only the dynamics (such a learner is labelled as knowing the task).
        """
        return task_reward(next_obs, self)


@dataclasses.dataclass(frozen=True)
class Control:
    """The control variables: drive forward at a constant speed, turn left or right."""

    forward_speed_m_s: float = 0.1
    """Constant forward speed while docking (a slow Roomba)."""
    turn_rate_deg_s: float = 5.0
    """Rotational velocity of either action, Table IV's Vr = +-5 deg/s."""
    control_period_s: float = 1.0
    """Time between decisions: 0.1 m and 5 deg of turn per decision."""

    def __post_init__(self) -> None:
        for name in ('forward_speed_m_s', 'turn_rate_deg_s', 'control_period_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value}')


@dataclasses.dataclass(frozen=True)
class Search:
    """Looking for a square not in view: turn in 10 degree steps until it is (Section V.B)."""

    search_step_deg: float = 10.0
    """Turn by this much, then look again (Section V.B: "rotates at 10 degree intervals")."""
    search_turn_rate_deg_s: float = 20.0
    """Turn rate of a search step, in place."""

    def __post_init__(self) -> None:
        for name in ('search_step_deg', 'search_turn_rate_deg_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value}')


def terminal_outcome(alpha: float, distance: float, task: TaskConfig) -> Outcome | None:
    """The outcome of arriving at the state (alpha, distance), or None while the trial goes on.

    The scalar twin of task_reward (one state in plain Python, for a robot's per-decision use).
    """
    if distance <= task.goal_distance_m:
        return Outcome.DOCKED if abs(alpha) <= math.radians(task.goal_alpha_deg) \
            else Outcome.MISSED
    if abs(alpha) > math.radians(task.alpha_limit_deg) or distance > task.distance_limit_m:
        return Outcome.LEFT_STATE_SPACE
    return None


def contact_state(alpha: float, distance: float, speed_m_s: float, turn_rate_rad_s: float,
                  age_s: float) -> tuple[float, float]:
    """The state (alpha, distance) where the bumper met something, age_s after the newest sight.

    A camera frame comes every 0.1 s and reaches the learner after perception, the bumper within
    a sensor frame (15 ms on a Roomba). Table IV's goal, 0.18 m from the robot's centre, is 0.01
    m in front of a 0.17 m body facing the wall: driving at 0.1 m/s, the robot touches the wall
    about 0.1 s after reaching the goal, so the bump often arrives before a frame shows the goal.
    Where the robot then was is one step of the kinematics d' = -v cos(alpha), alpha' = v
    sin(alpha) / d - omega from the sight (under 0.5 s old: the step is short). age_s counts from
    the sight's camera frame: counted from its arrival, the distance would come out high by the
    speed times perception's latency (about 0.11 s, 11 mm, in a loaded graph), and a bump at the
    goal would be missed.
    """
    age_s = max(age_s, 0.0)
    next_alpha = alpha + (speed_m_s * math.sin(alpha) / max(distance, 1e-6)
                          - turn_rate_rad_s) * age_s
    return next_alpha, max(distance - speed_m_s * math.cos(alpha) * age_s, 0.0)


def task_reward(next_obs: np.ndarray, task: TaskConfig) -> tuple[np.ndarray, np.ndarray]:
    """Table IV's reward and termination on arriving at states (n, 2): (reward, terminated).

    Arrival at or below the goal distance ends the trial, docked if |alpha| is within the
    goal; beyond the state space it ends failed; any other step is rewarded
    `task.step_reward_at(distance)`.
    """
    alpha, distance = np.asarray(next_obs, dtype=float).reshape(-1, 2).T
    arrived = distance <= task.goal_distance_m
    docked = arrived & (np.abs(alpha) <= math.radians(task.goal_alpha_deg))
    outside = (np.abs(alpha) > math.radians(task.alpha_limit_deg)) | (
        distance > task.distance_limit_m)
    terminated = arrived | outside
    reward = np.where(docked, task.goal_reward,
                      np.where(terminated, task.fail_reward, task.step_reward_at(distance)))
    return reward, terminated
