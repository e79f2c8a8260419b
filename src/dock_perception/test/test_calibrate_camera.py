"""calibrate_camera: known intrinsics recovered from rendered chessboard views."""

from __future__ import annotations

import math
import pathlib

import cv2
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from dock_perception.calibrate_camera import main
from dock_perception.camera_info_yaml import path_of_url, read_camera_info_yaml
from dock_perception.camera_model import CameraModel

WIDTH, HEIGHT = 640, 480
BOARD = (9, 6)
SQUARE_M = 0.03
PINHOLE = CameraModel(WIDTH, HEIGHT, np.array([[420.0, 0, 322.0], [0, 415.0, 238.0],
                                               [0, 0, 1]]),
                      np.array([-0.12, 0.03, 0.001, -0.0005, 0.0]), 'plumb_bob')
FISHEYE = CameraModel(WIDTH, HEIGHT, np.array([[200.0, 0, 318.0], [0, 201.0, 241.0],
                                               [0, 0, 1]]),
                      np.array([0.05, -0.01, 0.002, 0.0]), 'equidistant')
# (tilt about x, tilt about y, roll, centre right, centre down) in degrees and metres, at a
# distance that fills about half the image: views from several angles over the whole image.
POSES = [(0, 0, 0, 0.0, 0.0), (25, 0, 5, -0.08, 0.05), (-25, 10, -5, 0.08, -0.05),
         (0, 30, 0, -0.1, -0.06), (10, -30, 10, 0.1, 0.06), (-20, -20, 0, -0.05, 0.07),
         (20, 20, -10, 0.06, -0.07), (5, -10, 30, 0.0, 0.0), (-30, 0, 0, 0.03, 0.02),
         (15, 25, 15, -0.07, 0.0)]
SUPERSAMPLE = 4


def _rotation(tilt_x: float, tilt_y: float, roll: float) -> np.ndarray:
    ax, ay, az = (math.radians(v) for v in (tilt_x, tilt_y, roll))
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rz = np.array([[math.cos(az), -math.sin(az), 0], [math.sin(az), math.cos(az), 0], [0, 0, 1]])
    return rx @ ry @ rz


def _project(camera: CameraModel, points: np.ndarray, rotation: np.ndarray,
             translation: np.ndarray) -> np.ndarray:
    """Board points (N, 3) to pixels with OpenCV's own projection of the camera's model."""
    rvec, _ = cv2.Rodrigues(rotation)
    if camera.fisheye:
        pixels, _ = cv2.fisheye.projectPoints(points.reshape(-1, 1, 3), rvec,
                                              translation.reshape(3, 1), camera.k, camera.d)
    else:
        pixels, _ = cv2.projectPoints(points, rvec, translation, camera.k, camera.d)
    return pixels.reshape(-1, 2)


def _edge_points(x0: float, y0: float, x1: float, y1: float, per_edge: int = 16) -> np.ndarray:
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    t = np.linspace(0, 1, per_edge, endpoint=False)[:, None]
    return np.vstack([np.hstack([a + t * (np.subtract(b, a)), np.zeros_like(t)])
                      for a, b in zip(corners, corners[1:] + corners[:1])])


def render_view(camera: CameraModel, pose: tuple) -> np.ndarray:
    """A grey image of a 10x7-square chessboard on a white card, seen from pose."""
    tilt_x, tilt_y, roll, right, down = pose
    distance = 0.55 if not camera.fisheye else 0.35
    rotation = _rotation(tilt_x, tilt_y, roll)
    centre = np.array([(BOARD[0] - 1) / 2, (BOARD[1] - 1) / 2, 0.0]) * SQUARE_M
    translation = np.array([right, down, distance]) - rotation @ centre
    f = SUPERSAMPLE
    canvas = np.full((HEIGHT * f, WIDTH * f), 90, np.uint8)

    def fill(x0: float, y0: float, x1: float, y1: float, value: int) -> None:
        pixels = _project(camera, _edge_points(x0, y0, x1, y1), rotation, translation)
        fine = np.round(((pixels + 0.5) * f - 0.5) * 8).astype(np.int32)
        cv2.fillPoly(canvas, [fine.reshape(-1, 1, 2)], value, cv2.LINE_8, shift=3)

    s = SQUARE_M
    fill(-2 * s, -2 * s, (BOARD[0] + 1) * s, (BOARD[1] + 1) * s, 235)
    for a in range(-1, BOARD[0]):
        for b in range(-1, BOARD[1]):
            if (a + b) % 2 == 0:
                fill(a * s, b * s, (a + 1) * s, (b + 1) * s, 20)
    image = cv2.resize(canvas, (WIDTH, HEIGHT), interpolation=cv2.INTER_AREA)
    corners = _project(camera, _edge_points(-2 * s, -2 * s, (BOARD[0] + 1) * s,
                                            (BOARD[1] + 1) * s), rotation, translation)
    assert np.all(corners > 0) and np.all(corners < (WIDTH, HEIGHT)), pose
    return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)


