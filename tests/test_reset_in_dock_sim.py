"""DriveReset in a closed loop with dock_sim's kinematics, camera field and solid wall."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats

from dock_learning.online import TrialConfig
from dock_learning.reset import DriveReset, ResetConfig, ResetStatus
from dock_sim.camera import CAMERA_PRESETS
from dock_sim.render import Renderer, Scene
from dock_sim.robot import SimRobot
from dock_sim.world import WorldConfig
from dock_task.starts import START_PRESETS
from dock_task.task import Outcome

TASK = TrialConfig()
TICK_S = 0.1


@dataclasses.dataclass
class Loop:
    """One simulated robot driven by DriveReset at 10 Hz, as learner_node would drive it."""

    robot: SimRobot
    renderer: Renderer
    rng: np.random.Generator
    alpha_noise_deg: float = 0.0
    distance_noise: float = 0.0
    delay_ticks: int = 0
    odometry: bool = True
    hidden: bool = False
    t: float = 0.0

    def run(self, reset: DriveReset, outcome: Outcome, limit_s: float = 400.0,
            hazard=None) -> tuple[ResetStatus, float, list[float]]:
        """Run one reset; return its last status, its duration and the true distances."""
        reset.begin(self.t, outcome)
        start_t = self.t
        distances, pending = [], []
        status = None
        while self.t - start_t < limit_s:
            alpha, distance = self.robot.state()
            distances.append(distance)
            visible = not self.hidden and self.renderer.square_in_view(self.robot.pose)
            pending.append((visible,
                            alpha + math.radians(self.alpha_noise_deg) * self.rng.normal(),
                            distance * (1 + self.distance_noise * self.rng.normal())))
            obs = pending.pop(0) if len(pending) > self.delay_ticks else None
            odom = tuple(self.robot.pose) if self.odometry else None
            active = hazard(self) if hazard else ('bumper' if self.robot.bumper else None)
            status = reset.step(self.t, obs, odom, active)
            if status.done or status.failed:
                break
            self.robot.drive(*status.command, TICK_S)
            self.t += TICK_S
        return status, self.t - start_t, distances


def make_loop(seed: int, camera: str = 'fisheye', **kwargs) -> Loop:
    """A loop with the solid wall, the world's actuation noise and the camera's field."""
    rng = np.random.default_rng(seed)
    model, field_deg = CAMERA_PRESETS[camera]
    renderer = Renderer(model, Scene(noise_std=0.0, max_field_deg=field_deg), rng)
    return Loop(SimRobot(WorldConfig(), rng, wall=True), renderer, rng, **kwargs)


def trial_end(rng: np.random.Generator, outcome: Outcome) -> np.ndarray:
    """A pose where a trial could end with outcome: at the goal, off to a side, far away."""
    phi = math.radians(rng.uniform(-15, 15))
    if outcome == Outcome.DOCKED:
        distance, alpha = TASK.goal_distance_m, math.radians(rng.uniform(-5, 5))
    elif outcome == Outcome.MISSED:
        distance, alpha = TASK.goal_distance_m, math.radians(rng.choice([-1, 1]) * rng.uniform(
            6, 35))
    elif outcome == Outcome.LEFT_STATE_SPACE:
        phi = math.radians(rng.uniform(-30, 30))
        distance, alpha = rng.uniform(0.6, 2.5), math.radians(rng.choice([-1, 1]) * 81)
    else:
        distance, alpha = rng.uniform(0.5, 2.8), math.radians(rng.uniform(-60, 60))
    x, y = distance * math.cos(phi), distance * math.sin(phi)
    return np.array([x, y, math.atan2(-y, -x) - alpha])


def make_reset(seed: int, preset: str = 'vicinity', **config) -> DriveReset:
    """A DriveReset for a preset's start distribution."""
    return DriveReset(ResetConfig(**config), TASK, START_PRESETS[preset],
                      np.random.default_rng(seed + 1000))


def test_importing_reset_loads_no_rclpy() -> None:
    """dock_learning.reset is pure Python: importing it leaves rclpy out of sys.modules."""
    code = ('import sys, dock_learning.reset; '
            "sys.exit(3 if 'rclpy' in sys.modules else 0)")
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0


@pytest.mark.parametrize('outcome', [Outcome.DOCKED, Outcome.MISSED, Outcome.LEFT_STATE_SPACE,
                                     Outcome.TIMED_OUT, Outcome.INTERRUPTED])
