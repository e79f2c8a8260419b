"""The robot's path seen from above, reconstructed from what the graph publishes.

An observation (alpha, distance) places the square relative to the robot, but says nothing of
the direction the wall faces: the square is a point target (Table IV's state has no third
coordinate). So the view from above is drawn in the *square's frame as the robot can know it*:
the square at the origin and the x axis through the robot's position at the trial's first
observation. The robot's heading in that frame is its heading at that moment (pi - alpha there,
since it sees the square at bearing alpha) plus everything it turned since, which comes from
odometry's yaw where there is odometry, else from the commanded turn rates integrated over
time. Each later observation then places the robot exactly at its distance from the square:

    phi = heading + alpha - pi      (the direction from the square to the robot)
    position = distance * (cos phi, sin phi)

so the path's distances to the square are the observations' own, and only its bearing around
the square drifts as far as the turn integration does (dock_sim draws each decision's turn rate
with 10% noise). In dock_sim's world, where the wall's normal is +x, this frame is the world's
rotated about the square by the start's angle.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

__all__ = ['PathTracker', 'Pose2D']


class Pose2D(NamedTuple):
    """The robot's pose in the frame above: position (metres) and heading (radians)."""

    x: float
    y: float
    heading: float


@dataclasses.dataclass
class _Turns:
    """The heading turned so far, from yaw readings or from integrated turn rates."""

    turned: float = 0.0
    rate: float = 0.0
    rate_t: float | None = None
    yaw0: float | None = None

    def advance(self, t: float) -> None:
        if self.rate_t is not None and t > self.rate_t:
            self.turned += self.rate * (t - self.rate_t)
        self.rate_t = t if self.rate_t is None else max(self.rate_t, t)


class PathTracker:
    """Follow one trial at a time and keep the robot's path in the square's frame."""

    def __init__(self) -> None:
        self.path: list[Pose2D] = []
        self._turns = _Turns()
        self._heading0: float | None = None
        self._yaw: float | None = None

    def start_trial(self) -> None:
        """Forget the last trial's path; the next observation anchors the new one."""
        self.path = []
        self._heading0 = None
        self._turns = _Turns(rate=self._turns.rate, rate_t=self._turns.rate_t)

    def on_turn_rate(self, t: float, turn_rate: float) -> None:
        """A commanded turn rate (rad/s, positive to the left) from time t on."""
        self._turns.advance(t)
        self._turns.rate = turn_rate

    def on_yaw(self, yaw: float) -> None:
        """An odometry heading (radians): used instead of the turn rates once it arrives."""
        self._yaw = yaw

    def turned(self, t: float) -> float:
        """How far the robot turned since the trial's anchor (radians), as known at t."""
        if self._yaw is not None:
            if self._turns.yaw0 is None:
                self._turns.yaw0 = self._yaw
            return _wrap(self._yaw - self._turns.yaw0)
        self._turns.advance(t)
        return self._turns.turned

    def on_observation(self, t: float, alpha: float, distance: float) -> Pose2D | None:
        """Place the robot from an observation at time t; return its pose (None if unusable)."""
        if not (math.isfinite(alpha) and math.isfinite(distance)) or distance < 0.0:
            return None
        if self._heading0 is None:
            self._turns.advance(t)
            self._turns.turned = 0.0
            self._turns.yaw0 = self._yaw
            self._heading0 = math.pi - alpha
        heading = _wrap(self._heading0 + self.turned(t))
        phi = heading + alpha - math.pi
        pose = Pose2D(distance * math.cos(phi), distance * math.sin(phi), heading)
        self.path.append(pose)
        return pose


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))
