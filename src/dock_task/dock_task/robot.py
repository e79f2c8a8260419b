"""The robot's geometry: the one place where the body, the wheels and the camera are measured.

A Roomba 500/600 (or a Create 2) with the camera on top, looking forward, level. The wheel
figures are the iRobot Create 2 Open Interface specification's.
"""

from __future__ import annotations

import dataclasses

__all__ = ['ROBOT', 'RobotGeometry']


@dataclasses.dataclass(frozen=True)
class RobotGeometry:
    """Where the robot's parts are, in its base frame (x forward, z up, origin at its centre)."""

    body_radius_m: float = 0.17
    """Radius of the round body: how close the centre can come to a wall."""
    wheelbase_m: float = 0.235
    """Distance between the wheels (Open Interface specification)."""
    wheel_diameter_m: float = 0.072
    """Wheel diameter (Open Interface specification)."""
    camera_forward_m: float = 0.10
    """How far ahead of the robot's centre the camera sits."""
    camera_height_m: float = 0.25
    """How high above the floor the camera sits."""


ROBOT = RobotGeometry()
"""The robot this project drives and simulates."""
