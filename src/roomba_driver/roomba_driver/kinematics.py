"""Differential-drive kinematics of the Roomba: twists, wheel speeds, odometry and its error.

Signs follow REP-103: x forward, angular z counter-clockwise (a left turn) positive, which is
also the Open Interface's convention. Nothing here imports rclpy: `odom_transform` gives the
fields of the `odom -> base_footprint` transform for any node that broadcasts it.
"""

from __future__ import annotations

import collections
import math
from typing import NamedTuple

from dock_ros.geometry import quaternion_from_yaw
from dock_task.robot import ROBOT

WHEELBASE_M = ROBOT.wheelbase_m
"""Distance between the wheels."""

WHEEL_DIAMETER_M = ROBOT.wheel_diameter_m
COUNTS_PER_REV = 508.8
"""Encoder counts per wheel revolution."""

METRES_PER_COUNT = math.pi * WHEEL_DIAMETER_M / COUNTS_PER_REV
MAX_WHEEL_MM_S = 500
ENCODER_MODULUS = 1 << 16

MAX_SPEED_M_S = MAX_WHEEL_MM_S / 1000.0
"""Largest forward or backward speed a command may ask for (both wheels at the limit)."""
MAX_TURN_RATE_RAD_S = 2.0 * MAX_SPEED_M_S / WHEELBASE_M
"""Largest turn rate a command may ask for (the wheels at the limit in opposite senses)."""

WHEEL_QUANTUM_MM_S = 28.5
"""The step in which the Roomba's wheel speed controller is reported to work."""

WHEEL_VARIANCE_M2_PER_M = 1e-4
"""Default error model of a wheel's measured travel: variance per metre travelled, i.e. a
standard deviation of 1 cm after 1 m (slip and wheel-diameter error; an assumption, not
measured on a robot)."""

PLANAR_VARIANCE = 1e-6
"""Variance reported for z, roll and pitch, which a robot on a floor keeps (near) zero."""


class WheelSpeeds(NamedTuple):
    """Wheel velocities in mm/s, as Drive Direct takes them."""

    left_mm_s: int
    right_mm_s: int


class Pose2D(NamedTuple):
    """A planar pose in the odometry frame."""

    x_m: float
    y_m: float
    theta_rad: float


Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float],
                tuple[float, float, float]]

ZERO3: Matrix3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


class OdometryStep(NamedTuple):
    """The pose after an encoder reading, the body velocities over the step, their errors."""

    pose: Pose2D
    linear_m_s: float
    angular_rad_s: float
    pose_covariance: Matrix3 = ZERO3
    """Covariance of (x, y, theta) accumulated since the start."""
    linear_variance: float = 0.0
    """Variance of linear_m_s."""
    angular_variance: float = 0.0
    """Variance of angular_rad_s."""


class Refusal(NamedTuple):
    """Why a velocity command was refused: a kind (for once-per-kind logs) and the words."""

    kind: str
    reason: str


class Transform(NamedTuple):
    """The fields of a geometry_msgs/Transform: translation (x, y, z), rotation (x, y, z, w)."""

    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]


def check_command(linear_m_s: float, angular_rad_s: float) -> Refusal | None:
    """Refuse a twist that is not finite or asks more than a Roomba can do; None if fine.

    Within the limits, a twist that drives one wheel past 500 mm/s is still accepted: it is
    scaled down by `twist_to_wheels`, keeping its turn radius.
    """
    if not (math.isfinite(linear_m_s) and math.isfinite(angular_rad_s)):
        return Refusal('not_finite', f'command ({linear_m_s}, {angular_rad_s}) is not finite')
    if abs(linear_m_s) > MAX_SPEED_M_S:
        return Refusal('speed', f'speed {linear_m_s:.4g} m/s exceeds {MAX_SPEED_M_S} m/s')
    if abs(angular_rad_s) > MAX_TURN_RATE_RAD_S:
        return Refusal('turn_rate', f'turn rate {angular_rad_s:.4g} rad/s exceeds '
                                    f'{MAX_TURN_RATE_RAD_S:.3f} rad/s')
    return None


