"""Driving to a new start after a trial, so a session runs with nobody touching the robot.

`DriveReset` is told, every command tick, what the robot perceives (the square's bearing alpha
and distance), its odometry where there is any, and any active hazard; it answers with the
command to send. After `begin()` it:

1. backs off: reverses `reverse_m` straight away from the square (near the square a camera may
   not see all of it, and reversing keeps a bearing small: alpha' = -|v| sin(alpha) / d);
2. searches, if the square is not in view, with the paper's search (Section V.B): turn in
   place by one 10 degree step, hold still one control period to look, again;
3. draws a target (distance, bearing) from the start distribution and servos to it from
   perception: it faces the square and drives along the line of sight to the target distance
   (forward or in reverse), then turns in place to the target bearing (a turn about the
   robot's centre changes the bearing and nothing else);
4. is done once the target has held within tolerance for `settle_s`, stopped, square in view.

Between observations the square's position is carried in the robot's frame by dead reckoning:
from the odometry when there is some, else from the commands sent. The estimate is what keeps
the robot inside the state space (it never reverses beyond `distance_limit_m` less
`distance_margin_m`) and chooses the search's direction; the observations correct it.

Safe by construction: a cliff or a wheel drop fails the reset at once (stopped); a bump backs
off `bump_reverse_m` and retries with a new target; an attempt that does not reach its target
within `attempt_timeout_s` is retried; after `max_attempts` the reset fails, stopped, saying
why. A full turn of search without a sighting fails it at once: with the square nowhere in
view there is no safe way to drive.

Only the start's distance and bearing are controlled: the position angle from the wall's
normal is not observable from (alpha, distance), and backing off along the line of sight
keeps it where the trial left it.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import NamedTuple, Protocol

import numpy as np

from dock_task.starts import StartDistribution
from dock_task.task import Outcome

__all__ = ['DriveReset', 'ResetConfig', 'ResetStatus', 'ResetTask']

HAZARDS = ('bumper', 'cliff', 'wheel_drop')
"""The hazards step() knows; a bump is retried, the others end the reset at once."""


class ResetTask(Protocol):
    """What DriveReset needs of the task: Table IV's bound, the control period, the search."""

    distance_limit_m: float
    goal_distance_m: float
    control_period_s: float
    search_step_deg: float
    search_turn_rate_deg_s: float