@pytest.mark.parametrize('odometry', [True, False])
def test_reaches_its_target_start_from_any_trial_end(outcome: Outcome, odometry: bool) -> None:
    """From every kind of trial end, with or without odometry, the drawn start is reached.

    Within tolerance, with the square in view, never beyond 3 m.
    """
    config = ResetConfig()
    for seed in range(5):
        loop = make_loop(seed, odometry=odometry)
        loop.robot.reset(trial_end(loop.rng, outcome))
        reset = make_reset(seed)
        status, duration, distances = loop.run(reset, outcome)
        assert status.done, (seed, status.failed, reset.phase)
        assert status.command == (0.0, 0.0)
        alpha, distance = loop.robot.state()
        target_d, target_alpha = reset.target
        assert abs(distance - target_d) <= config.distance_tolerance_m + 0.01, seed
        assert abs(math.degrees(alpha - target_alpha)) <= config.alpha_tolerance_deg + 0.5
        assert loop.renderer.square_in_view(loop.robot.pose)
        assert max(distances) <= TASK.distance_limit_m
        assert duration < 120.0


def test_noisy_late_observations_still_reach_starts() -> None:
    """With perception's noise, latency and actuation noise, resets still reach starts.

    Noise of 1 deg and 2%, one tick of latency: nearly every reset ends within a slightly wider
    tolerance.
    """
    errors = []
    for seed in range(25):
        loop = make_loop(seed, alpha_noise_deg=1.0, distance_noise=0.02, delay_ticks=1)
        loop.robot.reset(trial_end(loop.rng, Outcome.DOCKED))
        reset = make_reset(seed)
        status, _, distances = loop.run(reset, Outcome.DOCKED)
        assert status.done, (seed, status.failed)
        assert max(distances) <= TASK.distance_limit_m
        alpha, distance = loop.robot.state()
        errors.append((abs(distance - reset.target[0]),
                       abs(math.degrees(alpha - reset.target[1]))))
    d_err, a_err = np.array(errors).T
    assert np.mean(d_err <= 0.08) >= 0.95 and np.mean(a_err <= 3.5) >= 0.95, errors


@pytest.mark.parametrize('preset, resets', [('vicinity', 60), ('wide', 40)])
def test_reached_starts_cover_the_start_distribution(preset: str, resets: int) -> None:
    """The reached starts' distance, bearing and position angle are uniform over the ranges.

    Consecutive resets of one robot with odometry, each from where the last trial left it
    (docked); the session's first trial ended in front of the square.
    """
    starts = START_PRESETS[preset]
    loop = make_loop(7)
    loop.robot.reset(np.array([TASK.goal_distance_m, 0.0, math.pi]))
    reset = make_reset(7, preset)
    reached = []
    for _ in range(resets):
        status, _, _ = loop.run(reset, Outcome.DOCKED)
        assert status.done, status.failed
        x, y, _ = loop.robot.pose
        reached.append((*loop.robot.state(), math.atan2(y, x)))
        # The next trial: drive straight at the square until the goal distance or the wall.
        loop.robot.reset(np.array([x, y, math.atan2(-y, -x)]))
        while loop.robot.state()[1] > TASK.goal_distance_m and not loop.robot.bumper:
            loop.robot.drive(0.1, 0.0, TICK_S)
    alpha, distance, position = np.array(reached).T
    low, high = starts.start_distance_m
    for values, bound in [(alpha, math.radians(starts.start_alpha_deg)),
                          (position, math.radians(starts.start_position_deg))]:
        assert stats.kstest(values, stats.uniform(-bound, 2 * bound).cdf).pvalue > 0.01
    assert stats.kstest(distance, stats.uniform(low, high - low).cdf).pvalue > 0.01


def test_without_odometry_the_position_angle_stays_where_the_trial_left_it() -> None:
    """No odometry, no wall normal: backing off along the line of sight keeps the angle."""
    loop = make_loop(9, odometry=False)
    phi = math.radians(12.0)
    loop.robot.reset(np.array([0.18 * math.cos(phi), 0.18 * math.sin(phi), math.pi + phi]))
    reset = make_reset(9)
    status, _, _ = loop.run(reset, Outcome.DOCKED)
    assert status.done and reset.normal is None
    x, y, _ = loop.robot.pose
    assert math.degrees(math.atan2(y, x)) == pytest.approx(12.0, abs=4.0)


