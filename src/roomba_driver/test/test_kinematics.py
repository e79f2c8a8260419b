"""Twist to wheel speeds and encoder odometry, with REP-103 signs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roomba_driver.kinematics import (COUNTS_PER_REV, encoder_delta, Odometry,
                                      twist_to_wheels, WheelSpeeds)

WHEEL_CIRCUMFERENCE_M = math.pi * 0.072


@pytest.mark.parametrize('linear, angular, expected', [
    (0.2, 0.0, WheelSpeeds(200, 200)),
    (-0.1, 0.0, WheelSpeeds(-100, -100)),
    (0.0, 1.0, WheelSpeeds(-118, 118)),
    (0.0, -1.0, WheelSpeeds(118, -118)),
    (0.2, 0.5, WheelSpeeds(141, 259)),
])
def test_twist_to_wheels(linear: float, angular: float, expected: WheelSpeeds) -> None:
    """Wheels run at v +- w * 0.1175 m; a left turn (angular > 0) spins the right wheel faster."""
    assert twist_to_wheels(linear, angular) == expected


def test_clamping_keeps_the_turn_ratio() -> None:
    """A twist beyond 500 mm/s is scaled down on both wheels, keeping their ratio."""
    wheels = twist_to_wheels(0.5, 2.0)
    assert wheels.right_mm_s == 500
    assert wheels.left_mm_s == round(500 * 265 / 735)
    assert twist_to_wheels(3.0, 0.0) == WheelSpeeds(500, 500)
    assert twist_to_wheels(0.0, -10.0) == WheelSpeeds(500, -500)


@pytest.mark.parametrize('previous, current, delta', [
    (100, 150, 50),
    (150, 100, -50),
    (32767, -32768, 1),
    (-32768, 32767, -1),
    (32000, -32536, 1000),
    (65535, 0, 1),
])
def test_encoder_delta_wraps(previous: int, current: int, delta: int) -> None:
    """Counts moved are taken modulo 2**16, the shorter way round."""
    assert encoder_delta(previous, current) == delta


def test_odometry_straight_across_the_wrap() -> None:
    """Ten wheel turns forward, crossing the 16-bit wrap, are ten circumferences ahead."""
    odom = Odometry()
    start = 32000
    odom.update(start, start, 0.0)
    ten_turns = round(10 * COUNTS_PER_REV)
    end = (start + ten_turns + 32768) % 65536 - 32768
    step = odom.update(end, end, 2.0)
    assert step.pose.x_m == pytest.approx(ten_turns / COUNTS_PER_REV * WHEEL_CIRCUMFERENCE_M)
    assert step.pose.y_m == pytest.approx(0.0)
    assert step.linear_m_s == pytest.approx(step.pose.x_m / 2.0)
    assert step.angular_rad_s == pytest.approx(0.0)


def test_odometry_turns_left_counter_clockwise() -> None:
    """Right wheel forward, left back: the heading grows (counter-clockwise), no translation."""
    odom = Odometry()
    odom.update(0, 0, 0.0)
    counts = 100
    step = odom.update(-counts, counts, 1.0)
    arc = counts / COUNTS_PER_REV * WHEEL_CIRCUMFERENCE_M
    assert step.pose.theta_rad == pytest.approx(2 * arc / 0.235)
    assert step.angular_rad_s == pytest.approx(2 * arc / 0.235)
    assert math.hypot(step.pose.x_m, step.pose.y_m) == pytest.approx(0.0)


def test_odometry_quarter_circle() -> None:
    """Many small steps of a left arc end a quarter turn later at (r, r)."""
    odom = Odometry()
    radius, steps = 0.5, 400
    quarter = math.pi / 2 * 1000 * COUNTS_PER_REV / (WHEEL_CIRCUMFERENCE_M * 1000)
    left_total, right_total = quarter * (radius - 0.1175), quarter * (radius + 0.1175)
    for i in range(steps + 1):
        step = odom.update(round(left_total * i / steps), round(right_total * i / steps), i)
    assert step.pose.theta_rad == pytest.approx(math.pi / 2, abs=2e-3)
    assert step.pose.x_m == pytest.approx(radius, abs=2e-3)
    assert step.pose.y_m == pytest.approx(radius, abs=2e-3)


def test_velocity_is_smoothed_over_jittery_polls() -> None:
    """Frames every 15 ms, read by polls jittering +-5 ms, give the true speed within 10%."""
    rng = np.random.default_rng(0)
    odom = Odometry()
    counts_per_s = 0.2 / WHEEL_CIRCUMFERENCE_M * COUNTS_PER_REV
    speeds = []
    for j in range(1, 300):
        poll = 0.015 * j + rng.uniform(-0.005, 0.005)
        newest = math.floor(poll / 0.015) * 0.015
        counts = round(counts_per_s * newest)
        speeds.append(odom.update(counts, counts, poll).linear_m_s)
    assert all(v == pytest.approx(0.2, rel=0.1) for v in speeds[20:])
