"""The sim robot's command gate and its motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dock_sim.robot import CommandGate, SimRobot
from dock_sim.world import WorldConfig

QUIET = WorldConfig(speed_noise=0.0, turn_noise=0.0)


def test_gate_keeps_a_command_until_its_timeout() -> None:
    """A valid command is obeyed for timeout_s, then the robot is told to stop."""
    gate = CommandGate(timeout_s=0.5)
    assert gate.command(0.0) == (0.0, 0.0)
    assert gate.offer(0.1, 0.2, 1.0) is None
    assert gate.command(1.4) == (0.1, 0.2)
    assert gate.command(1.6) == (0.0, 0.0)


@pytest.mark.parametrize('speed, turn, kind', [
    (math.nan, 0.0, 'not_finite'), (0.1, math.inf, 'not_finite'), (0.9, 0.0, 'speed'),
    (0.1, -7.0, 'turn_rate'),
])
def test_gate_refuses_bad_commands_and_keeps_the_last_good_one(speed, turn, kind) -> None:
    """A bad command is refused with its kind; the previous valid command still times out."""
    gate = CommandGate(timeout_s=0.5)
    gate.offer(0.1, 0.1, 0.0)
    refusal = gate.offer(speed, turn, 0.3)
    assert refusal is not None and refusal[0] == kind
    assert gate.command(0.4) == (0.1, 0.1)
    assert gate.command(0.6) == (0.0, 0.0)


def test_robot_turns_left_for_positive_turn_rate() -> None:
    """REP-103: positive turn rate turns counter-clockwise, shrinking a positive alpha."""
    robot = SimRobot(QUIET)
    robot.reset(np.array([2.0, 0.0, math.pi - math.radians(20)]))
    alpha0, _ = robot.state()
    for _ in range(10):
        robot.drive(0.1, 0.2, 0.05)
    alpha1, _ = robot.state()
    assert robot.pose[2] == pytest.approx(math.pi - math.radians(20) + 0.1)
    assert alpha1 < alpha0


def test_robot_stands_still_without_a_command() -> None:
    """Zero speed and turn rate leave the pose unchanged."""
    robot = SimRobot(QUIET, np.random.default_rng(0))
    pose = robot.reset()
    robot.drive(0.0, 0.0, 1.0)
    np.testing.assert_array_equal(robot.pose, pose)


def test_resets_draw_from_the_start_distribution() -> None:
    """reset() puts the robot at starts within the world's documented ranges."""
    robot = SimRobot(WorldConfig(), np.random.default_rng(1))
    states = []
    for _ in range(200):
        robot.reset()
        states.append(robot.state())
    alpha, distance = np.array(states).T
    assert np.degrees(np.abs(alpha)).max() <= 30.0 + 1e-9
    assert 1.2 <= distance.min() and distance.max() <= 2.6


def test_robot_reverses_for_a_negative_speed() -> None:
    """A negative speed drives backwards, away from the square it faces."""
    robot = SimRobot(QUIET)
    robot.reset(np.array([1.0, 0.0, math.pi]))
    gate = CommandGate()
    assert gate.offer(-0.2, 0.0, 0.0) is None
    for _ in range(10):
        robot.drive(*gate.command(0.0), 0.05)
    assert robot.state()[1] == pytest.approx(1.1)
    assert robot.state()[0] == pytest.approx(0.0, abs=1e-12)


def test_without_the_solid_wall_the_body_passes_it() -> None:
    """By default the wall is scenery: nothing stops the robot, no bumper."""
    robot = SimRobot(QUIET)
    robot.reset(np.array([0.3, 0.0, math.pi]))
    robot.drive(0.1, 0.0, 5.0)
    assert robot.pose[0] == pytest.approx(-0.2) and not robot.bumper


def test_the_solid_wall_stops_the_body_where_it_touches() -> None:
    """wall=True: the body stops at body_radius_m from the wall, the bumper pressed.

    Forward and turning commands are then ignored until one moves the robot away.
    """
    robot = SimRobot(QUIET, wall=True)
    heading = math.pi - 0.3
    robot.reset(np.array([0.5, 0.2, heading]))
    for _ in range(100):
        robot.drive(0.1, 0.05, 0.05)
    assert robot.bumper
    assert robot.pose[0] == pytest.approx(robot.body_radius_m, abs=1e-6)
    stalled = robot.pose.copy()
    robot.drive(0.0, 0.5, 1.0)
    robot.drive(0.1, 0.0, 1.0)
    np.testing.assert_array_equal(robot.pose, stalled)
    robot.drive(-0.1, 0.0, 1.0)
    assert robot.pose[0] > robot.body_radius_m + 0.05 and not robot.bumper


def test_the_solid_wall_lets_the_robot_drive_along_it_when_clear() -> None:
    """A robot that never reaches the wall plane is not stopped by it."""
    robot = SimRobot(QUIET, wall=True)
    robot.reset(np.array([0.5, 0.0, math.pi / 2]))
    robot.drive(0.1, 0.0, 5.0)
    assert robot.pose[1] == pytest.approx(0.5) and not robot.bumper