@dataclasses.dataclass(frozen=True)
class ResetConfig:
    """How the robot drives itself to a new start."""

    reverse_m: float = 0.3
    """Back off this far, straight away from the square, when a reset begins."""
    reverse_speed_m_s: float = 0.1
    """Speed of the back-offs (after a trial, after a bump)."""
    drive_speed_m_s: float = 0.2
    """Largest speed while servoing to the target distance, forward or in reverse."""
    turn_rate_deg_s: float = 30.0
    """Largest turn rate while servoing (in place)."""
    distance_gain: float = 1.0
    """Speed per metre of distance error (1/s)."""
    alpha_gain: float = 1.5
    """Turn rate per radian of bearing error (1/s)."""
    drive_alpha_deg: float = 8.0
    """Drive along the line of sight only while the square is within this of straight ahead."""
    distance_tolerance_m: float = 0.05
    """A start is reached when its distance is within this of the target's."""
    alpha_tolerance_deg: float = 2.0
    """... and its bearing within this of the target's."""
    settle_s: float = 0.5
    """... both held this long with the robot stopped."""
    aim: float = 0.25
    """The servo aims within this fraction of the tolerances (so reached starts are not
    pulled toward where the robot came from by a tolerance's width)."""
    min_speed_m_s: float = 0.02
    """Slowest servo speed outside the aim (a proportional servo alone would creep)."""
    min_turn_rate_deg_s: float = 2.0
    """Slowest servo turn rate outside the aim."""
    smoothing: float = 0.3
    """Weight of a new observation in the dead-reckoned estimate of the square (1: no filter)."""
    distance_margin_m: float = 0.25
    """Targets and reversing stay this far inside the state space's distance limit."""
    view_alpha_deg: float = 80.0
    """Targets' bearings are drawn within this: the camera must see the square there."""
    bump_reverse_m: float = 0.15
    """After a bump, back off this far before the next attempt."""
    max_attempts: int = 3
    """Attempts (a bump or a timeout ends one) before the reset gives up."""
    attempt_timeout_s: float = 90.0
    """An attempt that has not reached its start after this long is given up."""

    def __post_init__(self) -> None:
        for name in ('reverse_speed_m_s', 'drive_speed_m_s', 'turn_rate_deg_s',
                     'distance_gain', 'alpha_gain', 'drive_alpha_deg', 'distance_tolerance_m',
                     'alpha_tolerance_deg', 'aim', 'min_speed_m_s', 'min_turn_rate_deg_s',
                     'smoothing', 'view_alpha_deg', 'attempt_timeout_s'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value}')
        for name in ('reverse_m', 'settle_s', 'distance_margin_m', 'bump_reverse_m'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be a number >= 0, got {value}')
        for name in ('smoothing', 'aim'):
            if getattr(self, name) > 1:
                raise ValueError(f'{name} must be in (0, 1], got {getattr(self, name)}')
        if self.max_attempts < 1:
            raise ValueError(f'max_attempts must be at least 1, got {self.max_attempts}')


class ResetStatus(NamedTuple):
    """What the reset wants now."""

    command: tuple[float, float]
    """(forward speed m/s, turn rate rad/s) to send now."""
    done: bool
    """At a start with the square in view: the next trial may begin."""
    failed: str | None
    """Gave up (the reason, in words): stop, report RESET_FAILED."""


class _Phase(enum.Enum):
    IDLE = 'idle'
    BACK_OFF = 'back_off'
    SEARCH = 'search'
    DRIVE = 'drive'
    BEARING = 'bearing'
    DONE = 'done'
    FAILED = 'failed'


_STOP = (0.0, 0.0)


class DriveReset:
    """Bring the robot from where a trial ended to a new start drawn from a distribution."""

    def __init__(self, config: ResetConfig, task: ResetTask, starts: StartDistribution,
                 rng: np.random.Generator) -> None:
        self.config = config
        self.task = task
        self.starts = starts
        self.rng = rng
        self._limit_m = task.distance_limit_m - config.distance_margin_m
        low, high = starts.start_distance_m
        if not task.goal_distance_m < low <= self._limit_m:
            raise ValueError(f'start distances from {low} m cannot be reached within '
                             f'{self._limit_m:g} m (distance_limit_m less distance_margin_m)')
        self._phase = _Phase.IDLE
        self._failed: str | None = None
        self.target: tuple[float, float] | None = None
        """The (distance, alpha) being driven to: the start this reset places the robot at."""
        self.attempts = 0
        """Attempts begun by the current reset."""
        self._square: tuple[float, float] | None = None
        self._t: float | None = None
        self._odom: tuple[float, float, float] | None = None
        self._command = _STOP
        self._attempt_t = 0.0
        self._travel_m = 0.0
        self._back_off_m = 0.0
        self._back_off_always = False
        self._search_t = 0.0
        self._search_sign = 1.0
        self._settled_t: float | None = None
        self._fresh_t = 0.0

    @property
    def phase(self) -> str:
        """What the reset is doing: idle, back_off, search, drive, bearing, done or failed."""
        return self._phase.value

    @property
    def estimate(self) -> tuple[float, float] | None:
        """The (distance, alpha) of the square as the reset believes it, or None if unknown."""
        if self._square is None:
            return None
        sx, sy = self._square
        return math.hypot(sx, sy), math.atan2(sy, sx)

    def begin(self, t: float, outcome: Outcome) -> None:
        """A trial just ended at t with outcome: start bringing the robot to a new start."""
        self._failed = None
        self.attempts = 0
        self._t, self._fresh_t = t, t
        self._command = _STOP
        if outcome in (Outcome.DOCKED, Outcome.MISSED):
            # The trial ended on arriving at the goal distance, the square about ahead.
            self._square = (self.task.goal_distance_m, 0.0)
        self._new_attempt(t)
        self._start_back_off(self.config.reverse_m)

    def step(self, t: float, obs: tuple[bool, float, float] | None,
             odom: tuple[float, float, float] | None, hazard: str | None) -> ResetStatus:
        """Say what to do now; called every command tick (10 Hz).

        obs is the newest fresh observation (visible, alpha, distance) or None if stale; odom
        the newest odometry pose (x, y, yaw) or None where there is none; hazard the name of
        an active hazard ('bumper', 'cliff', 'wheel_drop') or None.
        """
        self._dead_reckon(t, odom)
        if self._phase in (_Phase.IDLE, _Phase.DONE, _Phase.FAILED):
            return self._status(_STOP)
        if hazard is not None:
            if hazard not in HAZARDS:
                return self._fail(f'unknown hazard {hazard!r} (known: {", ".join(HAZARDS)})')
            if hazard != 'bumper':
                return self._fail(f'{hazard.replace("_", " ")} during the reset')
            if self._phase != _Phase.BACK_OFF or self._command[0] >= 0:
                return self._bumped(t)
        visible = obs is not None and bool(obs[0])
        if obs is not None:
            self._fresh_t = t
            if visible:
                self._see(float(obs[1]), float(obs[2]))
        if t - self._attempt_t > self.config.attempt_timeout_s:
            stale = t - self._fresh_t
            why = (f'no fresh observation for {stale:.1f} s' if stale > 1.0 else
                   f'start {self._describe_target()} not reached')
            if not self._next_attempt(t, f'{why} within {self.config.attempt_timeout_s:g} s'):
                return self._status(_STOP)
        if obs is None:
            return self._status(_STOP)
        if self._phase == _Phase.BACK_OFF:
            return self._status(self._back_off_command(t, visible))
        if not visible:
            if self._phase != _Phase.SEARCH:
                self._start_search(t)
            return self._status(self._search_command(t))
        if self._phase == _Phase.SEARCH:
            self._phase = _Phase.DRIVE
        return self._status(self._servo_command(t))

    # -- phases ----------------------------------------------------------------------------

    def _new_attempt(self, t: float) -> None:
        self.attempts += 1
        self._attempt_t = t
        self._settled_t = None
        self.target = self._draw_target()

    def _next_attempt(self, t: float, why: str) -> bool:
        """End the attempt; False (and failed) when none is left."""
        if self.attempts >= self.config.max_attempts:
            self._fail(f'gave up after {self.attempts} attempts: {why}')
            return False
        self._new_attempt(t)
        self._phase = _Phase.DRIVE
        return True

    def _bumped(self, t: float) -> ResetStatus:
        if not self._next_attempt(t, 'bumped into something'):
            return self._status(_STOP)
        self._start_back_off(self.config.bump_reverse_m, always=True)
        return self._status(self._back_off_command(t, False))

    def _start_back_off(self, distance_m: float, always: bool = False) -> None:
        self._phase = _Phase.BACK_OFF
        self._travel_m = 0.0
        self._back_off_m = distance_m
        self._back_off_always = always

    def _back_off_command(self, t: float, visible: bool) -> tuple[float, float]:
        """Reverse straight while it is known to be safe (or after a bump); then go on."""
        estimate = self.estimate
        safe = self._back_off_always if estimate is None else estimate[0] < self._limit_m
        if self._travel_m < self._back_off_m and safe:
            return -self.config.reverse_speed_m_s, 0.0
        if visible:
            self._phase = _Phase.DRIVE
        else:
            self._start_search(t)
        return _STOP

    def _start_search(self, t: float) -> None:
        self._phase = _Phase.SEARCH
        self._search_t = t
        estimate = self.estimate
        self._search_sign = -1.0 if estimate is not None and estimate[1] < 0 else 1.0

    def _search_command(self, t: float) -> tuple[float, float]:
        """Section V.B: turn one 10 degree step, hold still a control period to look, again."""
        task = self.task
        turn_s = task.search_step_deg / task.search_turn_rate_deg_s
        cycle_s = turn_s + task.control_period_s
        steps = int((t - self._search_t) // cycle_s)
        if steps * task.search_step_deg >= 360.0 + task.search_step_deg:
            self._fail(f'the square was not seen in a full turn of {steps} search steps of '
                       f'{task.search_step_deg:g} deg')
            return _STOP
        if (t - self._search_t) - steps * cycle_s < turn_s:
            return 0.0, self._search_sign * math.radians(task.search_turn_rate_deg_s)
        return _STOP

    def _servo_command(self, t: float) -> tuple[float, float]:
        """Face the square and drive to the target distance, then turn to the target bearing."""
        c = self.config
        distance, alpha = self.estimate
        target_d, target_alpha = self.target
        error_d = distance - target_d
        if self._phase == _Phase.BEARING and abs(error_d) > 2 * c.distance_tolerance_m:
            self._phase = _Phase.DRIVE
        if self._phase == _Phase.DRIVE and abs(error_d) <= c.aim * c.distance_tolerance_m:
            self._phase = _Phase.BEARING
        max_turn = math.radians(c.turn_rate_deg_s)
        if self._phase == _Phase.DRIVE:
            self._settled_t = None
            turn = _clip(c.alpha_gain * alpha, max_turn)
            speed = 0.0
            if abs(alpha) <= math.radians(c.drive_alpha_deg):
                speed = _servo(c.distance_gain * error_d, c.min_speed_m_s, c.drive_speed_m_s)
                if speed < 0 and distance >= self._limit_m:
                    speed = 0.0
            return speed, turn
        error_alpha = alpha - target_alpha
        tolerance = math.radians(c.alpha_tolerance_deg)
        if abs(error_alpha) > c.aim * tolerance and (
                self._settled_t is None or abs(error_alpha) > tolerance):
            self._settled_t = None
            return 0.0, _servo(c.alpha_gain * error_alpha, math.radians(c.min_turn_rate_deg_s),
                               max_turn)
        if abs(error_d) <= c.distance_tolerance_m:
            if self._settled_t is None:
                self._settled_t = t
            if t - self._settled_t >= c.settle_s:
                self._phase = _Phase.DONE
        return _STOP

    def _fail(self, reason: str) -> ResetStatus:
        self._phase = _Phase.FAILED
        self._failed = reason
        return self._status(_STOP)

    def _status(self, command: tuple[float, float]) -> ResetStatus:
        if self._phase in (_Phase.DONE, _Phase.FAILED):
            command = _STOP
        self._command = command
        return ResetStatus(command, self._phase == _Phase.DONE, self._failed)

    # -- the square's estimate -------------------------------------------------------------

    def _draw_target(self) -> tuple[float, float]:
        """A start's (distance, alpha) from the distribution, within the limits set."""
        s, c = self.starts, self.config
        low, high = s.start_distance_m
        distance = float(self.rng.uniform(low, min(high, self._limit_m)))
        bound = math.radians(min(s.start_alpha_deg, c.view_alpha_deg))
        return distance, float(self.rng.uniform(-bound, bound))

    def _describe_target(self) -> str:
        distance, alpha = self.target
        return f'({distance:.2f} m, {math.degrees(alpha):.1f} deg)'

    def _see(self, alpha: float, distance: float) -> None:
        """Blend an observation into the estimate of where the square is."""
        ox, oy = distance * math.cos(alpha), distance * math.sin(alpha)
        if self._square is None:
            self._square = (ox, oy)
            return
        w = self.config.smoothing
        sx, sy = self._square
        self._square = (sx + w * (ox - sx), sy + w * (oy - sy))

    def _dead_reckon(self, t: float, odom: tuple[float, float, float] | None) -> None:
        """Carry the square's position in the robot's frame over the motion since the last tick.

        With odometry the motion is its change; without, the last command's arc.
        """
        last_t, last_odom = self._t, self._odom
        self._t, self._odom = t, odom
        if self._square is None or last_t is None:
            return
        if odom is not None and last_odom is not None:
            c, s = math.cos(last_odom[2]), math.sin(last_odom[2])
            wx, wy = odom[0] - last_odom[0], odom[1] - last_odom[1]
            dx, dy, dtheta = c * wx + s * wy, -s * wx + c * wy, odom[2] - last_odom[2]
        else:
            speed, turn = self._command
            dt = max(0.0, t - last_t)
            half = turn * dt / 2
            chord = speed * dt * (math.sin(half) / half if half else 1.0)
            dx, dy, dtheta = chord * math.cos(half), chord * math.sin(half), 2 * half
        self._travel_m += math.hypot(dx, dy)
        sx, sy = self._square[0] - dx, self._square[1] - dy
        c, s = math.cos(dtheta), math.sin(dtheta)
        self._square = (c * sx + s * sy, -s * sx + c * sy)


def _clip(value: float, bound: float) -> float:
    return max(-bound, min(bound, value))


def _servo(value: float, slowest: float, fastest: float) -> float:
    """Clip value to +-fastest, keeping at least slowest in magnitude."""
    return math.copysign(min(max(abs(value), slowest), fastest), value)
