"""Planar rotations as ROS messages carry them: a yaw about z as a unit quaternion (x, y, z, w).

No rclpy here: the driver's kinematics and the simulator's message conversions both use it.
"""

from __future__ import annotations

import math

__all__ = ['quaternion_from_yaw', 'yaw_from_quaternion']


def quaternion_from_yaw(yaw_rad: float) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of a rotation by yaw_rad about z."""
    return (0.0, 0.0, math.sin(yaw_rad / 2.0), math.cos(yaw_rad / 2.0))


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The rotation about z of a quaternion (x, y, z, w), in (-pi, pi]."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
