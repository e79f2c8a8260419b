"""perception_node and camera_node in-process: outputs, stamps, and every bad input."""

from __future__ import annotations

import math
import os
import pathlib
import re
import subprocess
import time
from typing import Any, Callable, Iterator

import cv2
import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation
from dock_ros.params import ParamError
from dock_task.robot import ROBOT
from geometry_msgs.msg import PoseStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from dock_perception.camera_info_yaml import path_of_url, write_camera_info_yaml
from dock_perception.camera_model import fisheye_camera
from dock_perception.camera_node import CameraNode
from dock_perception.errors import CalibrationError, CameraModelError
from dock_perception.estimators import PaperCalibration, write_paper_calibration
from dock_perception.perception_node import PerceptionNode
from dock_perception.ros_conversions import bgr_to_image, model_to_camera_info
from dock_perception.throttle import KindThrottle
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
    debug = rig.listen('dock/debug_image', Image)  # reliable, as RViz subscribes
    assert rig.spin_until(lambda: node._debug_pub.get_subscription_count() > 0)
    pose = synth.pose_for(30, 1.2, 10)
    _feed(rig, node, _frame_msg(pose, 7))
    assert rig.spin_until(lambda: observations and poses and debug)
    obs = observations[0]
    alpha, distance = synth.truth(pose)
    assert obs.visible and not obs.partial and obs.header.stamp.sec == 7
    assert obs.header.frame_id == 'base_link'  # alpha and distance are from the robot centre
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


def _bad(kind: str, encoding: str = '16UC1') -> Image:
    msg = _frame_msg(synth.pose_for(0, 1.0, 0), 3)
    if kind == 'encoding':
        msg.encoding = encoding
    elif kind == 'step':
        msg.step = 100
    elif kind == 'size':
        msg.height = 479
    elif kind == 'empty':
        msg.height = msg.width = msg.step = 0
        msg.data = b''
    elif kind == 'no_rows':
        msg.height, msg.data = 0, b''
    elif kind == 'camera_mismatch':
        small = cv2.resize(synth.render(synth.pose_for(0, 1.0, 0)), (320, 240))
        msg = bgr_to_image(small, msg.header.stamp, 'cam')
    elif kind == 'huge':
        msg = bgr_to_image(np.zeros((3000, 4000, 3), np.uint8), msg.header.stamp, 'cam')
    return msg


ACCEPTED = 'accepted: bgr8, rgb8, mono8'


@pytest.mark.parametrize('kind, encoding, warning', [
    ('encoding', '16UC1', f"unsupported encoding '16UC1'; {ACCEPTED}"),
    ('encoding', 'BGR8', f"unsupported encoding 'BGR8'; {ACCEPTED}"),
    ('encoding', 'bgra8', f"unsupported encoding 'bgra8'; {ACCEPTED}"),
    ('encoding', 'yuv422', f"unsupported encoding 'yuv422'; {ACCEPTED}"),
    ('encoding', 'jpeg', f"unsupported encoding 'jpeg'; {ACCEPTED}"),
    ('encoding', '', f"unsupported encoding ''; {ACCEPTED}"),
    ('step', None, 'step 100 is shorter'),
    ('size', None, 'data holds'), ('empty', None, 'empty image: 0x0'),
    ('no_rows', None, 'empty image: 640x0'),
    ('camera_mismatch', None, '320x240 but camera_info says 640x480'),
    ('huge', None, '4000x3000 but camera_info says 640x480'),
])
def test_bad_images_are_warned_and_dropped(rig: Rig, kind: str, encoding: str | None,
                                           warning: str, monkeypatch: pytest.MonkeyPatch
                                           ) -> None:
    """Each bad image: a warning saying why, no observation; the next good frame works.

    An encoding that is only a case away from one accepted (BGR8), one with alpha (bgra8),
    none at all ('') or a compressed one (jpeg) is refused like 16UC1 or yuv422.
    """
    node = _perception(rig)
    warnings = []
    monkeypatch.setattr(node, '_warn', lambda kind, text: warnings.append(text))
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    _feed(rig, node, _bad(kind) if encoding is None else _bad(kind, encoding))
    rig.spin_until(lambda: bool(observations), timeout_s=0.3)
    assert observations == [] and len(warnings) == 1 and warning in warnings[0], warnings
    _feed(rig, node, _frame_msg(synth.pose_for(0, 1.0, 0), 4))
    assert rig.spin_until(lambda: bool(observations)) and observations[0].visible


@pytest.mark.parametrize('bgr', [synth.ORANGE_BGR, (0, 0, 0), (255, 255, 255)],
                         ids=['orange', 'black', 'white'])
