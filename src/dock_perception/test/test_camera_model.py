"""The camera model: pixels to rays and back, for both distortion models; YAML files."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
import yaml

from dock_perception.camera_info_yaml import (dump_camera_info_yaml, load_camera_info_yaml,
                                              path_of_url, read_camera_info_yaml,
                                              write_camera_info_yaml)
from dock_perception.camera_model import CameraModel, fisheye_camera
from dock_perception.errors import CameraModelError
import perception_synthetic as synth

PINHOLE = CameraModel(640, 480, np.array([[400.0, 0, 320], [0, 410.0, 240], [0, 0, 1]]),
                      np.array([-0.2, 0.05, 0.001, -0.001, 0.0]), 'plumb_bob')
FISHEYE = CameraModel(640, 480, np.array([[204.0, 0, 319.5], [0, 204.0, 239.5], [0, 0, 1]]),
                      np.array([0.02, -0.01, 0.003, -0.001]), 'equidistant')


@pytest.mark.parametrize('camera', [PINHOLE, FISHEYE], ids=['plumb_bob', 'equidistant'])
def test_rays_invert_the_projection(camera: CameraModel) -> None:
    """A point projected to a pixel comes back as the unit ray towards it."""
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-0.5, 0.5, (50, 2)), rng.uniform(1.0, 3.0, 50)])
    rays = camera.rays(camera.project(points))
    expected = points / np.linalg.norm(points, axis=1, keepdims=True)
    np.testing.assert_allclose(rays, expected, atol=1e-6)


def test_fisheye_rays_reach_beyond_90_degrees() -> None:
    """An equidistant pixel 100 degrees off the axis gives a ray behind the image plane."""
    camera = fisheye_camera()
    angle = math.radians(100)
    pixel = np.array([[319.5 + 204.0 * angle, 239.5]])
    ray = camera.rays(pixel)[0]
    np.testing.assert_allclose(ray, [math.sin(angle), 0.0, math.cos(angle)], atol=1e-9)
    np.testing.assert_allclose(synth.project(ray[None, :]), pixel, atol=1e-9)


@pytest.mark.parametrize('kwargs, match', [
    ({'distortion_model': 'kannala'}, 'unsupported distortion model'),
    ({'d': np.zeros(3)}, 'takes'),
    ({'k': np.diag([0.0, 200.0, 1.0])}, 'focal lengths must be positive'),
    ({'k': np.eye(2)}, '3x3'),
    ({'k': np.diag([np.nan, 200.0, 1.0])}, 'K must be a finite 3x3 matrix'),
    ({'d': np.array([0.0, np.nan, 0.0, 0.0, 0.0])}, r'D must be finite, got \[0.0, nan'),
    ({'width': 0}, 'image size'),
])
def test_bad_camera_models_are_refused(kwargs: dict, match: str) -> None:
    """Unknown models, wrong coefficient counts, bad K or size raise CameraModelError."""
    args = {'width': 640, 'height': 480, 'k': np.diag([200.0, 200.0, 1.0]), 'd': np.zeros(5),
            'distortion_model': 'plumb_bob'} | kwargs
    with pytest.raises(CameraModelError, match=match):
        CameraModel(**args)


@pytest.mark.parametrize('camera', [PINHOLE, FISHEYE], ids=['plumb_bob', 'equidistant'])
def test_camera_info_yaml_round_trip(camera: CameraModel, tmp_path: pathlib.Path) -> None:
    """A written camera_info YAML reads back as the same model, in the standard layout."""
    path = tmp_path / 'camera.yaml'
    write_camera_info_yaml(path, camera, 'front')
    name, back = read_camera_info_yaml(path)
    assert name == 'front'
    np.testing.assert_allclose(back.k, camera.k)
    np.testing.assert_allclose(back.d, camera.d)
    assert (back.width, back.height, back.distortion_model) == (640, 480,
                                                               camera.distortion_model)
    doc = yaml.safe_load(path.read_text())
    assert doc['camera_matrix']['rows'] == 3 and doc['projection_matrix']['cols'] == 4
    assert doc['distortion_coefficients']['cols'] == camera.d.size


def test_reads_a_camera_calibration_parsers_file() -> None:
    """The YAML that ROS's camera_calibration writes (flow-style lists) is read."""
    text = """image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [430.2, 0, 306.7, 0, 430.9, 227.2, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.337, 0.096, 0.001, -0.0004, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [328.3, 0, 301.1, 0, 0, 388.9, 225.6, 0, 0, 0, 1, 0]
"""
    name, camera = load_camera_info_yaml(text)
    assert name == 'narrow_stereo'
    assert camera.k[0, 0] == pytest.approx(430.2) and camera.d[0] == pytest.approx(-0.337)
    assert load_camera_info_yaml(dump_camera_info_yaml(camera))[1].k[1, 2] == pytest.approx(
        227.2)


@pytest.mark.parametrize('text, match', [
    ('image_width: 640\nimage_height: 480\n', 'camera_matrix is missing'),
    ('[1, 2]', 'must be a mapping'),
    ('image_width: 640\n', 'image_width/image_height'),
    ('image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 2, cols: 2, data: [1, 2, 3, '
     '4]}\n', 'camera_matrix is'),
    (': : :', 'does not parse'),
])
def test_malformed_camera_info_yaml_is_refused(text: str, match: str) -> None:
    """Missing or misshapen entries raise CameraModelError saying which."""
    with pytest.raises(CameraModelError, match=match):
        load_camera_info_yaml(text)


def test_the_shipped_camera_file_is_dock_sims_fisheye() -> None:
    """config/camera_info_sim.yaml reads as the simulator's 180 px/rad equidistant camera."""
    path = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'camera_info_sim.yaml'
    name, camera = read_camera_info_yaml(path)
    assert (name, camera.distortion_model, camera.k[0, 0]) == ('dock_sim', 'equidistant', 180.0)


def test_camera_info_url_forms(tmp_path: pathlib.Path) -> None:
    """file:// URLs and plain paths name files; unknown schemes are refused clearly.

    package:// needs the ament index: test_nodes tests it.
    """
    assert path_of_url('file:///tmp/a%20b.yaml') == pathlib.Path('/tmp/a b.yaml')
    assert path_of_url('/tmp/c.yaml') == pathlib.Path('/tmp/c.yaml')
    with pytest.raises(CameraModelError, match="unsupported camera_info_url scheme 'http'.*"
                       'package://'):
        path_of_url('http://example.invalid/camera.yaml')
    with pytest.raises(CameraModelError, match='cannot read camera_info file'):
        read_camera_info_yaml(tmp_path / 'missing.yaml')