def _write_views(folder: pathlib.Path, camera: CameraModel, poses: list = POSES) -> None:
    folder.mkdir()
    for i, pose in enumerate(poses):
        cv2.imwrite(str(folder / f'view{i:02d}.png'), render_view(camera, pose))


@pytest.mark.parametrize('camera, model', [(PINHOLE, 'pinhole'), (FISHEYE, 'fisheye')],
                         ids=['plumb_bob', 'equidistant'])
def test_recovers_known_intrinsics(camera: CameraModel, model: str, tmp_path: pathlib.Path,
                                   capsys: pytest.CaptureFixture) -> None:
    """fx, fy, cx, cy within 1% of the rendering camera, in a YAML that camera_node reads."""
    _write_views(tmp_path / 'views', camera)
    out = tmp_path / 'camera.yaml'
    args = ['--board', '9x6', '--square-m', str(SQUARE_M), '--model', model, '--out', str(out)]
    source = str(tmp_path / 'views') if model == 'pinhole' else str(tmp_path / 'views' / '*.png')
    assert main(['--images', source] + args) == 0
    assert f'from {len(POSES)} of {len(POSES)} views' in capsys.readouterr().out
    name, found = read_camera_info_yaml(path_of_url(f'file://{out}'))
    assert found.distortion_model == camera.distortion_model and (found.width,
                                                                  found.height) == (640, 480)
    for (i, j) in ((0, 0), (1, 1), (0, 2), (1, 2)):
        assert found.k[i, j] == pytest.approx(camera.k[i, j], rel=0.01), (i, j, found.k)
    assert found.d[0] == pytest.approx(camera.d[0], abs=0.03)


def _bag(path: pathlib.Path, frames: list[np.ndarray]) -> None:
    store = get_typestore(Stores.ROS2_JAZZY)
    image_t = store.types['sensor_msgs/msg/Image']
    header_t, time_t = store.types['std_msgs/msg/Header'], store.types[
        'builtin_interfaces/msg/Time']
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        images = writer.add_connection('/camera/image_raw', image_t.__msgtype__, typestore=store)
        for i, frame in enumerate(frames):
            msg = image_t(header=header_t(stamp=time_t(sec=i, nanosec=0), frame_id='cam'),
                          height=HEIGHT, width=WIDTH, encoding='bgr8', is_bigendian=0,
                          step=WIDTH * 3, data=frame.reshape(-1))
            writer.write(images, i * 10**9, store.serialize_cdr(msg, image_t.__msgtype__))


def test_calibrates_from_a_bag(tmp_path: pathlib.Path) -> None:
    """A bag's camera/image_raw, views without the board skipped, gives the camera too."""
    frames = [render_view(PINHOLE, pose) for pose in POSES[:7]]
    frames.insert(3, np.full((HEIGHT, WIDTH, 3), 90, np.uint8))
    _bag(tmp_path / 'bag', frames)
    out = tmp_path / 'camera.yaml'
    assert main(['--bag', str(tmp_path / 'bag'), '--square-m', str(SQUARE_M),
                 '--out', str(out)]) == 0
    _, found = read_camera_info_yaml(out)
    np.testing.assert_allclose(np.diag(found.k)[:2], np.diag(PINHOLE.k)[:2], rtol=0.01)


def test_refuses_what_cannot_calibrate(tmp_path: pathlib.Path,
                                       capsys: pytest.CaptureFixture) -> None:
    """Too few views, no images, not a bag, a bad board: exit 2 saying why."""
    _write_views(tmp_path / 'few', PINHOLE, POSES[:3])
    (tmp_path / 'empty').mkdir()
    out = ['--out', str(tmp_path / 'c.yaml')]
    cases = [(['--images', str(tmp_path / 'few')], 'found in 3 view(s); calibration needs at '
              'least 5'),
             (['--images', str(tmp_path / 'empty')], 'no image files at'),
             (['--bag', str(tmp_path / 'empty')], 'is not a readable rosbag2 bag')]
    for argv, message in cases:
        assert main(argv + out) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / 'c.yaml').exists()
    with pytest.raises(SystemExit) as exit_info:
        main(['--images', str(tmp_path / 'few'), '--board', '9by6'] + out)
    assert exit_info.value.code == 2 and 'COLSxROWS' in capsys.readouterr().err
