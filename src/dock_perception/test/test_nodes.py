"""perception_node and camera_node in-process: outputs, stamps, and every bad input."""

from __future__ import annotations

import math
import pathlib
import time
from typing import Any, Callable, Iterator

import cv2
import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation
from geometry_msgs.msg import PoseStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image

from dock_perception.camera_info_yaml import write_camera_info_yaml
from dock_perception.camera_node import CameraNode
from dock_perception.errors import CalibrationError
from dock_perception.estimators import PaperCalibration, write_paper_calibration
from dock_perception.perception_node import PerceptionNode
from dock_perception.ros_conversions import bgr_to_image, model_to_camera_info
import perception_synthetic as synth


class Rig:
    """A node under test and a probe node on one executor in a context of their own."""

    def __init__(self, context: Context) -> None:
        self.context = context
        self.probe = Node('probe', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.probe)
        self.received: dict[str, list] = {}

    def add(self, node: Node) -> Node:
        self.executor.add_node(node)
        return node

    def listen(self, topic: str, msg_type: Any, qos: Any = 10) -> list:
        box = self.received.setdefault(topic, [])
        self.probe.create_subscription(msg_type, topic, box.append, qos)
        return box

    def spin_until(self, condition: Callable[[], bool], timeout_s: float = 5.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
        return condition()


@pytest.fixture
def rig() -> Iterator[Rig]:
    """A fresh context with a probe; everything is destroyed afterwards."""
    context = Context()
    rclpy.init(context=context)
    r = Rig(context)
    try:
        yield r
    finally:
        for node in list(r.executor.get_nodes()):
            node.destroy_node()
        r.executor.shutdown()
        rclpy.try_shutdown(context=context)


def _perception(rig: Rig, **params: Any) -> PerceptionNode:
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return rig.add(PerceptionNode(context=rig.context, parameter_overrides=overrides))


def _frame_msg(pose, sec: int, **render: Any) -> Image:
    stamp = Time(sec=sec)
    return bgr_to_image(synth.render(pose, np.random.default_rng(sec), **render), stamp, 'cam')


def _feed(rig: Rig, node: PerceptionNode, image: Image, info: bool = True) -> None:
    if info:
        node._on_camera_info(model_to_camera_info(synth.CAMERA, image.header.stamp, 'cam'))
    node._on_image_raw(image)


def test_observation_pose_and_debug_image(rig: Rig) -> None:
    """A frame with the square: observation with its stamp and the truth, pose, debug image."""
    node = _perception(rig)
    observations = rig.listen('dock/observation', DockObservation)
    poses = rig.listen('detected_dock_pose', PoseStamped)
    debug = rig.listen('dock/debug_image', Image, qos_profile_sensor_data)
    assert rig.spin_until(lambda: node._debug_pub.get_subscription_count() > 0)
    pose = synth.pose_for(30, 1.2, 10)
    _feed(rig, node, _frame_msg(pose, 7))
    assert rig.spin_until(lambda: observations and poses and debug)
    obs = observations[0]
    alpha, distance = synth.truth(pose)
    assert obs.visible and not obs.partial and obs.header.stamp.sec == 7
    assert obs.alpha == pytest.approx(alpha, abs=math.radians(0.3))
    assert obs.distance == pytest.approx(distance, rel=0.015)
    assert poses[0].header.frame_id == 'cam' and poses[0].pose.position.z > 0.5
    assert (debug[0].width, debug[0].height, debug[0].encoding) == (640, 480, 'bgr8')


def test_no_square_is_not_visible(rig: Rig) -> None:
    """A frame without the square gives visible false and NaNs, never the last values."""
    node = _perception(rig)
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    _feed(rig, node, _frame_msg(synth.pose_for(0, 1.0, 0), 1))
    _feed(rig, node, _frame_msg(synth.pose_for(0, 1.0, 0), 2, square=False))
    assert rig.spin_until(lambda: len(observations) == 2)
    assert observations[0].visible and not observations[1].visible
    assert math.isnan(observations[1].alpha) and observations[1].header.stamp.sec == 2


def _bad(kind: str) -> Image:
    msg = _frame_msg(synth.pose_for(0, 1.0, 0), 3)
    if kind == 'encoding':
        msg.encoding = '16UC1'
    elif kind == 'step':
        msg.step = 100
    elif kind == 'size':
        msg.height = 479
    elif kind == 'empty':
        msg.height = msg.width = msg.step = 0
        msg.data = b''
    elif kind == 'camera_mismatch':
        small = cv2.resize(synth.render(synth.pose_for(0, 1.0, 0)), (320, 240))
        msg = bgr_to_image(small, msg.header.stamp, 'cam')
    return msg


@pytest.mark.parametrize('kind, warning', [
    ('encoding', "unsupported encoding '16UC1'"), ('step', 'step 100 is shorter'),
    ('size', 'data holds'), ('empty', 'empty image'),
    ('camera_mismatch', '320x240 but camera_info says 640x480'),
])
def test_bad_images_are_warned_and_dropped(rig: Rig, kind: str, warning: str,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """Each bad image: a warning saying why, no observation; the next good frame works."""
    node = _perception(rig)
    warnings = []
    monkeypatch.setattr(node, '_warn', warnings.append)
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    _feed(rig, node, _bad(kind))
    rig.spin_until(lambda: bool(observations), timeout_s=0.3)
    assert observations == [] and len(warnings) == 1 and warning in warnings[0]
    _feed(rig, node, _frame_msg(synth.pose_for(0, 1.0, 0), 4))
    assert rig.spin_until(lambda: bool(observations)) and observations[0].visible


def test_mono8_is_accepted_but_never_visible(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """A mono8 frame is read, said to carry no colour, and observed as not visible."""
    node = _perception(rig)
    warnings = []
    monkeypatch.setattr(node, '_warn', warnings.append)
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    grey = cv2.cvtColor(synth.render(synth.pose_for(0, 1.0, 0)), cv2.COLOR_BGR2GRAY)
    msg = Image(height=480, width=640, encoding='mono8', step=640, data=grey.tobytes())
    _feed(rig, node, msg)
    assert rig.spin_until(lambda: bool(observations))
    assert not observations[0].visible and 'no colour' in warnings[0]


def test_missing_camera_info_is_warned(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """The geometric estimator without camera_info (or an uncalibrated one) publishes nothing."""
    node = _perception(rig)
    warnings = []
    monkeypatch.setattr(node, '_warn', warnings.append)
    observations = rig.listen('dock/observation', DockObservation)
    node._on_camera_info(CameraInfo(width=640, height=480))
    node._on_image_raw(_frame_msg(synth.pose_for(0, 1.0, 0), 5))
    rig.spin_until(lambda: bool(observations), timeout_s=0.3)
    assert observations == []
    assert 'uncalibrated' in warnings[0] and 'no calibrated camera_info' in warnings[1]


def test_throttled_warnings(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """Ten bad frames in a row log one warning, not ten."""
    node = _perception(rig, warn_period_s=60.0)
    logger = node.get_logger()
    original, emitted = logger.warning, []
    monkeypatch.setattr(logger, 'warning',
                        lambda text, **kw: emitted.append(original(text, **kw)))
    for _ in range(10):
        node._on_image_raw(_bad('encoding'))
    assert len(emitted) == 10 and emitted.count(True) == 1


def test_paper_estimator(rig: Rig, tmp_path: pathlib.Path) -> None:
    """estimator:=paper reads the calibration and publishes its distance, without a camera."""
    path = tmp_path / 'c.yaml'
    write_paper_calibration(path, PaperCalibration(46.0, 46.0, 22.0, 22.0))
    node = _perception(rig, estimator='paper', calibration_file=str(path))
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    node._on_image_raw(_frame_msg(synth.pose_for(0, 1.0, 0), 6))
    assert rig.spin_until(lambda: bool(observations))
    assert observations[0].visible and observations[0].distance == pytest.approx(1.0, rel=0.05)


@pytest.mark.parametrize('params, error, match', [
    ({'estimator': 'paper'}, CalibrationError, 'needs calibration_file'),
    ({'estimator': 'magic'}, ValueError, 'estimator must be one of'),
    ({'interpolation': 'cubic'}, ValueError, 'interpolation must be one of'),
    ({'square_size_m': 0.0}, ValueError, 'square_size_m must be positive'),
])
def test_bad_parameters_stop_the_node(rig: Rig, params: dict, error: type,
                                      match: str) -> None:
    """A configuration that cannot work is refused at start, saying why."""
    with pytest.raises(error, match=match):
        _perception(rig, **params)


def test_camera_node_publishes_a_video_file(rig: Rig, tmp_path: pathlib.Path) -> None:
    """Frames of a file, resized, with a CameraInfo from camera_info_url of the same stamp."""
    video = tmp_path / 'v.avi'
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*'FFV1'), 10, (320, 240))
    for i in range(3):
        writer.write(np.full((240, 320, 3), 40 * i, np.uint8))
    writer.release()
    info = tmp_path / 'camera.yaml'
    write_camera_info_yaml(info, synth.CAMERA)
    images = rig.listen('camera/image_raw', Image, qos_profile_sensor_data)
    infos = rig.listen('camera/camera_info', CameraInfo, qos_profile_sensor_data)
    rig.add(CameraNode(context=rig.context, parameter_overrides=[
        Parameter('source', value=str(video)), Parameter('rate_hz', value=50.0),
        Parameter('camera_info_url', value=f'file://{info}'),
        Parameter('frame_id', value='front')]))
    assert rig.spin_until(lambda: len(images) >= 4 and len(infos) >= 4)
    assert (images[0].width, images[0].height, images[0].header.frame_id) == (640, 480,
                                                                             'front')
    assert infos[0].distortion_model == 'equidistant' and infos[0].k[0] == 204.0
    stamps = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in images}
    assert (infos[0].header.stamp.sec, infos[0].header.stamp.nanosec) in stamps


def test_camera_node_survives_a_missing_device(rig: Rig,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """A source that cannot be opened is logged as such and retried; nothing is published."""
    node = CameraNode(context=rig.context, parameter_overrides=[
        Parameter('source', value='/dev/video99'), Parameter('rate_hz', value=50.0),
        Parameter('reconnect_period_s', value=0.1)])
    errors = []
    monkeypatch.setattr(node.get_logger(), 'error', lambda text, **kw: errors.append(text))
    rig.add(node)
    images = rig.listen('camera/image_raw', Image, qos_profile_sensor_data)
    rig.spin_until(lambda: len(errors) >= 3, timeout_s=3.0)
    assert len(errors) >= 3 and images == []
    assert "cannot open device '/dev/video99'" in errors[0] and 'retrying every 0.1 s' in errors[0]
