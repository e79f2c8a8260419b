"""The fisheye camera model and the renderer: squares land where the model says."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from dock_sim.camera import CAMERA_PRESETS, CameraModel
from dock_sim.render import Renderer, Scene
from dock_sim.world import state_of

CLEAN = Scene(noise_std=0.0, lighting=(1.0, 1.0))


def pose_seeing(alpha_deg: float, distance: float, position_deg: float = 0.0) -> np.ndarray:
    """A robot pose that sees the square at alpha and distance from a position angle."""
    phi = math.radians(position_deg)
    x, y = distance * math.cos(phi), distance * math.sin(phi)
    return np.array([x, y, math.atan2(-y, -x) - math.radians(alpha_deg)])


@pytest.mark.parametrize('distortion', [(0.0, 0.0, 0.0, 0.0), (-0.02, 0.005, -0.001, 0.0)])
def test_projection_matches_opencv_fisheye(distortion) -> None:
    """In front of the camera, project() is cv2.fisheye.projectPoints."""
    cam = CameraModel(distortion=distortion)
    pts = np.random.default_rng(1).uniform([-1, -1, 0.2], [1, 1, 3], (100, 3))
    ref, _ = cv2.fisheye.projectPoints(pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), cam.k,
                                       np.array(distortion))
    np.testing.assert_allclose(cam.project(pts), ref.reshape(-1, 2), atol=1e-6)


@pytest.mark.parametrize('distortion', [(0.0, 0.0, 0.0, 0.0), (-0.02, 0.005, -0.001, 0.0)])
def test_rays_invert_the_projection_beyond_90_degrees(distortion) -> None:
    """Rays through pixels project back to those pixels, also past the optical axis' side."""
    cam = CameraModel(distortion=distortion)
    u, v = np.meshgrid(np.linspace(0, 639, 17), np.linspace(0, 479, 13))
    imaged = np.hypot(u - cam.cx, v - cam.cy) <= 330
    u, v = u[imaged], v[imaged]
    rays = cam.rays(u, v)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0, atol=1e-9)
    assert (rays[:, 2] < 0).any(), 'the sides of the frame look behind the camera plane'
    np.testing.assert_allclose(cam.project(rays), np.stack([u, v], 1), atol=1e-6)


@pytest.mark.parametrize('alpha_max, distance', [(80.0, 0.7), (80.0, 3.0), (75.0, 0.5),
                                                 (40.0, 0.18)])
def test_the_lens_sees_the_state_space(alpha_max: float, distance: float) -> None:
    """The whole square is in the picture over the state space (up to +-80 deg from 0.7 m)."""
    renderer = Renderer(scene=CLEAN)
    for alpha in np.linspace(-alpha_max, alpha_max, 9):
        assert renderer.square_in_view(pose_seeing(alpha, distance)), (alpha, distance)


def test_positive_alpha_puts_the_square_left_of_centre() -> None:
    """REP-103: a square to the robot's left (alpha > 0) appears left of the image centre."""
    renderer = Renderer(scene=CLEAN)
    assert renderer.corners_px(pose_seeing(30.0, 1.5))[:, 0].max() < 319.5
    assert renderer.corners_px(pose_seeing(-30.0, 1.5))[:, 0].min() > 319.5


@pytest.mark.parametrize('alpha, distance, position', [
    (0.0, 1.0, 0.0), (20.0, 0.6, -20.0), (-45.0, 2.0, 30.0), (60.0, 1.2, 0.0),
    (-70.0, 0.8, -10.0),
])
def test_rendered_corners_lie_where_the_model_projects_them(alpha, distance, position) -> None:
    """Each corner of the rendered orange region is within a pixel of its projection."""
    renderer = Renderer(scene=CLEAN, rng=np.random.default_rng(0))
    pose = pose_seeing(alpha, distance, position)
    image = renderer.render(pose)
    mask = cv2.inRange(image, (0, 100, 200), (40, 140, 255))
    v, u = np.nonzero(mask)
    assert u.size > 20
    corners = renderer.corners_px(pose)
    centre = corners.mean(axis=0)
    for corner in corners:
        direction = (corner - centre) / np.linalg.norm(corner - centre)
        extreme = np.argmax(u * direction[0] + v * direction[1])
        found = np.array([u[extreme], v[extreme]], dtype=float)
        assert np.linalg.norm(found - corner) <= 1.5, (corner, found)


