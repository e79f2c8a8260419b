"""calibrate: the paper's 1 m / 2 m calibration from images and from bag snippets."""

from __future__ import annotations

import pathlib

import cv2
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from dock_perception.calibrate import main
from dock_perception.camera_info_yaml import read_camera_info_yaml
from dock_perception.estimators import PaperEstimator, read_paper_calibration
from dock_perception.square_detector import SquareDetector
import perception_synthetic as synth


def _png(path: pathlib.Path, distance_m: float) -> pathlib.Path:
    cv2.imwrite(str(path), synth.render(synth.pose_for(0, distance_m, 0),
                                        np.random.default_rng(0)))
    return path


def test_calibrate_from_two_images(tmp_path: pathlib.Path,
                                   capsys: pytest.CaptureFixture) -> None:
    """The file it writes makes the paper estimator say 1 m and 2 m on the two views."""
    near, far = _png(tmp_path / 'near.png', 1.0), _png(tmp_path / 'far.png', 2.0)
    out = tmp_path / 'calibration.yaml'
    assert main(['--near', str(near), '--far', str(far), '--out', str(out)]) == 0
    assert 'rows' in capsys.readouterr().out
    calibration = read_paper_calibration(out)
    assert calibration.near_rows > 1.8 * calibration.far_rows
    linear, inverse = PaperEstimator(calibration), PaperEstimator(calibration, 'inverse')
    for path, expected in ((near, 1.0), (far, 2.0)):
        detection = SquareDetector().detect(cv2.imread(str(path)))
        assert linear.estimate(detection).distance_m == pytest.approx(expected, rel=0.02)
    mid = SquareDetector().detect(cv2.imread(str(_png(tmp_path / 'mid.png', 1.5))))
    assert inverse.estimate(mid).distance_m == pytest.approx(1.5, rel=0.05)
    assert linear.estimate(mid).distance_m > 1.6  # size goes as 1 / distance, not linearly


def test_calibrate_reports_bad_views(tmp_path: pathlib.Path,
                                     capsys: pytest.CaptureFixture) -> None:
    """A missing file, a view without the square, or swapped views: exit 2 and why."""
    near, far = _png(tmp_path / 'near.png', 1.0), _png(tmp_path / 'far.png', 2.0)
    empty = tmp_path / 'empty.png'
    cv2.imwrite(str(empty), np.full((480, 640, 3), 200, np.uint8))
    out = str(tmp_path / 'c.yaml')
    cases = [(['--near', str(tmp_path / 'x.png'), '--far', str(far)], 'no such image file'),
             (['--near', str(empty), '--far', str(far)], 'found in none of 1 frame'),
             (['--near', str(far), '--far', str(near)], 'smaller in the far image')]
    for argv, message in cases:
        assert main(argv + ['--out', out]) == 2
        assert message in capsys.readouterr().err


def _bag(path: pathlib.Path, distance_m: float) -> pathlib.Path:
    store = get_typestore(Stores.ROS2_JAZZY)
    image_t, info_t = store.types['sensor_msgs/msg/Image'], store.types[
        'sensor_msgs/msg/CameraInfo']
    header_t, time_t = store.types['std_msgs/msg/Header'], store.types[
        'builtin_interfaces/msg/Time']
    roi_t = store.types['sensor_msgs/msg/RegionOfInterest']
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        images = writer.add_connection('/camera/image_raw', image_t.__msgtype__, typestore=store)
        infos = writer.add_connection('/camera/camera_info', info_t.__msgtype__,
                                      typestore=store)
        model = synth.CAMERA
        for i in range(3):
            header = header_t(stamp=time_t(sec=i, nanosec=0), frame_id='cam')
            frame = synth.render(synth.pose_for(0, distance_m, 0), np.random.default_rng(i))
            image = image_t(header=header, height=480, width=640, encoding='bgr8',
                            is_bigendian=0, step=640 * 3, data=frame.reshape(-1))
            info = info_t(header=header, height=480, width=640, distortion_model='equidistant',
                          d=model.d.copy(), k=model.k.ravel(), r=np.eye(3).ravel(),
                          p=np.hstack([model.k, np.zeros((3, 1))]).ravel(), binning_x=0,
                          binning_y=0, roi=roi_t(x_offset=0, y_offset=0, height=0, width=0,
                                                 do_rectify=False))
            writer.write(images, i * 10**9, store.serialize_cdr(image, image_t.__msgtype__))
            writer.write(infos, i * 10**9, store.serialize_cdr(info, info_t.__msgtype__))
    return path


def test_calibrate_from_bag_snippets(tmp_path: pathlib.Path) -> None:
    """From two bags: the calibration, and the bag's CameraInfo as camera_info YAML."""
    near, far = _bag(tmp_path / 'near', 1.0), _bag(tmp_path / 'far', 2.0)
    out, camera_out = tmp_path / 'c.yaml', tmp_path / 'camera.yaml'
    assert main(['--near', str(near), '--far', str(far), '--out', str(out),
                 '--camera-info-out', str(camera_out)]) == 0
    calibration = read_paper_calibration(out)
    assert calibration.near_columns > 1.8 * calibration.far_columns
    _, camera = read_camera_info_yaml(camera_out)
    assert camera.distortion_model == 'equidistant'
    np.testing.assert_allclose(camera.k, synth.CAMERA.k)
