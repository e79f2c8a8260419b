"""The path from above, rebuilt from (alpha, distance) and turns, matches the true path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dock_viz.topdown import PathTracker


def _drive(pose: np.ndarray, speed: float, omega: float, dt: float) -> np.ndarray:
    """A unicycle's exact arc (the square at the origin of the world)."""
    x, y, theta = pose
    half = omega * dt / 2
    chord = speed * dt * np.sinc(half / np.pi)
    return np.array([x + chord * math.cos(theta + half), y + chord * math.sin(theta + half),
                     theta + 2 * half])


def _observe(pose: np.ndarray) -> tuple[float, float]:
    x, y, theta = pose
    alpha = math.atan2(-y, -x) - theta
    return math.atan2(math.sin(alpha), math.cos(alpha)), math.hypot(x, y)


def _run(use_yaw: bool) -> tuple[list, list]:
    rng = np.random.default_rng(0)
    pose = np.array([1.5, 0.8, math.pi + 0.2])
    tracker = PathTracker()
    tracker.start_trial()
    truth, t = [], 0.0
    for _ in range(12):
        omega = math.radians(5.0) * (1 if rng.random() < 0.5 else -1)
        tracker.on_turn_rate(t, omega)
        for _ in range(10):
            if use_yaw:
                tracker.on_yaw(pose[2] + 1.0)
            tracker.on_observation(t, *_observe(pose))
            truth.append(pose.copy())
            pose = _drive(pose, 0.1, omega, 0.1)
            t += 0.1
    return tracker.path, truth


@pytest.mark.parametrize('use_yaw', [False, True])
def test_path_is_the_true_one_rotated_about_the_square(use_yaw: bool) -> None:
    """Turns integrated (or odometry's yaw) give the true path up to the start's angle."""
    path, truth = _run(use_yaw)
    start_angle = math.atan2(truth[0][1], truth[0][0])
    c, s = math.cos(-start_angle), math.sin(-start_angle)
    for pose, true in zip(path, truth):
        x, y = c * true[0] - s * true[1], s * true[0] + c * true[1]
        assert pose.x == pytest.approx(x, abs=1e-6)
        assert pose.y == pytest.approx(y, abs=1e-6)
        heading = true[2] - start_angle
        assert math.cos(pose.heading - heading) == pytest.approx(1.0, abs=1e-9)
    assert path[0].y == pytest.approx(0.0) and path[0].x > 0


def test_a_wrong_turn_rate_bends_the_path() -> None:
    """The check can fail: without the commanded turns the rebuilt path is off."""
    pose = np.array([1.5, 0.0, math.pi])
    tracker = PathTracker()
    truth = []
    for step in range(50):
        tracker.on_observation(step * 0.1, *_observe(pose))
        truth.append(pose)
        pose = _drive(pose, 0.1, math.radians(5.0), 0.1)
    last = tracker.path[-1]
    assert math.hypot(last.x - truth[-1][0], last.y - truth[-1][1]) > 0.01


def test_unusable_observations_are_skipped() -> None:
    """NaN or negative distances place nothing."""
    tracker = PathTracker()
    assert tracker.on_observation(0.0, math.nan, 1.0) is None
    assert tracker.on_observation(0.0, 0.1, -1.0) is None
    assert tracker.path == []


def test_a_new_trial_forgets_the_path() -> None:
    """start_trial clears the path and the next observation anchors on the x axis."""
    tracker = PathTracker()
    tracker.on_observation(0.0, 0.3, 2.0)
    tracker.on_observation(1.0, 0.2, 1.9)
    tracker.start_trial()
    pose = tracker.on_observation(2.0, -0.4, 1.2)
    assert len(tracker.path) == 1
    assert (pose.x, pose.y) == pytest.approx((1.2, 0.0))