def test_from_beyond_the_state_space_it_never_goes_farther() -> None:
    """A trial that ended just past 3 m: the reset drives in, never out."""
    for seed in range(6):
        loop = make_loop(seed)
        pose = trial_end(loop.rng, Outcome.TIMED_OUT)
        loop.robot.reset(pose * np.array([3.02, 3.02, 1.0]) / math.hypot(*pose[:2]))
        start = loop.robot.state()[1]
        status, _, distances = loop.run(make_reset(seed, 'wide'), Outcome.LEFT_STATE_SPACE)
        assert status.done, status.failed
        assert max(distances) <= start + 1e-9


def test_gives_up_when_the_square_is_never_seen() -> None:
    """No sighting: one full turn of the paper's search, then failed with the reason, stopped.

    The search turns in 10 deg steps with a look between them.
    """
    loop = make_loop(3, hidden=True)
    loop.robot.reset(trial_end(loop.rng, Outcome.TIMED_OUT))
    reset = make_reset(3)
    headings = []

    def watch(lp: Loop) -> None:
        headings.append(lp.robot.pose[2])

    status, duration, _ = loop.run(reset, Outcome.TIMED_OUT, hazard=watch)
    assert status.failed is not None and 'not seen' in status.failed
    assert status.command == (0.0, 0.0) and not status.done
    turned = np.degrees(headings[-1] - headings[0])
    assert 360 <= abs(turned) <= 400
    # Still between turns: heading changes come in 10 degree steps (with actuation noise).
    steps = np.degrees(np.diff(headings))
    moving = np.flatnonzero(np.abs(steps) > 1e-9)
    runs = np.split(steps[moving], np.flatnonzero(np.diff(moving) > 1) + 1)
    sizes = np.abs([r.sum() for r in runs])
    assert len(runs) >= 36 and abs(sizes.mean() - 10.0) < 1.0 and np.all(np.abs(
        sizes - 10.0) < 5.0), sizes
    assert duration < 90.0
    again = reset.step(loop.t + 1.0, (True, 0.1, 1.0), None, None)
    assert again.failed == status.failed and again.command == (0.0, 0.0)


def test_stale_observations_stop_the_robot_and_time_out() -> None:
    """Without fresh observations the robot stands still; the attempts time out, then fail."""
    reset = make_reset(0, attempt_timeout_s=5.0, max_attempts=2)
    reset.begin(0.0, Outcome.INTERRUPTED)
    t, status = 0.0, None
    while t < 30.0:
        status = reset.step(t, None, None, None)
        assert status.command == (0.0, 0.0)
        if status.failed:
            break
        t += TICK_S
    assert status.failed is not None and 'no fresh observation' in status.failed
    assert 10.0 <= t <= 11.0


@pytest.mark.parametrize('hazard', ['cliff', 'wheel_drop'])
def test_a_cliff_or_wheel_drop_fails_at_once(hazard: str) -> None:
    """A cliff or wheel drop: failed on that tick, stopped."""
    reset = make_reset(0)
    reset.begin(0.0, Outcome.DOCKED)
    assert reset.step(0.0, (True, 0.0, 0.18), None, None).command[0] < 0
    status = reset.step(0.1, (True, 0.0, 0.19), None, hazard)
    assert status.command == (0.0, 0.0)
    assert status.failed is not None and hazard.replace('_', ' ') in status.failed


def test_a_bump_backs_off_and_retries_with_a_new_target() -> None:
    """One bump mid-reset: the robot reverses at once, draws a new target, and gets there."""
    loop = make_loop(5)
    loop.robot.reset(trial_end(loop.rng, Outcome.DOCKED))
    reset = make_reset(5)
    seen = {'ticks': 0, 'commands': [], 'targets': []}

    def bump_once(lp: Loop) -> str | None:
        seen['ticks'] += 1
        if seen['ticks'] == 60:
            seen['targets'].append(reset.target)
            return 'bumper'
        if seen['ticks'] == 61:
            seen['targets'].append(reset.target)
            seen['commands'].append(reset._command)
        seen.setdefault('retried', []).append(reset.retried)
        return None

    status, _, _ = loop.run(reset, Outcome.DOCKED, hazard=bump_once)
    assert status.done, status.failed
    assert seen['commands'][0][0] < 0
    assert reset.attempts == 2 and seen['targets'][0] != seen['targets'][1]
    # Why the second attempt began, for the learner's log; the first attempt had no why.
    assert set(seen['retried'][:59]) == {None} and reset.retried == 'bumped into something'


