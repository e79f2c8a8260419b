"""The simulated robot that sim_node drives: commands in, continuous motion out.

`CommandGate` is the robot's safety at its input: a command that is not a finite number or
exceeds what a Roomba can do is refused (and treated as no command), and without a fresh valid
command the last one is kept for at most a timeout, then the robot stops. Reverse (a negative
speed) is a valid command. `SimRobot` moves along exact arcs for whatever speed and turn rate it
is given, with the world's actuation noise drawn once per new command.

With `wall=True` the wall the square hangs on (the plane x = 0) is solid: the round body
(`dock_task.robot.ROBOT.body_radius_m`) stops where it touches it, `bumper` is true while it
touches, and, as a Roomba in Safe mode stops its wheels on a bump, the robot stays stopped
until a command that moves it away from the wall arrives.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from dock_sim.world import arc_poses, BatchDockEnv, state_of, WorldConfig
from dock_task.robot import ROBOT

__all__ = ['CommandGate', 'SimRobot']


@dataclasses.dataclass
class CommandGate:
    """Validate velocity commands and time out stale ones."""

    max_speed_m_s: float = 0.5
    """Largest forward speed accepted (the Roomba's limit)."""
    max_turn_rate_rad_s: float = 4.25
    """Largest turn rate accepted (both wheels at 0.5 m/s over a 0.235 m wheelbase)."""
    timeout_s: float = 0.5
    """A command is obeyed for this long after it arrived, then the robot stops."""
    _command: tuple[float, float] = (0.0, 0.0)
    _received_s: float = -math.inf

    def offer(self, speed: float, turn_rate: float, now_s: float) -> tuple[str, str] | None:
        """Take a command at time now_s; return (kind, reason) if refused, None if accepted."""
        if not (math.isfinite(speed) and math.isfinite(turn_rate)):
            return 'not_finite', f'command ({speed}, {turn_rate}) is not finite'
        if abs(speed) > self.max_speed_m_s:
            return 'speed', f'speed {speed:.3f} m/s exceeds {self.max_speed_m_s} m/s'
        if abs(turn_rate) > self.max_turn_rate_rad_s:
            return 'turn_rate', (f'turn rate {turn_rate:.3f} rad/s exceeds '
                                 f'{self.max_turn_rate_rad_s} rad/s')
        self._command = (speed, turn_rate)
        self._received_s = now_s
        return None

    def command(self, now_s: float) -> tuple[float, float]:
        """The (speed, turn rate) to apply at now_s: the last valid command, or a stop."""
        if now_s - self._received_s > self.timeout_s:
            return 0.0, 0.0
        return self._command


_CONTACT_M = 1e-4
"""Within this of the wall the body counts as touching it."""


class SimRobot:
    """A unicycle in the docking world, integrated in closed form."""

    def __init__(self, config: WorldConfig | None = None,
                 rng: np.random.Generator | None = None, wall: bool = False,
                 body_radius_m: float = ROBOT.body_radius_m) -> None:
        self.config = config or WorldConfig()
        self.rng = rng if rng is not None else np.random.default_rng()
        self.wall = wall
        """The wall is solid to the body (reset:=drive), not only scenery for the camera."""
        self.body_radius_m = body_radius_m
        self._starts = BatchDockEnv(1, self.config, self.rng)
        self.pose = np.zeros(3)
        self._command = (0.0, 0.0)
        self._noisy = (0.0, 0.0)
        self._stalled = False
        self._velocity = (0.0, 0.0)
        self.reset()

    @property
    def bumper(self) -> bool:
        """True while the body touches the wall (always False without a solid wall)."""
        return self.wall and bool(self.pose[0] <= self.body_radius_m + _CONTACT_M)

    @property
    def velocity(self) -> tuple[float, float]:
        """(speed m/s, turn rate rad/s) of the last drive(), actuation noise included."""
        return self._velocity

    def reset(self, pose: np.ndarray | None = None) -> np.ndarray:
        """Put the robot at pose, or at a random start of the world's start distribution."""
        self.pose = self._starts.sample_poses(1)[:, 0] if pose is None else np.array(
            pose, dtype=float)
        self._stalled = False
        return self.pose.copy()

    def state(self) -> tuple[float, float]:
        """True (alpha, distance) of the square from the robot."""
        alpha, distance = state_of(*self.pose)
        return float(alpha), float(distance)

    def drive(self, speed: float, turn_rate: float, dt: float) -> np.ndarray:
        """Drive for dt seconds at the given command; return the new pose.

        Against a solid wall the robot stops where its body touches it and stays stopped
        (whatever it is told) until a command moving it away from the wall.
        """
        if self._stalled:
            if speed * math.cos(self.pose[2]) <= 0:
                self._velocity = (0.0, 0.0)
                return self.pose.copy()
            self._stalled = False
        if (speed, turn_rate) != self._command:
            c = self.config
            speed_noise, turn_noise = self.rng.standard_normal(2)
            self._command = (speed, turn_rate)
            self._noisy = (speed * (1 + c.speed_noise * speed_noise),
                           turn_rate * (1 + c.turn_noise * turn_noise))
        pose = np.array(arc_poses(*self.pose, *self._noisy, dt))
        self._velocity = self._noisy
        if self.wall and pose[0] < self.body_radius_m:
            pose = self._contact(dt)
            self._stalled = True
            self._velocity = (0.0, 0.0)
        self.pose = pose
        return self.pose.copy()

    def _contact(self, dt: float) -> np.ndarray:
        """The pose on this arc where the body first touches the wall (bisection in time)."""
        low, high = 0.0, dt
        for _ in range(30):
            mid = (low + high) / 2
            if arc_poses(*self.pose, *self._noisy, mid)[0] < self.body_radius_m:
                high = mid
            else:
                low = mid
        pose = np.array(arc_poses(*self.pose, *self._noisy, low))
        pose[0] = max(pose[0], self.body_radius_m)
        return pose
