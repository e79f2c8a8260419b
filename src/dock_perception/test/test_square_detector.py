"""The detector on frames with known geometry: corners, partial squares, distractors, noise."""

from __future__ import annotations

import numpy as np
import pytest

from dock_perception.errors import FrameError
from dock_perception.square_detector import DetectorConfig, SquareDetector, check_frame
import perception_synthetic as synth

POSES = [(0, 1.0, 0), (30, 1.5, 10), (-60, 2.0, -20), (70, 3.0, 30), (0, 0.18, 0),
         (-45, 0.4, 20), (80, 2.5, -30), (0, 3.0, 0)]


@pytest.mark.parametrize('alpha_deg, distance_m, position_deg', POSES)
def test_corners_to_a_fraction_of_a_pixel(alpha_deg: float, distance_m: float,
                                          position_deg: float) -> None:
    """With noise and blur, every corner lands within 0.4 px of where the camera puts it."""
    pose = synth.pose_for(alpha_deg, distance_m, position_deg)
    image = synth.render(pose, np.random.default_rng(0), blur_px=0.7)
    detection = SquareDetector(camera=synth.CAMERA).detect(image)
    assert detection is not None and not detection.partial
    error = np.abs(detection.corners_px - synth.square_corners_px(pose))
    assert error.max() < 0.4, error


def test_without_a_camera_model_corners_are_within_a_pixel() -> None:
    """Image-space checks and line fits still find the square and its corners."""
    pose = synth.pose_for(20, 1.2, 0)
    detection = SquareDetector().detect(synth.render(pose, np.random.default_rng(1)))
    assert detection is not None and detection.corners_normalized is None
    assert np.abs(detection.corners_px - synth.square_corners_px(pose)).max() < 1.0


def test_bbox_counts_rows_and_columns() -> None:
    """The bounding box is the orange region's columns and rows, as the paper counts them."""
    pose = synth.pose_for(0, 1.0, 0)
    detection = SquareDetector(camera=synth.CAMERA).detect(synth.render(pose))
    corners = synth.square_corners_px(pose)
    assert abs(detection.bbox[2] - (corners[1, 0] - corners[0, 0])) <= 2
    assert abs(detection.bbox[3] - (corners[3, 1] - corners[0, 1])) <= 2


def test_a_square_cut_by_the_border_is_partial() -> None:
    """A square running off the image's right edge is reported partial, without corners."""
    pose = synth.pose_for(-80, 1.0, 0)
    corners = synth.square_corners_px(pose)
    assert corners[:, 0].min() < synth.WIDTH - 1 < corners[:, 0].max()
    detection = SquareDetector(camera=synth.CAMERA).detect(synth.render(pose))
    assert detection is not None and detection.partial and detection.corners_px is None


def test_a_bar_cut_by_the_border_is_not_a_partial_square() -> None:
    """The orange bar running off the image's side is not reported while longer than tall."""
    detector = SquareDetector(camera=synth.CAMERA)
    for alpha in range(50, 67, 4):
        image = synth.render(synth.pose_for(alpha, 1.0, 0), np.random.default_rng(6),
                             square=False, distractors=('bar',))
        assert detector.detect(image) is None, alpha


@pytest.mark.parametrize('kind', ['disc', 'bar', 'blue_square'])
def test_distractors_alone_are_not_squares(kind: str) -> None:
    """An orange disc, an orange bar and a blue square, without the dock, give nothing."""
    detector = SquareDetector(camera=synth.CAMERA)
    for alpha, distance in ((-30, 1.2), (0, 1.2), (30, 1.2), (-20, 2.8), (40, 3.0)):
        image = synth.render(synth.pose_for(alpha, distance, 0), np.random.default_rng(2),
                             square=False, distractors=(kind,))
        assert detector.detect(image) is None


def test_the_square_among_distractors_is_found() -> None:
    """With every distractor in view, the detection is the square's."""
    pose = synth.pose_for(0, 1.5, 0)
    image = synth.render(pose, np.random.default_rng(3),
                         distractors=('disc', 'bar', 'blue_square'))
    detection = SquareDetector(camera=synth.CAMERA).detect(image)
    assert detection is not None
    assert np.abs(detection.corners_px - synth.square_corners_px(pose)).max() < 0.5


def test_dim_light_is_still_orange() -> None:
    """At 60 % brightness the square is still found."""
    pose = synth.pose_for(10, 2.0, 0)
    image = synth.render(pose, np.random.default_rng(4), light=0.6)
    assert SquareDetector(camera=synth.CAMERA).detect(image) is not None


def test_pure_noise_finds_nothing() -> None:
    """A frame of uniform random bytes holds no square."""
    image = np.random.default_rng(5).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    assert SquareDetector(camera=synth.CAMERA).detect(image) is None


def test_work_per_frame_is_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    """Of 80 orange blobs, only max_candidates are examined at full resolution."""
    image = np.full((480, 640, 3), 200, np.uint8)
    for i in range(80):
        x, y = 20 + (i % 10) * 60, 20 + (i // 10) * 55
        image[y:y + 12, x:x + 30] = synth.ORANGE_BGR
    detector = SquareDetector(DetectorConfig(max_candidates=4), camera=synth.CAMERA)
    calls = []
    original = detector._examine
    monkeypatch.setattr(detector, '_examine', lambda *a: calls.append(a) or original(*a))
    assert detector.detect(image) is None
    assert len(calls) == 4


@pytest.mark.parametrize('image, match', [
    (np.zeros((480, 640), np.uint8), 'HxWx3'),
    (np.zeros((480, 640, 3), np.float32), 'uint8'),
    (np.zeros((4, 640, 3), np.uint8), 'too small'),
    ('not an image', 'uint8 numpy image'),
])
def test_check_frame_refuses_what_is_not_a_bgr8_frame(image: object, match: str) -> None:
    """Wrong shape, type or size raise FrameError saying which."""
    with pytest.raises(FrameError, match=match):
        check_frame(image)


@pytest.mark.parametrize('kwargs, match', [
    ({'hue_range': (30, 10)}, 'hue_range'),
    ({'search_downscale': 3}, 'search_downscale must be a power of two'),
    ({'max_candidates': 0}, 'max_candidates'),
])
def test_config_is_validated(kwargs: dict, match: str) -> None:
    """A decreasing hue range, a shrink factor not a power of two, no candidates: refused."""
    with pytest.raises(ValueError, match=match):
        DetectorConfig(**kwargs)