def test_a_frame_of_one_colour_is_not_a_square(rig: Rig, bgr: tuple) -> None:
    """All orange, all black, all white: an observation with visible false, no crash."""
    node = _perception(rig)
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    frame = np.zeros((synth.HEIGHT, synth.WIDTH, 3), np.uint8)
    frame[:] = bgr
    _feed(rig, node, bgr_to_image(frame, Time(sec=5), 'cam'))
    assert rig.spin_until(lambda: bool(observations))
    assert not observations[0].visible and math.isnan(observations[0].distance)
    _feed(rig, node, _frame_msg(synth.pose_for(0, 1.0, 0), 6))
    assert rig.spin_until(lambda: len(observations) == 2) and observations[1].visible


def test_a_large_frame_with_its_own_camera_info_is_processed(rig: Rig) -> None:
    """A 4000x3000 frame and a camera_info of that size: the square found where it is.

    The frame is the 640x480 one scaled 6.25 times, the camera the same lens at that scale.
    """
    node = _perception(rig)
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    pose = synth.pose_for(20, 1.2, 5)
    large = cv2.resize(synth.render(pose, np.random.default_rng(0)), (4000, 3000),
                       interpolation=cv2.INTER_LINEAR)
    camera = fisheye_camera(4000, 3000, synth.FOCAL_PX * 6.25)
    node._on_camera_info(model_to_camera_info(camera, Time(sec=8), 'cam'))
    node._on_image_raw(bgr_to_image(large, Time(sec=8), 'cam'))
    assert rig.spin_until(lambda: bool(observations), timeout_s=20.0)
    alpha, distance = synth.truth(pose)
    assert observations[0].visible and observations[0].header.stamp.sec == 8
    assert observations[0].alpha == pytest.approx(alpha, abs=math.radians(1.0))
    assert observations[0].distance == pytest.approx(distance, rel=0.03)