def twist_to_wheels(linear_m_s: float, angular_rad_s: float,
                    max_mm_s: int = MAX_WHEEL_MM_S) -> WheelSpeeds:
    """Wheel speeds for a finite body twist, both scaled down together when one exceeds the limit.

    Scaling both wheels by the same factor keeps the ratio, hence the turn radius.
    """
    half = WHEELBASE_M / 2.0
    right = (linear_m_s + angular_rad_s * half) * 1000.0
    left = (linear_m_s - angular_rad_s * half) * 1000.0
    fastest = max(abs(left), abs(right))
    if fastest > max_mm_s:
        left, right = left * max_mm_s / fastest, right * max_mm_s / fastest
    return WheelSpeeds(int(round(left)), int(round(right)))


def quantise(speed_mm_s: float, quantum_mm_s: float) -> float:
    """The speed a wheel controller working in steps of quantum_mm_s makes (the nearest step)."""
    return quantum_mm_s * round(speed_mm_s / quantum_mm_s)


class WheelDither:
    """Alternate each wheel between the speed steps around its target, so its mean is right.

    A wheel controller that only makes multiples of `quantum_mm_s` cannot make a 5 deg/s turn
    at 0.1 m/s (wheels 90 and 110 mm/s: the steps give 85.5 and 114, a 7 deg/s turn). Fed one
    target per control tick, `next` returns a step for each wheel and carries the difference
    to the next tick (first-order sigma-delta), so over n ticks each wheel's mean speed is
    within quantum_mm_s / n of its target: within 0.5 mm/s over a 1 s decision at 15 ms ticks.
    """

    def __init__(self, quantum_mm_s: float = WHEEL_QUANTUM_MM_S,
                 max_mm_s: int = MAX_WHEEL_MM_S) -> None:
        self.quantum_mm_s = quantum_mm_s
        self.max_mm_s = max_mm_s
        self._error = [0.0, 0.0]

    def reset(self) -> None:
        """Forget the carried error (after a stop)."""
        self._error = [0.0, 0.0]

    def next(self, target: WheelSpeeds) -> WheelSpeeds:
        """The wheel speeds to send for this tick, each a speed step, as whole mm/s."""
        q = self.quantum_mm_s
        top = q * math.floor(self.max_mm_s / q)
        out = []
        for i, wanted in enumerate(target):
            step = max(-top, min(top, quantise(wanted + self._error[i], q)))
            self._error[i] += wanted - step
            out.append(int(round(step)))
        return WheelSpeeds(*out)


def encoder_delta(previous: int, current: int) -> int:
    """Counts moved between two 16-bit encoder readings, across the wrap-around."""
    delta = (current - previous) % ENCODER_MODULUS
    return delta - ENCODER_MODULUS if delta >= ENCODER_MODULUS // 2 else delta


def odom_transform(pose: Pose2D) -> Transform:
    """The `odom -> base_footprint` transform of a planar pose: the body frame in odom."""
    return Transform((pose.x_m, pose.y_m, 0.0), quaternion_from_yaw(pose.theta_rad))


def covariance_6x6(planar: Matrix3) -> list[float]:
    """A ROS 6x6 row-major covariance (x, y, z, roll, pitch, yaw) from one of (x, y, yaw)."""
    index = (0, 1, 5)
    cov = [0.0] * 36
    for k in (2, 3, 4):
        cov[7 * k] = PLANAR_VARIANCE
    for i, row in enumerate(planar):
        for j, value in enumerate(row):
            cov[6 * index[i] + index[j]] = value
    return cov


def _mul(a: Matrix3, b: Matrix3) -> Matrix3:
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3))
                 for i in range(3))


def _transpose(a: Matrix3) -> Matrix3:
    return tuple(tuple(a[j][i] for j in range(3)) for i in range(3))


def _add(a: Matrix3, b: Matrix3) -> Matrix3:
    return tuple(tuple(a[i][j] + b[i][j] for j in range(3)) for i in range(3))