def test_bumping_every_time_gives_up_after_the_attempts() -> None:
    """A bumper that never clears: max_attempts back-offs, then failed, stopped."""
    loop = make_loop(6)
    loop.robot.reset(trial_end(loop.rng, Outcome.DOCKED))
    reset = make_reset(6, max_attempts=3)
    status, duration, _ = loop.run(reset, Outcome.DOCKED, hazard=lambda lp: 'bumper')
    assert status.failed is not None and 'bumped' in status.failed and '3 attempts' in \
        status.failed
    assert status.command == (0.0, 0.0)


def test_the_solid_wall_bumps_and_the_reset_recovers() -> None:
    """Driven at a wall it cannot see past, the body touches it; the reset backs off."""
    loop = make_loop(8)
    # Docked far off the wall's normal: the body is pressed to the wall.
    phi = math.radians(70)
    x, y = 0.6 * math.cos(phi), 0.6 * math.sin(phi)
    loop.robot.reset(np.array([x, y, math.pi]))
    assert loop.robot.state()[1] > 0.5
    bumps = []

    def note(lp: Loop) -> str | None:
        bumps.append(lp.robot.bumper)
        return 'bumper' if lp.robot.bumper else None

    for _ in range(40):
        loop.robot.drive(0.1, 0.0, TICK_S)
    assert loop.robot.bumper and loop.robot.pose[0] == pytest.approx(
        loop.robot.body_radius_m)
    status, _, _ = loop.run(make_reset(8), Outcome.TIMED_OUT, hazard=note)
    assert bumps[0] and not bumps[-1]
    assert status.done, status.failed


def test_webcam_targets_stay_where_the_webcam_sees_the_square() -> None:
    """With the narrow webcam, targets are drawn within view_alpha_deg and are reached."""
    for seed in range(8):
        loop = make_loop(seed, camera='webcam')
        loop.robot.reset(trial_end(loop.rng, Outcome.DOCKED))
        reset = make_reset(seed, 'wide', view_alpha_deg=25.0)
        status, _, _ = loop.run(reset, Outcome.DOCKED)
        assert status.done, (seed, status.failed)
        assert abs(reset.target[1]) <= math.radians(25.0)
        assert loop.renderer.square_in_view(loop.robot.pose)


@pytest.mark.parametrize('field, value', [
    ('drive_speed_m_s', 0.0), ('reverse_m', -0.1), ('smoothing', 1.5), ('max_attempts', 0),
    ('attempt_timeout_s', math.nan),
])
def test_bad_configuration_is_refused_by_name(field: str, value: float) -> None:
    """A field out of its range is refused, naming it."""
    with pytest.raises(ValueError, match=field):
        ResetConfig(**{field: value})


def test_starts_beyond_the_margin_are_refused() -> None:
    """A start distribution that begins past the safe distance cannot be served."""
    from dock_task.starts import StartDistribution
    with pytest.raises(ValueError, match='cannot be reached'):
        DriveReset(ResetConfig(), TASK, StartDistribution(start_distance_m=(2.9, 3.0)),
                   np.random.default_rng(0))


def test_a_bump_corrects_the_wall_normal_taken_from_the_first_sighting() -> None:
    """The first sighting 40 deg off the normal misleads the estimate; one bump corrects it."""
    loop = make_loop(10)
    phi = math.radians(40)
    loop.robot.reset(np.array([0.5 * math.cos(phi), 0.5 * math.sin(phi), math.pi + phi]))
    reset = make_reset(10)
    status, _, _ = loop.run(reset, Outcome.TIMED_OUT)
    assert status.done
    assert math.degrees(reset.normal) == pytest.approx(40.0, abs=1.0)
    # The next trial runs into the wall far off its normal (odometry is the world's pose).
    phi = math.radians(55)
    loop.robot.reset(np.array([0.5 * math.cos(phi), 0.5 * math.sin(phi), math.pi + phi]))
    while not loop.robot.bumper:
        loop.robot.drive(0.1, 0.0, TICK_S)
    status, _, _ = loop.run(reset, Outcome.INTERRUPTED)
    assert status.done, status.failed
    assert math.degrees(reset.normal) == pytest.approx(0.0, abs=1.0)
    x, y, _ = loop.robot.pose
    assert abs(math.degrees(math.atan2(y, x))) <= START_PRESETS['vicinity'].start_position_deg \
        + 3.0