def test_mono8_is_accepted_but_never_visible(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """A mono8 frame is read, said to carry no colour, and observed as not visible."""
    node = _perception(rig)
    warnings = []
    monkeypatch.setattr(node, '_warn', lambda kind, text: warnings.append(text))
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
    monkeypatch.setattr(node, '_warn', lambda kind, text: warnings.append(text))
    observations = rig.listen('dock/observation', DockObservation)
    node._on_camera_info(CameraInfo(width=640, height=480))
    node._on_image_raw(_frame_msg(synth.pose_for(0, 1.0, 0), 5))
    rig.spin_until(lambda: bool(observations), timeout_s=0.3)
    assert observations == []
    assert 'uncalibrated' in warnings[0] and 'no calibrated camera_info' in warnings[1]


def _logged_warnings(node: Node, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    emitted = []
    monkeypatch.setattr(node.get_logger(), 'warning', lambda text, **kw: emitted.append(text))
    return emitted


def test_throttled_warnings_per_kind(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """Ten bad frames of one kind log one warning; a fault of another kind is still logged."""
    node = _perception(rig, warn_period_s=60.0)
    emitted = _logged_warnings(node, monkeypatch)
    for _ in range(10):
        node._on_image_raw(_bad('encoding'))
    node._on_image_raw(_bad('step'))
    node._on_camera_info(CameraInfo(width=640, height=480))
    assert len(emitted) == 3, emitted
    assert "unsupported encoding '16UC1'" in emitted[0] and 'step 100' in emitted[1]
    assert 'uncalibrated' in emitted[2]


def test_a_kind_is_logged_again_after_the_period(rig: Rig,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """After warn_period_s the same kind is logged again, with how many were held back."""
    node = _perception(rig, warn_period_s=5.0)
    clock = [100.0]
    node._throttle = KindThrottle(node.params.warn_period_s, lambda: clock[0])
    emitted = _logged_warnings(node, monkeypatch)
    bad = _bad('encoding')
    for _ in range(3):
        node._on_image_raw(bad)
    clock[0] += 4.9
    node._on_image_raw(bad)
    clock[0] += 0.1
    node._on_image_raw(bad)
    assert len(emitted) == 2 and '(3 more of this kind were not logged)' in emitted[1]


def test_nan_distortion_is_reported_as_d(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """A camera_info whose D holds NaN is refused as a bad D, the K being fine."""
    node = _perception(rig)
    emitted = _logged_warnings(node, monkeypatch)
    info = model_to_camera_info(synth.CAMERA, Time(sec=1), 'cam')
    info.d = [0.0, math.nan, 0.0, 0.0]
    node._on_camera_info(info)
    assert len(emitted) == 1 and 'D must be finite' in emitted[0] and 'K must' not in emitted[0]
    assert node._camera is None


def _camera_info(**fields: Any) -> CameraInfo:
    info = model_to_camera_info(synth.CAMERA, Time(sec=1), 'cam')
    for name, value in fields.items():
        setattr(info, name, value)
    return info


K = [float(v) for v in synth.CAMERA.k.ravel()]


@pytest.mark.parametrize('fields, warning', [
    ({'k': [math.nan] + K[1:]}, 'K must be a finite 3x3 matrix'),
    ({'k': [0.0] * 9}, 'camera_info is uncalibrated: K is all zeros'),
    ({'k': [-204.0] + K[1:]}, 'focal lengths must be positive, got -204.0, 204.0'),
    ({'width': 0, 'height': 0}, 'image size must be positive, got 0x0'),
    ({'distortion_model': 'kannala_brandt'}, "unsupported distortion model 'kannala_brandt'; "
     'supported: equidistant, plumb_bob, rational_polynomial'),
], ids=['nan_k', 'zero_k', 'negative_fx', 'size_0', 'unknown_model'])
def test_a_bad_camera_info_keeps_the_previous_model(rig: Rig, fields: dict, warning: str,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """A camera_info that is no camera: warned, the model before it kept, observations go on."""
    node = _perception(rig)
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    node._on_camera_info(_camera_info())
    before = node._camera
    emitted = _logged_warnings(node, monkeypatch)
    node._on_camera_info(_camera_info(**fields))
    assert len(emitted) == 1 and emitted[0].startswith(f'ignoring camera_info: {warning}'), \
        emitted
    assert node._camera is before
    node._on_image_raw(_frame_msg(synth.pose_for(0, 1.0, 0), 2))
    assert rig.spin_until(lambda: bool(observations)) and observations[0].visible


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
    ({'estimator': 'magic'}, ParamError,
     "parameter estimator: got 'magic'; allowed: one of 'geometric', 'paper'"),
    ({'interpolation': 'cubic'}, ParamError, "allowed: one of 'linear', 'inverse'"),
    ({'square_size_m': 0.0}, ParamError, 'parameter square_size_m: got 0.0; allowed: a finite '
     'number > 0'),
    ({'square_size_m': math.nan}, ParamError, 'parameter square_size_m: got nan'),
    ({'camera_forward_m': 3.0}, ParamError, 'allowed: a finite number >= -1 <= 1'),
    ({'warn_period_s': 'often'}, ParamError, "parameter warn_period_s: got 'often'"),
])
def test_bad_parameters_stop_the_node(rig: Rig, params: dict, error: type,
                                      match: str) -> None:
    """A configuration that cannot work is refused at start, naming value and what is allowed."""
    with pytest.raises(error, match=re.escape(match)):
        _perception(rig, **params)


def test_parameters_defaults_and_typing(rig: Rig) -> None:
    """camera_forward_m defaults to the robot's geometry; an integer is taken for a float."""
    node = _perception(rig, square_size_m=1)
    assert node.params.square_size_m == 1.0 and isinstance(node.params.square_size_m, float)
    assert node.params.camera_forward_m == ROBOT.camera_forward_m
    descriptor = node.describe_parameter('estimator')
    assert descriptor.read_only and 'geometric' in descriptor.additional_constraints
    assert node.describe_parameter('camera_forward_m').floating_point_range[0].to_value == 1.0


def test_base_frame_id_names_the_observation_frame(rig: Rig) -> None:
    """base_frame_id:=robot1/base_link is the observation's frame_id; the stamp is the image's."""
    node = _perception(rig, base_frame_id='robot1/base_link')
    observations = rig.listen('dock/observation', DockObservation)
    rig.spin_until(lambda: node._observation_pub.get_subscription_count() > 0)
    _feed(rig, node, _frame_msg(synth.pose_for(0, 1.0, 0), 9))
    assert rig.spin_until(lambda: bool(observations))
    assert (observations[0].header.frame_id, observations[0].header.stamp.sec) == (
        'robot1/base_link', 9)


def test_camera_node_publishes_a_video_file(rig: Rig, tmp_path: pathlib.Path) -> None:
    """Frames of a file, resized, with a CameraInfo from camera_info_url of the same stamp."""
    video = tmp_path / 'v.avi'
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*'FFV1'), 10, (320, 240))
    for i in range(3):
        writer.write(np.full((240, 320, 3), 40 * i, np.uint8))
    writer.release()
    info = tmp_path / 'camera.yaml'
    write_camera_info_yaml(info, synth.CAMERA)
    images = rig.listen('camera/image_raw', Image)  # reliable, as RViz subscribes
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


def test_sensor_qos_follows_rep_2003(rig: Rig) -> None:
    """camera_node offers reliable images; perception subscribes best effort, debug reliable."""
    rig.add(CameraNode(context=rig.context, parameter_overrides=[
        Parameter('source', value='/dev/video99'), Parameter('reconnect_period_s', value=5.0)]))
    _perception(rig)
    probe = rig.probe

    def endpoints(topic: str, publishers: bool, node: str) -> list:
        infos = (probe.get_publishers_info_by_topic if publishers
                 else probe.get_subscriptions_info_by_topic)(topic)
        return [i for i in infos if i.node_name == node]

    topics = [('camera/image_raw', True, 'camera'), ('camera/camera_info', True, 'camera'),
              ('camera/image_raw', False, 'perception'),
              ('camera/camera_info', False, 'perception'),
              ('dock/debug_image', True, 'perception')]
    assert rig.spin_until(lambda: all(endpoints(*t) for t in topics))
    reliability = {t: endpoints(*t)[0].qos_profile.reliability for t in topics}
    assert reliability == {
        ('camera/image_raw', True, 'camera'): ReliabilityPolicy.RELIABLE,
        ('camera/camera_info', True, 'camera'): ReliabilityPolicy.RELIABLE,
        ('camera/image_raw', False, 'perception'): ReliabilityPolicy.BEST_EFFORT,
        ('camera/camera_info', False, 'perception'): ReliabilityPolicy.BEST_EFFORT,
        ('dock/debug_image', True, 'perception'): ReliabilityPolicy.RELIABLE,
    }
    assert endpoints('camera/image_raw', True, 'camera')[0].qos_profile.durability == \
        DurabilityPolicy.VOLATILE


def test_camera_info_url_package(rig: Rig, tmp_path: pathlib.Path) -> None:
    """package://dock_perception/config/... is the installed share file; no such package fails."""
    images = rig.listen('camera/image_raw', Image)
    infos = rig.listen('camera/camera_info', CameraInfo)
    video = tmp_path / 'v.avi'
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*'FFV1'), 10, (640, 480))
    writer.write(np.zeros((480, 640, 3), np.uint8))
    writer.release()
    node = rig.add(CameraNode(context=rig.context, parameter_overrides=[
        Parameter('source', value=str(video)), Parameter('rate_hz', value=50.0),
        Parameter('camera_info_url',
                  value='package://dock_perception/config/camera_info_sim.yaml')]))
    assert node._model.distortion_model == 'equidistant' and node._model.k[0, 0] == 180.0
    assert rig.spin_until(lambda: images and infos)
    with pytest.raises(CameraModelError, match="no installed ROS package 'no_such_pkg'"):
        path_of_url('package://no_such_pkg/camera.yaml')


