"""Driving to a new start after a trial, so a session runs with nobody touching the robot.

`DriveReset` is told, every command tick, what the robot perceives (the square's bearing alpha
and distance), its odometry where there is any, and any active hazard; it answers with the
command to send. After `begin()` it:

1. backs off: reverses `reverse_m` straight away from the square (near the square a camera may
   not see all of it, and reversing keeps a bearing small: alpha' = -|v| sin(alpha) / d);
2. searches, if the square is not in view, with the paper's search (Section V.B): turn in
   place by one 10 degree step, hold still one control period to look, again;
3. with odometry, drives to the target's position: a point at the target distance and
   position angle from the square, reached by odometry (turn toward it, drive straight; the
   straight line between two points of the state space stays in it, and off the wall);
4. servos to the target (distance, bearing) from perception: it faces the square and drives
   along the line of sight to the target distance (forward or in reverse), then turns in place
   to the target bearing (a turn about the robot's centre changes the bearing and nothing
   else);
5. is done once the target has held within tolerance for `settle_s`, stopped, square in view.

Between observations the square's position is carried in the robot's frame by dead reckoning:
from the odometry when there is some, else from the commands sent. The estimate is what keeps
the robot inside the state space (it never reverses beyond `distance_limit_m` less
`distance_margin_m`) and chooses the search's direction; the observations correct it.

Safe by construction: a cliff or a wheel drop fails the reset at once (stopped); a bump backs
off `bump_reverse_m` and retries with a new target; an attempt that does not reach its target
within `attempt_timeout_s` is retried; after `max_attempts` the reset fails, stopped, saying
why. A full turn of search without a sighting fails it at once: with the square nowhere in
view there is no safe way to drive.

The target is drawn from the start distribution: distance, bearing and position angle from
the wall's normal. The position angle is not observable from (alpha, distance). With odometry
the wall's normal is estimated: first as the direction from the square to the robot at the
session's first sighting (a session starts with the robot in front of the square: the first
trial's start, which OnlineTrials hands over with `locate`, else the first reset's), then from
every bump: a round body touching the wall puts its centre `body_radius_m` from the wall's
line through the square, which leaves two candidate normals (from a bump while driving
forward: a round body turning in place cannot bump a wall). A candidate is kept only if the
robot was heading into that wall within `bump_incidence_deg` of square on (its bumper is at the
front) and every place the robot has been (where each reset began) is in front of it; of two
kept, the one nearer the estimate so far. The estimate is the mean of the last bumps' normals.
Targets' position angles are measured from the estimate. Without odometry only distance and
bearing are controlled, and backing off along the line of sight keeps the position angle where
the trial left it.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import NamedTuple, Protocol

import numpy as np

from dock_task.robot import ROBOT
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
    servo_turn_rate_deg_s: float = 30.0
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
    position_deg: float | None = None
    """Targets' position angles, uniform in +-this (None: the start distribution's)."""
    waypoint_tolerance_m: float = 0.05
    """With odometry, the target's position is reached within this."""
    body_radius_m: float = ROBOT.body_radius_m
    """Radius of the round body: how far from the wall its centre is at a bump."""
    bump_incidence_deg: float = 60.0
    """A bump tells the wall's normal only if the robot was heading within this of square on."""
    bump_reverse_m: float = 0.15
    """After a bump, back off this far before the next attempt."""
    max_attempts: int = 3
    """Attempts (a bump or a timeout ends one) before the reset gives up."""
    attempt_timeout_s: float = 90.0
    """An attempt that has not reached its start after this long is given up."""

    def __post_init__(self) -> None:
        for name in ('reverse_speed_m_s', 'drive_speed_m_s', 'servo_turn_rate_deg_s',
                     'distance_gain', 'alpha_gain', 'drive_alpha_deg', 'distance_tolerance_m',
                     'alpha_tolerance_deg', 'aim', 'min_speed_m_s', 'min_turn_rate_deg_s',
                     'smoothing', 'view_alpha_deg', 'attempt_timeout_s',
                     'waypoint_tolerance_m', 'body_radius_m', 'bump_incidence_deg'):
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
        if self.position_deg is not None and not (math.isfinite(self.position_deg)
                                                  and 0 <= self.position_deg < 90):
            raise ValueError(f'position_deg must be in [0, 90) or None, got {self.position_deg}')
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
    GOTO = 'goto'
    SEARCH = 'search'
    DRIVE = 'drive'
    BEARING = 'bearing'
    DONE = 'done'
    FAILED = 'failed'


