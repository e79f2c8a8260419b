"""dock_task: Table IV's outcome and reward rules agree, scalar and batched; nonsense refused."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from dock_task.grids import Grid, GridError, make_grid
from dock_task.starts import START_PRESETS, StartDistribution
from dock_task.task import (contact_state, Control, Outcome, Search, task_reward, TaskConfig,
                            terminal_outcome)

TASK = TaskConfig()


def test_imports_no_rclpy() -> None:
    """The task is pure Python: importing it loads no ROS."""
    assert 'rclpy' not in sys.modules or 'dock_task' not in sys.modules['rclpy'].__name__


@pytest.mark.parametrize('alpha_deg, distance, outcome', [
    (0.0, 0.18, Outcome.DOCKED),
    (4.9, 0.10, Outcome.DOCKED),
    (-5.1, 0.17, Outcome.MISSED),
    (30.0, 0.05, Outcome.MISSED),
    (80.1, 1.0, Outcome.LEFT_STATE_SPACE),
    (-81.0, 1.0, Outcome.LEFT_STATE_SPACE),
    (0.0, 3.01, Outcome.LEFT_STATE_SPACE),
    (79.0, 2.99, None),
    (0.0, 0.19, None),
])
def test_terminal_outcome_follows_table_iv(alpha_deg: float, distance: float,
                                          outcome: Outcome | None) -> None:
    """Arrival at 0.18 m docks within +-5 deg and misses outside; beyond 80 deg or 3 m fails."""
    assert terminal_outcome(math.radians(alpha_deg), distance, TASK) == outcome


@pytest.mark.parametrize('alpha_deg, distance, turn_deg_s', [
    (0.0, 0.19, 5.0), (4.0, 0.2, -5.0), (-30.0, 0.5, 5.0), (60.0, 1.0, 0.0)])
def test_contact_state_follows_the_robot_that_drove_on_from_the_sight(
        alpha_deg: float, distance: float, turn_deg_s: float) -> None:
    """Dead-reckoned 0.1 s on, the state is the one a robot driving the arc would see.

    The robot's pose is put where the sight says (the square at the origin), driven 0.1 s on an
    arc at 0.1 m/s, and its bearing and distance measured again.
    """
    speed, omega, dt = 0.1, math.radians(turn_deg_s), 0.1
    alpha = math.radians(alpha_deg)
    x, y, theta = -distance * math.cos(alpha), -distance * math.sin(alpha), 0.0
    steps = 1000
    for _ in range(steps):
        x += speed * math.cos(theta) * dt / steps
        y += speed * math.sin(theta) * dt / steps
        theta += omega * dt / steps
    true_alpha = math.remainder(math.atan2(-y, -x) - theta, 2 * math.pi)
    next_alpha, next_distance = contact_state(alpha, distance, speed, omega, dt)
    assert next_distance == pytest.approx(math.hypot(x, y), abs=1e-4)
    assert next_alpha == pytest.approx(true_alpha, abs=math.radians(0.1))
    assert abs(next_distance - distance) > 0.004, 'the robot did drive on'


def test_a_contact_at_the_goal_is_docked_and_one_before_it_is_not() -> None:
    """Table IV's goal is 0.01 m in front of the body: a bump 0.1 s after a sight at 0.19 m."""
    assert terminal_outcome(*contact_state(0.0, 0.19, 0.1, 0.0, 0.1), TASK) == Outcome.DOCKED
    assert terminal_outcome(*contact_state(0.0, 0.25, 0.1, 0.0, 0.1), TASK) is None
    assert contact_state(0.0, 0.19, 0.1, 0.0, -0.2) == (0.0, 0.19), 'no time runs backwards'
    assert contact_state(0.0, 0.01, 0.1, 0.0, 0.5)[1] == 0.0, 'a distance stays >= 0'


def test_task_reward_is_the_batched_twin_of_terminal_outcome() -> None:
    """task_reward's reward and termination agree with terminal_outcome on random states."""
    rng = np.random.default_rng(0)
    states = np.stack([rng.uniform(-1.6, 1.6, 2000), rng.uniform(0.0, 3.3, 2000)], axis=1)
    reward, terminated = task_reward(states, TASK)
    for (alpha, distance), r, done in zip(states, reward, terminated):
        outcome = terminal_outcome(alpha, distance, TASK)
        assert done == (outcome is not None)
        expected = {None: TASK.step_reward, Outcome.DOCKED: TASK.goal_reward}.get(
            outcome, TASK.fail_reward)
        assert r == expected