@pytest.mark.parametrize('params, fragments', [
    ({'rate_hz': 0.0}, ('parameter rate_hz: got 0.0; allowed: a finite number > 0 <= 1000',)),
    ({'width': -1}, ('parameter width:', '-1', 'allowed: an integer >= 0 <= 16384')),
    ({'loop': 'yes'}, ("parameter loop: got 'yes'; allowed: true or false",)),
])
def test_camera_node_refuses_bad_parameters(rig: Rig, params: dict, fragments: tuple) -> None:
    """A bad camera parameter is refused at start, naming the value and what is allowed."""
    with pytest.raises(ParamError) as refusal:
        CameraNode(context=rig.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
    assert all(f in str(refusal.value) for f in fragments), refusal.value


INSTALL = pathlib.Path(__file__).resolve().parents[3] / 'install' / 'dock_perception' / 'lib' \
    / 'dock_perception'


@pytest.mark.parametrize('executable, args, message', [
    ('perception_node', ['-p', 'estimator:=magic'],
     "cannot start: parameter estimator: got 'magic'; allowed: one of 'geometric', 'paper'"),
    ('perception_node', ['-p', 'estimator:=paper'],
     'cannot start: estimator:=paper needs calibration_file'),
    ('camera_node', ['-p', 'rate_hz:=-5'], 'cannot start: parameter rate_hz: got -5.0'),
    ('camera_node', ['-p', 'camera_info_url:=http://example.invalid/c.yaml'],
     "cannot start: unsupported camera_info_url scheme 'http'"),
])
def test_bad_configuration_exits_2_with_one_fatal_line(executable: str, args: list,
                                                       message: str) -> None:
    """The executable refuses a bad configuration: one FATAL line naming it, exit code 2."""
    env = dict(os.environ, ROS_DOMAIN_ID='77', RCUTILS_COLORIZED_OUTPUT='0')
    result = subprocess.run([str(INSTALL / executable), '--ros-args', *args], env=env,
                            capture_output=True, text=True, timeout=60)
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    fatal = [line for line in output.splitlines() if 'FATAL' in line]
    assert len(fatal) == 1 and message in fatal[0], output
    assert 'Traceback' not in output
