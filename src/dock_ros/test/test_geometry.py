"""The yaw <-> quaternion conversions every node uses."""

from __future__ import annotations

import math

import pytest

from dock_ros.geometry import quaternion_from_yaw, yaw_from_quaternion


@pytest.mark.parametrize('yaw', [0.0, 0.3, -1.2, math.pi / 2, 3.1, -3.1])
def test_quaternion_from_yaw_round_trips(yaw: float) -> None:
    """The quaternion is a unit rotation about z that gives the yaw back."""
    x, y, z, w = quaternion_from_yaw(yaw)
    assert (x, y) == (0.0, 0.0)
    assert x * x + y * y + z * z + w * w == pytest.approx(1.0)
    assert yaw_from_quaternion(x, y, z, w) == pytest.approx(yaw)


@pytest.mark.parametrize('yaw', [0.0, 1.0, -2.5, math.pi])
def test_the_quaternion_rotates_the_x_axis_by_yaw(yaw: float) -> None:
    """The quaternion of yaw turns (1, 0, 0) into (cos yaw, sin yaw, 0)."""
    _, _, z, w = quaternion_from_yaw(yaw)
    # The first column of the rotation matrix of a z-only quaternion.
    assert (1 - 2 * z * z, 2 * z * w) == pytest.approx((math.cos(yaw), math.sin(yaw)))