class Odometry:
    """Integrate the pose from successive left and right encoder readings, with its error.

    Velocities are averaged over the last `velocity_window_s`, so the jitter between when a
    reading was taken and when it is read (up to a poll period) hardly shows in them.

    The error model is the usual one for differential-drive odometry (R. Siegwart and
    I. Nourbakhsh, Introduction to Autonomous Mobile Robots, section 5.2.4): each wheel's
    measured travel d has an independent error of variance `wheel_variance_m2_per_m * |d|`,
    propagated through the pose update's Jacobians, so the pose covariance grows with the
    distance driven. The velocities' variances are that of the travel over the window plus
    the encoders' resolution (one count, uniformly distributed, at each end of the window).
    """

    def __init__(self, velocity_window_s: float = 0.2,
                 wheel_variance_m2_per_m: float = WHEEL_VARIANCE_M2_PER_M) -> None:
        self.pose = Pose2D(0.0, 0.0, 0.0)
        self.covariance: Matrix3 = ZERO3
        self.velocity_window_s = velocity_window_s
        self.wheel_variance_m2_per_m = wheel_variance_m2_per_m
        self._last: tuple[int, int] | None = None
        self._travel = (0.0, 0.0)
        self._history: collections.deque[tuple[float, float, float]] = collections.deque()

    def update(self, left_counts: int, right_counts: int, time_s: float) -> OdometryStep:
        """Advance the pose by one encoder reading taken at time_s."""
        if self._last is not None:
            d_left = encoder_delta(self._last[0], left_counts) * METRES_PER_COUNT
            d_right = encoder_delta(self._last[1], right_counts) * METRES_PER_COUNT
            self._advance(d_left, d_right)
            self._travel = (self._travel[0] + d_left, self._travel[1] + d_right)
        self._last = (left_counts, right_counts)
        history = self._history
        history.append((time_s, *self._travel))
        while len(history) > 2 and time_s - history[1][0] >= self.velocity_window_s:
            history.popleft()
        then, left_then, right_then = history[0]
        dt = time_s - then
        if dt <= 0.0:
            return OdometryStep(self.pose, 0.0, 0.0, self.covariance)
        d_left, d_right = self._travel[0] - left_then, self._travel[1] - right_then
        resolution = METRES_PER_COUNT ** 2 / 6.0
        wheel_variance = (self.wheel_variance_m2_per_m * (abs(d_left) + abs(d_right))
                          + 2.0 * resolution)
        return OdometryStep(
            self.pose, (d_left + d_right) / 2.0 / dt, (d_right - d_left) / WHEELBASE_M / dt,
            self.covariance, wheel_variance / 4.0 / dt ** 2,
            wheel_variance / WHEELBASE_M ** 2 / dt ** 2)

    def _advance(self, d_left: float, d_right: float) -> None:
        d_centre = (d_left + d_right) / 2.0
        d_theta = (d_right - d_left) / WHEELBASE_M
        x, y, theta = self.pose
        mid = theta + d_theta / 2.0
        cos_mid, sin_mid = math.cos(mid), math.sin(mid)
        heading = math.atan2(math.sin(theta + d_theta), math.cos(theta + d_theta))
        self.pose = Pose2D(x + d_centre * cos_mid, y + d_centre * sin_mid, heading)
        # Jacobians of the update by the pose and by the two wheels' travels (right, left; a zero
        # third column makes it 3x3 like the rest).
        f_pose = ((1.0, 0.0, -d_centre * sin_mid), (0.0, 1.0, d_centre * cos_mid),
                  (0.0, 0.0, 1.0))
        k = d_centre / (2.0 * WHEELBASE_M)
        f_wheels = ((0.5 * cos_mid - k * sin_mid, 0.5 * cos_mid + k * sin_mid, 0.0),
                    (0.5 * sin_mid + k * cos_mid, 0.5 * sin_mid - k * cos_mid, 0.0),
                    (1.0 / WHEELBASE_M, -1.0 / WHEELBASE_M, 0.0))
        var = self.wheel_variance_m2_per_m
        wheel_cov = ((var * abs(d_right), 0.0, 0.0), (0.0, var * abs(d_left), 0.0),
                     (0.0, 0.0, 0.0))
        self.covariance = _add(_mul(_mul(f_pose, self.covariance), _transpose(f_pose)),
                               _mul(_mul(f_wheels, wheel_cov), _transpose(f_wheels)))