_STOP = (0.0, 0.0)
_BUMP_NORMALS = 5
"""The wall's normal is the mean of this many last bumps' estimates."""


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
        self.target_position: float | None = None
        """The target's position angle from the wall's normal (radians), used with odometry."""
        self.normal: float | None = None
        """The wall's normal as odometry sees it (its yaw), estimated as the module says."""
        self._bump_normals: list[float] = []
        self._visited: list[tuple[float, float]] = []
        self._waypoint_done = False
        self._seen = False
        self._visit_pending = False
        self._first_sighting = False
        self.attempts = 0
        """Attempts begun by the current reset."""
        self.retried: str | None = None
        """Why the current attempt began (None: it is the reset's first)."""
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
        """What it does: idle, back_off, goto, search, drive, bearing, done or failed."""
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
        self.attempts, self.retried = 0, None
        self._t, self._fresh_t = t, t
        self._command = _STOP
        if outcome in (Outcome.DOCKED, Outcome.MISSED):
            # The trial ended on arriving at the goal distance, the square about ahead: where
            # it is now, so the trial's motion must not be applied to it.
            self._square = (self.task.goal_distance_m, 0.0)
            self._odom = None
        self._first_sighting = True
        self._new_attempt(t)
        self._start_back_off(self.config.reverse_m)
        self._visit_pending = True

    def step(self, t: float, obs: tuple[bool, float, float] | None,
             odom: tuple[float, float, float] | None, hazard: str | None) -> ResetStatus:
        """Say what to do now; called every command tick (10 Hz).

        obs is the newest fresh observation (visible, alpha, distance) or None if stale; odom
        the newest odometry pose (x, y, yaw) or None where there is none; hazard the name of
        an active hazard ('bumper', 'cliff', 'wheel_drop') or None.
        """
        trial_end = self._visit_pending
        self._dead_reckon(t, odom)
        if trial_end:
            # The motion carried at a reset's first step is the trial's, not the back-off's.
            self._travel_m = 0.0
        if self._phase in (_Phase.IDLE, _Phase.DONE, _Phase.FAILED):
            return self._status(_STOP)
        visible = obs is not None and bool(obs[0])
        if obs is not None:
            self._fresh_t = t
            if visible:
                self._see(float(obs[1]), float(obs[2]))
        self._locate(odom)
        if trial_end and odom is not None:
            self._visited.append((odom[0], odom[1]))
        self._visit_pending = False
        if hazard is not None:
            if hazard not in HAZARDS:
                return self._fail(f'unknown hazard {hazard!r} (known: {", ".join(HAZARDS)})')
            if hazard != 'bumper':
                return self._fail(f'{hazard.replace("_", " ")} during the reset')
            # Only driving forward bumps into a wall (the trial drove up to the first tick).
            if trial_end or self._command[0] > 0:
                self._learn_wall(odom)
            # Backing off is the answer to a bump already (a Roomba's bumper is at its front).
            if self._phase != _Phase.BACK_OFF:
                return self._bumped(t)
        if t - self._attempt_t > self.config.attempt_timeout_s:
            stale = t - self._fresh_t
            why = (f'no fresh observation for {stale:.1f} s' if stale > 1.0 else
                   f'start {self._describe_target()} not reached')
            if not self._next_attempt(t, f'{why} within {self.config.attempt_timeout_s:g} s'):
                return self._status(_STOP)
        if obs is None:
            return self._status(_STOP)
        if self._phase == _Phase.BACK_OFF:
            return self._status(self._back_off_command(t, visible, odom))
        if self._phase == _Phase.GOTO:
            command = self._goto_command(odom)
            if command is not None:
                return self._status(command)
            self._phase = _Phase.DRIVE
        if not visible:
            if self._phase != _Phase.SEARCH:
                self._start_search(t)
            return self._status(self._search_command(t))
        if self._phase == _Phase.SEARCH:
            self._phase = _Phase.DRIVE if self._waypoint(odom) is None else _Phase.GOTO
            if self._phase == _Phase.GOTO:
                return self._status(_STOP)
        return self._status(self._servo_command(t))

    # -- phases ----------------------------------------------------------------------------

    def _new_attempt(self, t: float) -> None:
        self.attempts += 1
        self._attempt_t = t
        self._settled_t = None
        self._waypoint_done = False
        self.target, self.target_position = self._draw_target()

    def _next_attempt(self, t: float, why: str) -> bool:
        """End the attempt; False (and failed) when none is left."""
        if self.attempts >= self.config.max_attempts:
            self._fail(f'gave up after {self.attempts} attempts: {why}')
            return False
        self.retried = why
        self._new_attempt(t)
        self._phase = _Phase.DRIVE
        return True

    def _bumped(self, t: float) -> ResetStatus:
        if not self._next_attempt(t, 'bumped into something'):
            return self._status(_STOP)
        self._start_back_off(self.config.bump_reverse_m, always=True)
        return self._status(self._back_off_command(t, False, None))

    def _start_back_off(self, distance_m: float, always: bool = False) -> None:
        self._phase = _Phase.BACK_OFF
        self._travel_m = 0.0
        self._back_off_m = distance_m
        self._back_off_always = always

    def _back_off_command(self, t: float, visible: bool,
                          odom: tuple[float, float, float] | None) -> tuple[float, float]:
        """Reverse straight while it is known to be safe (or after a bump); then go on."""
        estimate = self.estimate
        safe = self._back_off_always if estimate is None else estimate[0] < self._limit_m
        if self._travel_m < self._back_off_m and safe:
            return -self.config.reverse_speed_m_s, 0.0
        if self._waypoint(odom) is not None:
            self._phase = _Phase.GOTO
        elif visible:
            self._phase = _Phase.DRIVE
        else:
            self._start_search(t)
        return _STOP

    def _waypoint(self, odom: tuple[float, float, float] | None) -> tuple[float, float] | None:
        """The target's position in odometry, while it is known and not yet reached."""
        if self._waypoint_done or odom is None or self.normal is None or self._square is None:
            return None
        sx, sy = self._square_in_odom(odom)
        heading = self.normal + self.target_position
        return sx + self.target[0] * math.cos(heading), sy + self.target[0] * math.sin(heading)

    def _goto_command(self, odom: tuple[float, float, float] | None) -> tuple[float, float] | None:
        """Drive to the target's position by odometry: turn toward it, then drive straight.

        None once there (or once odometry or the square's estimate is gone).
        """
        c = self.config
        waypoint = self._waypoint(odom)
        if waypoint is None:
            return None
        dx, dy = waypoint[0] - odom[0], waypoint[1] - odom[1]
        if math.hypot(dx, dy) <= c.waypoint_tolerance_m:
            self._waypoint_done = True
            return None
        error = math.remainder(math.atan2(dy, dx) - odom[2], 2 * math.pi)
        max_turn = math.radians(c.servo_turn_rate_deg_s)
        if abs(error) > math.radians(c.drive_alpha_deg):
            return 0.0, _servo(c.alpha_gain * error, math.radians(c.min_turn_rate_deg_s),
                               max_turn)
        speed = _servo(c.distance_gain * math.hypot(dx, dy), c.min_speed_m_s, c.drive_speed_m_s)
        return speed, _clip(c.alpha_gain * error, max_turn)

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
        max_turn = math.radians(c.servo_turn_rate_deg_s)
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

    def _draw_target(self) -> tuple[tuple[float, float], float]:
        """A start's (distance, alpha) and position angle, within the limits set."""
        s, c = self.starts, self.config
        low, high = s.start_distance_m
        distance = float(self.rng.uniform(low, min(high, self._limit_m)))
        bound = math.radians(min(s.start_alpha_deg, c.view_alpha_deg))
        alpha = float(self.rng.uniform(-bound, bound))
        position = math.radians(s.start_position_deg if c.position_deg is None
                                else c.position_deg)
        return (distance, alpha), float(self.rng.uniform(-position, position))

    def _describe_target(self) -> str:
        distance, alpha = self.target
        return f'({distance:.2f} m, {math.degrees(alpha):.1f} deg)'

    def locate(self, alpha: float, distance: float, odom: tuple[float, float, float]) -> None:
        """A sighting during a trial, with the odometry pose at it.

        The reset after the trial starts from the last one, carried by odometry to where the
        trial ended: a trial that lost the square, the session's first above all, would
        otherwise leave it with no estimate, and so with no back-off (near the square a
        narrow camera sees none of it, and a search there turns in vain). The first sighting
        also gives the wall's normal: a session starts with the robot in front of the square,
        while the first reset begins where the first trial ended, which may be far off the
        normal (a trial that left the state space ends at up to 80 deg of bearing, often
        beside the square).
        """
        square = (distance * math.cos(alpha), distance * math.sin(alpha))
        if self.normal is None:
            self._visited.append((odom[0], odom[1]))
            self._take_normal(odom, square)
        self._square, self._odom = square, odom

    def _square_in_odom(self, odom: tuple[float, float, float],
                        square: tuple[float, float] | None = None) -> tuple[float, float]:
        """The square (in the robot's frame: self._square unless given) in odometry."""
        c, s = math.cos(odom[2]), math.sin(odom[2])
        sx, sy = self._square if square is None else square
        return odom[0] + c * sx - s * sy, odom[1] + s * sx + c * sy

    def _locate(self, odom: tuple[float, float, float] | None) -> None:
        """Take the wall's normal from the first sighting with odometry, if none came before."""
        if self.normal is None and odom is not None and self._square is not None \
                and self._seen:
            self._take_normal(odom, self._square)

    def _take_normal(self, odom: tuple[float, float, float],
                     square: tuple[float, float]) -> None:
        """The normal as the direction from the square to the robot, both in odometry."""
        sx, sy = self._square_in_odom(odom, square)
        self.normal = math.atan2(odom[1] - sy, odom[0] - sx)

    def _learn_wall(self, odom: tuple[float, float, float] | None) -> None:
        """A bump: the wall's line through the square is body_radius_m from the centre."""
        if odom is None or self._square is None or self.normal is None:
            return
        sx, sy = self._square_in_odom(odom)
        distance = math.hypot(odom[0] - sx, odom[1] - sy)
        if distance <= self.config.body_radius_m:
            return
        toward = math.atan2(odom[1] - sy, odom[0] - sx)
        spread = math.acos(self.config.body_radius_m / distance)
        square_on = math.cos(math.radians(self.config.bump_incidence_deg))
        candidates = [n for n in (toward + spread, toward - spread)
                      if -math.cos(odom[2] - n) >= square_on and all(
                          math.cos(n) * (qx - sx) + math.sin(n) * (qy - sy) > 0
                          for qx, qy in self._visited)]
        if not candidates:
            return
        normal = min(candidates, key=lambda n: abs(math.remainder(n - self.normal,
                                                                  2 * math.pi)))
        self._bump_normals = self._bump_normals[-(_BUMP_NORMALS - 1):] + [normal]
        self.normal = math.atan2(sum(math.sin(n) for n in self._bump_normals),
                                 sum(math.cos(n) for n in self._bump_normals))

    def _see(self, alpha: float, distance: float) -> None:
        """Blend an observation into the estimate of where the square is."""
        ox, oy = distance * math.cos(alpha), distance * math.sin(alpha)
        self._seen = True
        if self._square is None or self._first_sighting:
            # A reset's first sighting replaces what was carried through the trial.
            self._first_sighting = False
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
