"""Differential-drive kinematics of the Roomba: Twist to wheel speeds, encoders to odometry.

Signs follow REP-103: x forward, angular z counter-clockwise (a left turn) positive, which is
also the Open Interface's convention.
"""

from __future__ import annotations

import collections
import math
from typing import NamedTuple

WHEELBASE_M = 0.235
"""Distance between the wheels."""

WHEEL_DIAMETER_M = 0.072
COUNTS_PER_REV = 508.8
"""Encoder counts per wheel revolution."""

METRES_PER_COUNT = math.pi * WHEEL_DIAMETER_M / COUNTS_PER_REV
MAX_WHEEL_MM_S = 500
ENCODER_MODULUS = 1 << 16


class WheelSpeeds(NamedTuple):
    """Wheel velocities in mm/s, as Drive Direct takes them."""

    left_mm_s: int
    right_mm_s: int


class Pose2D(NamedTuple):
    """A planar pose in the odometry frame."""

    x_m: float
    y_m: float
    theta_rad: float


class OdometryStep(NamedTuple):
    """The pose after an encoder reading and the body velocities over the step."""

    pose: Pose2D
    linear_m_s: float
    angular_rad_s: float


def twist_to_wheels(linear_m_s: float, angular_rad_s: float,
                    max_mm_s: int = MAX_WHEEL_MM_S) -> WheelSpeeds:
    """Wheel speeds for a body twist, both scaled down together when one exceeds the limit.

    Scaling both wheels by the same factor keeps the ratio, hence the turn radius.
    """
    half = WHEELBASE_M / 2.0
    right = (linear_m_s + angular_rad_s * half) * 1000.0
    left = (linear_m_s - angular_rad_s * half) * 1000.0
    fastest = max(abs(left), abs(right))
    if fastest > max_mm_s:
        left, right = left * max_mm_s / fastest, right * max_mm_s / fastest
    return WheelSpeeds(int(round(left)), int(round(right)))


def encoder_delta(previous: int, current: int) -> int:
    """Counts moved between two 16-bit encoder readings, across the wrap-around."""
    delta = (current - previous) % ENCODER_MODULUS
    return delta - ENCODER_MODULUS if delta >= ENCODER_MODULUS // 2 else delta


class Odometry:
    """Integrate the pose from successive left and right encoder readings.

    Velocities are averaged over the last `velocity_window_s`, so the jitter between when a
    reading was taken and when it is read (up to a poll period) hardly shows in them.
    """

    def __init__(self, velocity_window_s: float = 0.2) -> None:
        self.pose = Pose2D(0.0, 0.0, 0.0)
        self.velocity_window_s = velocity_window_s
        self._last: tuple[int, int] | None = None
        self._travel = (0.0, 0.0)
        self._history: collections.deque[tuple[float, float, float]] = collections.deque()

    def update(self, left_counts: int, right_counts: int, time_s: float) -> OdometryStep:
        """Advance the pose by one encoder reading taken at time_s."""
        if self._last is not None:
            d_left = encoder_delta(self._last[0], left_counts) * METRES_PER_COUNT
            d_right = encoder_delta(self._last[1], right_counts) * METRES_PER_COUNT
            d_centre = (d_left + d_right) / 2.0
            d_theta = (d_right - d_left) / WHEELBASE_M
            x, y, theta = self.pose
            mid = theta + d_theta / 2.0
            heading = math.atan2(math.sin(theta + d_theta), math.cos(theta + d_theta))
            self.pose = Pose2D(x + d_centre * math.cos(mid), y + d_centre * math.sin(mid),
                               heading)
            self._travel = (self._travel[0] + d_centre, self._travel[1] + d_theta)
        self._last = (left_counts, right_counts)
        history = self._history
        history.append((time_s, *self._travel))
        while len(history) > 2 and time_s - history[1][0] >= self.velocity_window_s:
            history.popleft()
        then, distance, turn = history[0]
        dt = time_s - then
        if dt <= 0.0:
            return OdometryStep(self.pose, 0.0, 0.0)
        return OdometryStep(self.pose, (self._travel[0] - distance) / dt,
                            (self._travel[1] - turn) / dt)