def test_the_normal_is_taken_at_the_sessions_start_not_where_the_first_trial_ended() -> None:
    """Located at the first start (in front of the square), the first reset aims from there.

    The first trial ends 50 deg off the normal, beside the square; before, the first reset took
    that as the normal and drove to a start up to 60 deg off it.
    """
    for seed in range(5):
        loop = make_loop(20 + seed)
        reset = make_reset(20 + seed)
        loop.robot.reset(np.array([1.2, 0.0, math.pi]))
        alpha, distance = loop.robot.state()
        reset.locate(alpha, distance, tuple(loop.robot.pose))
        assert math.degrees(reset.normal) == pytest.approx(0.0, abs=0.1)
        phi = math.radians(50)
        loop.robot.reset(np.array([0.6 * math.cos(phi), 0.6 * math.sin(phi), math.pi + phi]))
        status, _, _ = loop.run(reset, Outcome.LEFT_STATE_SPACE)
        assert status.done, status.failed
        x, y, _ = loop.robot.pose
        assert abs(math.degrees(math.atan2(y, x))) <= \
            START_PRESETS['vicinity'].start_position_deg + 3.0, seed
        reset.locate(0.0, 1.0, (5.0, 5.0, 0.0))
        assert math.degrees(reset.normal) == pytest.approx(0.0, abs=5.0), 'located once only'


def run_logging_phases(loop: Loop, reset: DriveReset, outcome: Outcome
                       ) -> tuple[ResetStatus, list[str], list[np.ndarray]]:
    """loop.run, with the reset's phase and the robot's position at every tick."""
    phases, positions = [], []

    def watch(lp: Loop) -> str | None:
        phases.append(reset.phase)
        positions.append(np.array(lp.robot.pose[:2]))
        return 'bumper' if lp.robot.bumper else None

    status, _, _ = loop.run(reset, outcome, hazard=watch)
    return status, phases, positions


def test_a_trial_lost_near_the_square_backs_off_from_its_last_sighting() -> None:
    """The session's first trial loses the square 0.2 m from it: the webcam needs 0.31 m.

    The reset backs off from where the trial's last sighting, carried by odometry, puts the
    square, and finds it. Before, the first reset had no estimate: it searched where it stood,
    saw nothing in a full turn and failed (2 or 3 of 149 resets in some webcam sessions).
    """
    for seed in range(5):
        loop = make_loop(40 + seed, camera='webcam')
        reset = make_reset(40 + seed, view_alpha_deg=25.0)
        rng = np.random.default_rng(seed)
        phi = math.radians(rng.uniform(-10, 10))
        alpha = math.radians(rng.choice([-1, 1]) * rng.uniform(30, 40))
        distance = rng.uniform(0.21, 0.25)
        x, y = distance * math.cos(phi), distance * math.sin(phi)
        end = np.array([x, y, math.atan2(-y, -x) - alpha])
        # The last decision drove 0.1 m: the last sighting was from there.
        loop.robot.reset(end - np.array([0.1 * math.cos(end[2]), 0.1 * math.sin(end[2]), 0.0]))
        seen_alpha, seen_distance = loop.robot.state()
        reset.locate(seen_alpha, seen_distance, tuple(loop.robot.pose))
        loop.robot.reset(end)
        assert not loop.renderer.square_in_view(loop.robot.pose), 'too near for the webcam'
        status, phases, _ = run_logging_phases(loop, reset, Outcome.LEFT_STATE_SPACE)
        assert status.done, (seed, status.failed)
        assert phases[1] == 'back_off', phases[:3]


def test_the_back_off_after_a_lost_trial_is_its_own_not_the_trials_motion() -> None:
    """After a reset, a trial drives 1 m and loses the square: the next reset backs off 0.3 m.

    Before, the odometry of the whole trial counted as backing off, so it never reversed after
    a trial that lost the square.
    """
    config = ResetConfig()
    for seed in range(5):
        loop = make_loop(50 + seed)
        reset = make_reset(50 + seed)
        loop.robot.reset(trial_end(loop.rng, Outcome.DOCKED))
        status, _, _ = loop.run(reset, Outcome.DOCKED)
        assert status.done, status.failed
        # The trial: 1 m ahead with a turn, the square lost at the side.
        for _ in range(50):
            loop.robot.drive(0.2, math.radians(20.0), TICK_S)
            loop.t += TICK_S
        status, phases, positions = run_logging_phases(loop, reset, Outcome.LEFT_STATE_SPACE)
        assert status.done, (seed, status.failed)
        # phases[0] is before the reset's first step.
        backed = next(i for i, p in enumerate(phases[1:], 1) if p != 'back_off')
        reversed_m = np.linalg.norm(positions[backed] - positions[1])
        assert reversed_m == pytest.approx(config.reverse_m, abs=0.05), seed