def test_square_behind_the_camera_is_not_in_view() -> None:
    """Facing away from the wall, the square is not in the picture and none is drawn."""
    renderer = Renderer(scene=CLEAN)
    pose = pose_seeing(180.0, 1.5)
    assert not renderer.square_in_view(pose)
    image = renderer.render(pose)
    assert cv2.countNonZero(cv2.inRange(image, (0, 100, 200), (40, 140, 255))) == 0


def test_ground_truth_state_of_a_rendered_pose() -> None:
    """The helper poses really are at the alpha and distance asked for."""
    alpha, distance = state_of(*pose_seeing(-45.0, 2.0, 30.0))
    assert math.degrees(float(alpha)) == pytest.approx(-45.0)
    assert float(distance) == pytest.approx(2.0)


def test_noise_lighting_and_seed() -> None:
    """Noise has the configured spread; the same seed renders the same frame."""
    pose = pose_seeing(10.0, 1.5)
    clean = Renderer(scene=CLEAN).render(pose).astype(float)
    noisy_scene = Scene(noise_std=6.0, lighting=(1.0, 1.0))
    noisy = Renderer(scene=noisy_scene, rng=np.random.default_rng(3)).render(pose)
    spread = (noisy.astype(float) - clean)[100:400, 100:500].std()
    assert spread == pytest.approx(6.0, rel=0.15)
    again = Renderer(scene=noisy_scene, rng=np.random.default_rng(3)).render(pose)
    np.testing.assert_array_equal(noisy, again)
    dim = Renderer(scene=Scene(noise_std=0.0, lighting=(0.5, 0.5))).render(pose)
    assert dim.mean() < 0.6 * clean.mean()


def test_distractors_add_orange_that_is_not_the_square() -> None:
    """With distractors on, more orange appears than the square alone."""
    pose = pose_seeing(0.0, 1.5)
    plain = Renderer(scene=CLEAN).render(pose)
    busy = Renderer(scene=Scene(noise_std=0.0, lighting=(1.0, 1.0), distractors=True)).render(
        pose)

    def orange(img: np.ndarray) -> int:
        return cv2.countNonZero(cv2.inRange(img, (0, 100, 200), (40, 140, 255)))

    assert orange(busy) > 1.5 * orange(plain)


def test_camera_info_names_the_model() -> None:
    """CameraInfo content: equidistant model, K from the intrinsics, projection P = [K | 0]."""
    info = CameraModel().camera_info()
    assert info['distortion_model'] == 'equidistant'
    assert len(info['d']) == 4
    assert info['k'] == [180.0, 0.0, 319.5, 0.0, 180.0, 239.5, 0.0, 0.0, 1.0]
    assert info['p'][3] == 0.0 and info['p'][0] == 180.0


@pytest.mark.parametrize('distance', [1.0, 2.5])
def test_square_size_is_painted_to_a_tenth_of_a_pixel(distance: float) -> None:
    """The painted width and height of the square equal the projected ones within 0.2 px.

    Coverage is sampled 8 x 8 per pixel, so each edge is placed to 1/8 px; anti-aliased
    fillPoly, which the renderer used before, painted the square 1.3 px too wide.
    """
    renderer = Renderer(scene=CLEAN)
    pose = pose_seeing(0.0, distance)
    score = renderer.render(pose).astype(float)
    score = score[..., 2] - score[..., 0]
    cam, half, z = renderer.camera, renderer.scene.square_size_m / 2, \
        renderer.scene.square_height_m
    left, right, top, bottom = cam.project(cam.world_to_optical(pose, np.array(
        [[0, -half, z], [0, half, z], [0, 0, z + half], [0, 0, z - half]])))
    row, col = round(cam.cy), round(cam.cx)
    wall = np.median(score[row, int(left[0]) - 12:int(left[0]) - 4])
    orange = score[row, col]

    def covered(line: np.ndarray, start: float, stop: float) -> float:
        return float(np.clip((line[int(start) - 4:int(stop) + 5] - wall) / (orange - wall),
                             0, 1).sum())

    assert covered(score[row], left[0], right[0]) == pytest.approx(right[0] - left[0], abs=0.2)
    assert covered(score[:, col], top[1], bottom[1]) == pytest.approx(bottom[1] - top[1],
                                                                       abs=0.2)


def test_scene_without_the_square_draws_only_distractors() -> None:
    """square=False leaves the dock out and keeps the distractors."""
    pose = pose_seeing(0.0, 1.5)
    scene = Scene(noise_std=0.0, lighting=(1.0, 1.0), distractors=True, square=False)
    image = Renderer(scene=scene).render(pose)
    centre = Renderer(scene=CLEAN).corners_px(pose).mean(axis=0).round().astype(int)
    assert tuple(image[centre[1], centre[0]]) != (0, 120, 255)
    assert cv2.countNonZero(cv2.inRange(image, (0, 100, 200), (40, 140, 255))) > 50


