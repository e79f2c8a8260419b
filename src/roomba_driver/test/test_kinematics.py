"""Twist to wheel speeds and encoder odometry, with REP-103 signs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roomba_driver.kinematics import (check_command, COUNTS_PER_REV, covariance_6x6,
                                      encoder_delta, MAX_TURN_RATE_RAD_S, odom_transform,
                                      Odometry, Pose2D, quantise,
                                      twist_to_wheels, WheelDither, WheelSpeeds)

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


@pytest.mark.parametrize('linear, angular, kind', [
    (math.nan, 0.0, 'not_finite'),
    (0.1, math.inf, 'not_finite'),
    (-math.inf, 0.0, 'not_finite'),
    (1e308, 0.0, 'speed'),
    (-0.51, 0.0, 'speed'),
    (0.0, 4.3, 'turn_rate'),
    (0.0, -1e6, 'turn_rate'),
])
def test_commands_beyond_the_robot_are_refused(linear: float, angular: float,
                                               kind: str) -> None:
    """Non-finite twists and twists beyond 0.5 m/s or 4.26 rad/s are refused, by kind."""
    refusal = check_command(linear, angular)
    assert refusal is not None and refusal.kind == kind
    assert ('is not finite' if kind == 'not_finite' else 'exceeds') in refusal.reason


@pytest.mark.parametrize('linear, angular', [
    (0.0, 0.0), (0.5, 0.0), (-0.5, 0.0), (0.1, math.radians(5)), (0.0, MAX_TURN_RATE_RAD_S),
    (0.5, 2.0),
])
def test_commands_a_roomba_can_do_are_accepted(linear: float, angular: float) -> None:
    """Twists within the limits pass (one beyond a wheel's 500 mm/s is scaled, not refused)."""
    assert check_command(linear, angular) is None


def test_quantise_rounds_to_the_nearest_step() -> None:
    """A 28.5 mm/s controller makes 89.75 -> 85.5, 110.25 -> 114 and -100 -> -114."""
    assert quantise(89.75, 28.5) == pytest.approx(85.5)
    assert quantise(110.25, 28.5) == pytest.approx(114.0)
    assert quantise(-100.0, 28.5) == pytest.approx(-114.0)
    assert quantise(0.0, 28.5) == 0.0


@pytest.mark.parametrize('target', [WheelSpeeds(90, 110), WheelSpeeds(110, 90),
                                    WheelSpeeds(-110, -90), WheelSpeeds(7, -13),
                                    WheelSpeeds(490, 500)])
def test_dither_sends_steps_whose_mean_is_the_target(target: WheelSpeeds) -> None:
    """Each speed sent is a step (to the mm/s); over 1 s of 15 ms ticks their mean is right."""
    dither = WheelDither(28.5)
    ticks = 66
    sent = [dither.next(target) for _ in range(ticks)]
    for wheel in (0, 1):
        speeds = [s[wheel] for s in sent]
        steps = {round(v / 28.5) for v in speeds}
        assert all(abs(v - 28.5 * round(v / 28.5)) <= 0.5 for v in speeds)
        assert len(steps) <= 2
        made = sum(quantise(v, 28.5) for v in speeds) / ticks
        limit = 28.5 * (500 // 28.5)
        assert made == pytest.approx(max(-limit, min(limit, target[wheel])), abs=28.5 / ticks
                                     + 0.01)


def test_dither_reset_forgets_the_carried_error() -> None:
    """After reset the next output is the plain nearest step again."""
    dither = WheelDither(28.5)
    first = dither.next(WheelSpeeds(100, 100))
    dither.next(WheelSpeeds(100, 100))
    dither.reset()
    assert dither.next(WheelSpeeds(100, 100)) == first == WheelSpeeds(114, 114)


def test_odom_transform_is_the_body_in_odom() -> None:
    """The transform maps base_footprint's x axis onto the pose's heading, at the pose."""
    transform = odom_transform(Pose2D(1.5, -0.25, math.pi / 2))
    assert transform.translation == (1.5, -0.25, 0.0)
    x, y, z, w = transform.rotation
    # Rotate the body's unit x by the quaternion: a quarter turn left makes it odom's +y.
    rotated_x = 1 - 2 * (y * y + z * z)
    rotated_y = 2 * (x * y + w * z)
    assert (rotated_x, rotated_y) == pytest.approx((0.0, 1.0))


def test_pose_covariance_grows_with_distance_and_sideways_with_turning() -> None:
    """Straight ahead: x variance grows as k d, y variance faster (heading error); none at rest."""
    odom = Odometry(wheel_variance_m2_per_m=1e-4)
    odom.update(0, 0, 0.0)
    assert odom.update(0, 0, 0.1).pose_covariance == ((0.0,) * 3,) * 3
    counts_per_m = 1.0 / (math.pi * 0.072) * COUNTS_PER_REV
    covariances = []
    for i in range(1, 101):
        counts = round(counts_per_m * i / 100)
        covariances.append(odom.update(counts, counts, 0.1 + i * 0.01).pose_covariance)
    half, full = covariances[49], covariances[99]
    # Along the track: the mean of two wheels' errors, each k * d: var = k * d / 2.
    assert full[0][0] == pytest.approx(1e-4 * 1.0 / 2, rel=0.02)
    assert full[0][0] == pytest.approx(2 * half[0][0], rel=0.05)
    # The heading error k * 2d / b^2 grows linearly, so the sideways one grows as d^3.
    assert full[2][2] == pytest.approx(1e-4 * 2.0 / 0.235 ** 2, rel=0.02)
    assert full[1][1] == pytest.approx(8 * half[1][1], rel=0.1)
    assert full[1][2] > 0.0 and full[0][1] == pytest.approx(0.0, abs=1e-12)


def test_velocity_variance_comes_from_the_window() -> None:
    """At 0.2 m/s the speed's standard deviation is a few mm/s; the turn rate's is positive."""
    odom = Odometry()
    counts_per_s = 0.2 / WHEEL_CIRCUMFERENCE_M * COUNTS_PER_REV
    for j in range(40):
        counts = round(counts_per_s * 0.015 * j)
        step = odom.update(counts, counts, 0.015 * j)
    assert 0.0005 < math.sqrt(step.linear_variance) < 0.01
    assert step.angular_variance == pytest.approx(step.linear_variance * 4 / 0.235 ** 2)


def test_covariance_6x6_places_x_y_yaw() -> None:
    """x, y and yaw go to rows/columns 0, 1 and 5; z, roll, pitch get a small variance."""
    cov = covariance_6x6(((1.0, 2.0, 3.0), (2.0, 4.0, 5.0), (3.0, 5.0, 6.0)))
    assert (cov[0], cov[1], cov[5], cov[7], cov[11], cov[35]) == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    assert cov[30] == 3.0 and cov[31] == 5.0
    assert all(0.0 < cov[7 * k] < 1e-3 for k in (2, 3, 4))
    assert cov == [cov[6 * (i % 6) + i // 6] for i in range(36)]
