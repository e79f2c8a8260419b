"""The geometric and the paper's estimators against the true state of synthetic frames."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from dock_perception.camera_model import CameraModel
from dock_perception.errors import CalibrationError
from dock_perception.estimators import (GeometricEstimator, PaperCalibration, PaperEstimator,
                                        eq14_alpha, read_paper_calibration, robot_state,
                                        write_paper_calibration)
from dock_perception.square_detector import SquareDetector
import perception_synthetic as synth

GRID = [(a, d, p) for a in (-80, -40, 0, 25, 60) for d in (0.3, 1.0, 2.2, 3.0)
        for p in (-30, 0, 30)]


def _estimate(pose, camera=synth.CAMERA, forward_m=0.10, seed=0, **render):
    image = synth.render(pose, np.random.default_rng(seed), camera=None
                         if camera is synth.CAMERA else camera, **render)
    detection = SquareDetector(camera=camera).detect(image)
    assert detection is not None
    return detection, GeometricEstimator(camera, 0.20, forward_m).estimate(detection)


def test_geometric_estimator_over_the_state_space() -> None:
    """Noise and blur on: |alpha error| < 0.3 deg; distance error median < 1 %, max < 3 %."""
    alpha_errors, distance_errors = [], []
    for alpha_deg, distance_m, position_deg in GRID:
        pose = synth.pose_for(alpha_deg, distance_m, position_deg)
        if not synth.whole_square_in_view(pose):
            continue
        _, estimate = _estimate(pose, blur_px=0.7)
        alpha, distance = synth.truth(pose)
        assert not estimate.partial
        alpha_errors.append(abs(math.degrees(estimate.alpha_rad - alpha)))
        distance_errors.append(abs(estimate.distance_m / distance - 1))
    assert len(alpha_errors) > 40
    assert max(alpha_errors) < 0.3
    assert np.median(distance_errors) < 0.01 and max(distance_errors) < 0.03


def test_pinhole_plumb_bob_camera() -> None:
    """Through a distorting pinhole the square is measured as accurately."""
    camera = CameraModel(640, 480, np.array([[350.0, 0, 320], [0, 350.0, 240], [0, 0, 1]]),
                         np.array([-0.25, 0.07, 0.0, 0.0, -0.01]), 'plumb_bob')
    for alpha_deg in (-30, 0, 20):
        pose = synth.pose_for(alpha_deg, 1.4, 10)
        _, estimate = _estimate(pose, camera)
        alpha, distance = synth.truth(pose)
        assert abs(math.degrees(estimate.alpha_rad - alpha)) < 0.3
        assert abs(estimate.distance_m / distance - 1) < 0.015


def test_the_camera_offset_is_converted_to_the_robot_centre() -> None:
    """Told the camera sits at the centre, distance shrinks by the 0.10 m offset, ahead."""
    pose = synth.pose_for(0, 1.0, 0)
    _, right = _estimate(pose, forward_m=0.10)
    _, wrong = _estimate(pose, forward_m=0.0)
    assert right.distance_m - wrong.distance_m == pytest.approx(0.10, abs=0.005)
    pose = synth.pose_for(40, 0.5, 0)
    _, right = _estimate(pose, forward_m=0.10)
    _, wrong = _estimate(pose, forward_m=0.0)
    assert math.degrees(wrong.alpha_rad) > math.degrees(right.alpha_rad) + 3
    assert math.degrees(right.alpha_rad) == pytest.approx(40, abs=0.3)


def test_pose_is_the_square_in_the_optical_frame() -> None:
    """PnP's position is the square's centre in the camera frame; its z axis into the wall."""
    pose = synth.pose_for(30, 1.2, 20)
    _, estimate = _estimate(pose)
    centre = synth.to_optical(np.array([[0.0, 0.0, 0.25]]), pose)[0]
    np.testing.assert_allclose(estimate.position_m, centre, atol=0.01)
    normal = synth.to_optical(np.array([[-1.0, 0.0, 0.25]]), pose)[0] - centre
    assert estimate.rotation[:, 2] @ normal > 0.99
    np.testing.assert_allclose(estimate.rotation.T @ estimate.rotation, np.eye(3), atol=1e-9)


def test_robot_state_signs_follow_rep_103() -> None:
    """A point to the camera's left (x < 0) has positive alpha; ahead, alpha 0."""
    alpha, distance = robot_state(np.array([-1.0, 0.0, 1.0]), 0.10)
    assert alpha == pytest.approx(math.atan2(1.0, 1.1)) and distance == pytest.approx(
        math.hypot(1.0, 1.1))
    assert robot_state(np.array([0.0, 0.3, 2.0]), 0.1) == pytest.approx((0.0, 2.1))