WEBCAM, WEBCAM_FIELD = CAMERA_PRESETS['webcam']


def webcam_renderer() -> Renderer:
    """A clean renderer through the webcam preset."""
    return Renderer(WEBCAM, Scene(noise_std=0.0, lighting=(1.0, 1.0),
                                  max_field_deg=WEBCAM_FIELD), np.random.default_rng(0))


def test_webcam_projection_matches_opencv_plumb_bob() -> None:
    """The webcam's project() is cv2.projectPoints with its plumb_bob coefficients."""
    pts = np.random.default_rng(2).uniform([-1, -0.7, 1.0], [1, 0.7, 3], (100, 3))
    ref, _ = cv2.projectPoints(pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), WEBCAM.k,
                               np.array(WEBCAM.distortion))
    np.testing.assert_allclose(WEBCAM.project(pts), ref.reshape(-1, 2), atol=1e-6)


def test_webcam_rays_invert_its_projection_and_span_65_degrees() -> None:
    """Rays through the webcam's pixels project back to them; the width spans 60-70 deg."""
    u, v = np.meshgrid(np.linspace(0, 639, 17), np.linspace(0, 479, 13))
    rays = WEBCAM.rays(u.ravel(), v.ravel())
    np.testing.assert_allclose(WEBCAM.project(rays), np.stack([u.ravel(), v.ravel()], 1),
                               atol=1e-6)
    edge = WEBCAM.rays(np.array([0.0, 639.0]), np.array([239.5, 239.5]))
    across = math.degrees(np.arctan2(edge[1, 0], edge[1, 2]) - np.arctan2(edge[0, 0],
                                                                         edge[0, 2]))
    assert 60.0 <= across <= 70.0


def test_webcam_camera_info_is_plumb_bob() -> None:
    """The webcam's CameraInfo: plumb_bob with five coefficients, its own K."""
    info = WEBCAM.camera_info()
    assert info['distortion_model'] == 'plumb_bob' and len(info['d']) == 5
    assert info['k'][0] == WEBCAM.fx and info['d'][0] == WEBCAM.distortion[0]


def test_camera_model_refuses_coefficients_of_the_wrong_model() -> None:
    """A distortion tuple of the wrong length for its model, or an unknown model, is refused."""
    with pytest.raises(ValueError, match='plumb_bob takes 5'):
        CameraModel(distortion_model='plumb_bob')
    with pytest.raises(ValueError, match='distortion_model must be one of'):
        CameraModel(distortion_model='rational_polynomial')


def test_webcam_loses_the_square_at_large_bearings() -> None:
    """The webcam sees the square ahead but not at 40 deg, where the fisheye still does."""
    webcam, fisheye = webcam_renderer(), Renderer(scene=CLEAN)
    for distance in (0.6, 1.5, 2.8):
        assert webcam.square_in_view(pose_seeing(0.0, distance))
        assert webcam.square_in_view(pose_seeing(20.0 if distance > 1 else 10.0, distance))
        assert not webcam.square_in_view(pose_seeing(40.0, distance))
        assert fisheye.square_in_view(pose_seeing(40.0, distance))
    assert not webcam.square_in_view(pose_seeing(0.0, 0.18))


@pytest.mark.parametrize('alpha, distance, position', [
    (0.0, 1.0, 0.0), (10.0, 0.6, -20.0), (-20.0, 2.0, 30.0)])
def test_webcam_corners_lie_where_the_model_projects_them(alpha, distance, position) -> None:
    """Through the webcam too, the painted square's corners are where the model puts them.

    The extreme fully orange pixel of a right-angled corner lies up to a pixel inside it along
    each axis (partly covered pixels are not pure orange): hence sqrt(2) px and a margin.
    """
    renderer = webcam_renderer()
    pose = pose_seeing(alpha, distance, position)
    assert renderer.square_in_view(pose)
    mask = cv2.inRange(renderer.render(pose), (0, 100, 200), (40, 140, 255))
    v, u = np.nonzero(mask)
    corners = renderer.corners_px(pose)
    centre = corners.mean(axis=0)
    for corner in corners:
        direction = (corner - centre) / np.linalg.norm(corner - centre)
        extreme = np.argmax(u * direction[0] + v * direction[1])
        assert np.linalg.norm(np.array([u[extreme], v[extreme]], float) - corner) <= 1.8