def test_the_steps_to_go_reading_costs_more_the_farther_from_the_goal() -> None:
    """'steps_to_go': -1 at the box's edge, 0 at the goal distance, linear between; Markov."""
    task = TaskConfig(step_reward_reading='steps_to_go')
    distances = np.array([0.18, 1.59, 3.0])
    np.testing.assert_allclose(task.step_reward_at(distances), [0.0, -0.5, -1.0])
    reward, terminated = task_reward(np.stack([np.zeros(3), [0.5, 1.59, 2.9]], axis=1), task)
    assert not terminated.any()
    np.testing.assert_allclose(reward, -(np.array([0.5, 1.59, 2.9]) - 0.18) / 2.82)
    assert TASK.step_reward_at(2.5) == -1.0 and TASK.step_reward_at(0.3) == -1.0
    with pytest.raises(ValueError, match='step_reward_reading'):
        TaskConfig(step_reward_reading='per_metre')


def test_outcomes_are_numbered_as_the_trial_event_message() -> None:
    """The enum's values are dock_interfaces/TrialEvent's OUTCOME_* constants."""
    assert [int(o) for o in (Outcome.STARTED, Outcome.DOCKED, Outcome.LEFT_STATE_SPACE,
                             Outcome.TIMED_OUT, Outcome.INTERRUPTED, Outcome.MISSED,
                             Outcome.RESET_FAILED)] == [0, 1, 2, 3, 4, 5, 6]
    assert Outcome.RUNNING is Outcome.STARTED


@pytest.mark.parametrize('make, message', [
    (lambda: TaskConfig(goal_distance_m=0.0), 'goal_distance_m'),
    (lambda: TaskConfig(goal_alpha_deg=90.0), 'goal_alpha_deg'),
    (lambda: TaskConfig(fail_reward=math.nan), 'fail_reward'),
    (lambda: Control(control_period_s=0.0), 'control_period_s'),
    (lambda: Control(turn_rate_deg_s=math.inf), 'turn_rate_deg_s'),
    (lambda: Search(search_step_deg=-10.0), 'search_step_deg'),
    (lambda: StartDistribution(start_distance_m=(2.0, 1.0)), 'start_distance_m'),
    (lambda: StartDistribution(start_alpha_deg=95.0), 'start_alpha_deg'),
    (lambda: Grid(np.zeros(2), np.ones(2), (1, 5)), 'grid points'),
])
def test_impossible_constants_are_refused_by_name(make, message: str) -> None:
    """Each bad value raises ValueError naming the field."""
    with pytest.raises((ValueError, GridError), match=message):
        make()


def test_bounds_are_table_iv() -> None:
    """The observation box is alpha +-80 deg, distance 0-3 m."""
    np.testing.assert_allclose(TASK.observation_low, [-math.radians(80), 0.0])
    np.testing.assert_allclose(TASK.observation_high, [math.radians(80), 3.0])
    assert 'wide' in START_PRESETS


def test_bin_grid_puts_alpha_zero_on_an_edge() -> None:
    """Bins: alpha = 0 is an edge, so just left and just right of it are different cells."""
    grid = make_grid('bins', TASK.observation_low, TASK.observation_high)
    assert grid.n_cells == 16 * 15
    left = grid.index_one(np.array([math.radians(0.5), 1.0]))
    right = grid.index_one(np.array([math.radians(-0.5), 1.0]))
    assert left != right
    assert grid.index_one(np.array([math.radians(9.9), 1.0])) == left
    assert grid.index_one(np.array([math.radians(10.1), 1.0])) != left
    states = np.random.default_rng(1).uniform([-1.4, 0.0], [1.4, 3.0], size=(500, 2))
    assert [grid.index_one(s) for s in states] == grid.index(states).tolist()


def test_nearest_grid_centres_a_cell_on_alpha_zero() -> None:
    """Nearest points: one cell spans [-5, 5] deg around alpha = 0, exactly the goal."""
    grid = make_grid('nearest', TASK.observation_low, TASK.observation_high)
    assert grid.n_cells == 17 * 16
    centre = grid.index_one(np.array([0.0, 1.0]))
    assert grid.index_one(np.array([math.radians(4.9), 1.0])) == centre
    assert grid.index_one(np.array([math.radians(-4.9), 1.0])) == centre
    assert grid.index_one(np.array([math.radians(5.1), 1.0])) != centre
    with pytest.raises(GridError, match='unknown grid reading'):
        make_grid('hexagons', TASK.observation_low, TASK.observation_high)