def test_partial_square_gives_a_rough_estimate() -> None:
    """Cut by the border: flagged partial, alpha within 4 deg and distance within 15 %."""
    pose = synth.pose_for(-80, 1.0, 0)
    detection, estimate = _estimate(pose)
    alpha, distance = synth.truth(pose)
    assert detection.partial and estimate.partial and estimate.position_m is None
    assert abs(math.degrees(estimate.alpha_rad - alpha)) < 4
    assert abs(estimate.distance_m / distance - 1) < 0.15


@pytest.mark.parametrize('left, right, expected_deg', [
    ((100, 50), (140, 50), 0.0),
    ((100, 60), (110, 50), -45.0),
    ((100, 50), (110, 60), 45.0),
    ((100, 50), (140, 52), math.degrees(math.acos(40 / math.hypot(40, 2)))),
    ((100, 50), (100, 50), 0.0),
])
def test_eq14(left: tuple, right: tuple, expected_deg: float) -> None:
    """Eq. 14: acos(columns / corner distance), positive when the left corner is higher."""
    assert math.degrees(eq14_alpha(np.array(left), np.array(right))) == pytest.approx(
        expected_deg)


CALIBRATION = PaperCalibration(near_rows=60.0, near_columns=60.0, far_rows=30.0,
                               far_columns=30.0)


@pytest.mark.parametrize('interpolation, size, expected', [
    ('linear', 60.0, 1.0), ('linear', 30.0, 2.0), ('linear', 45.0, 1.5), ('linear', 15.0, 2.5),
    ('inverse', 60.0, 1.0), ('inverse', 30.0, 2.0), ('inverse', 20.0, 3.0),
    ('inverse', 40.0, 1.5),
])
def test_distance_interpolation(interpolation: str, size: float, expected: float) -> None:
    """Linear in size (the paper) or in 1 / size (a pinhole: size = k / distance)."""
    estimator = PaperEstimator(CALIBRATION, interpolation)
    assert estimator.distance_of(size, 60.0, 30.0) == pytest.approx(expected)


def test_paper_estimator_on_frames() -> None:
    """Calibrated at 1 m and 2 m, it gives those distances back, and alpha from Eq. 14."""
    detector = SquareDetector(camera=synth.CAMERA)
    near = detector.detect(synth.render(synth.pose_for(0, 1.0, 0)))
    far = detector.detect(synth.render(synth.pose_for(0, 2.0, 0)))
    calibration = PaperCalibration(near.bbox[3], near.bbox[2], far.bbox[3], far.bbox[2])
    for interpolation in ('linear', 'inverse'):
        estimator = PaperEstimator(calibration, interpolation)
        assert estimator.estimate(near).distance_m == pytest.approx(1.0)
        assert estimator.estimate(far).distance_m == pytest.approx(2.0)
        assert estimator.estimate(near).alpha_rad == pytest.approx(0.0, abs=0.02)
    left = detector.detect(synth.render(synth.pose_for(50, 1.0, 0)))
    assert PaperEstimator(calibration).estimate(left).alpha_rad > 0


def test_calibration_file_round_trip(tmp_path: pathlib.Path) -> None:
    """What write_paper_calibration writes, read_paper_calibration reads back."""
    path = tmp_path / 'calibration.yaml'
    write_paper_calibration(path, CALIBRATION)
    assert read_paper_calibration(path) == CALIBRATION


@pytest.mark.parametrize('text, match', [
    ('near_rows: 60\n', 'needs the keys'),
    ('near_rows: 30\nnear_columns: 30\nfar_rows: 60\nfar_columns: 60\n', 'smaller in the far'),
    ('near_rows: -1\nnear_columns: 30\nfar_rows: 6\nfar_columns: 6\n', 'must be positive'),
    ('near_rows: a\nnear_columns: 30\nfar_rows: 6\nfar_columns: 6\n', 'could not convert'),
])
def test_bad_calibration_files_are_refused(tmp_path: pathlib.Path, text: str,
                                           match: str) -> None:
    """Missing keys, a far view bigger than the near one, bad numbers: CalibrationError."""
    path = tmp_path / 'calibration.yaml'
    path.write_text(text)
    with pytest.raises(CalibrationError, match=match):
        read_paper_calibration(path)


def test_unknown_interpolation_is_refused() -> None:
    """Only linear and inverse exist."""
    with pytest.raises(ValueError, match='interpolation must be one of'):
        PaperEstimator(CALIBRATION, 'cubic')
