"""Image buffers and messages to core types and back; each bad image tried."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import Header

from dock_perception.camera_model import fisheye_camera
from dock_perception.errors import CameraModelError, FrameError
from dock_perception.estimators import Estimate
from dock_perception.frames import decode_image
from dock_perception.ros_conversions import (bgr_to_image, camera_info_to_model, image_to_bgr,
                                             model_to_camera_info, observation, pose_stamped,
                                             quaternion_of)

BGR = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)


def _padded(pixels: np.ndarray, step: int) -> bytes:
    rows = pixels.reshape(pixels.shape[0], -1)
    pad = np.zeros((rows.shape[0], step - rows.shape[1]), np.uint8)
    return np.hstack([rows, pad]).tobytes()


def test_bgr8_with_row_padding() -> None:
    """Padding at the end of each row (step > width * 3) is dropped."""
    assert np.array_equal(decode_image(4, 5, 'bgr8', 16, _padded(BGR, 16)), BGR)


def test_rgb8_and_mono8_become_bgr8() -> None:
    """rgb8 is reordered; mono8 is copied into the three channels."""
    assert np.array_equal(decode_image(4, 5, 'rgb8', 15, BGR[..., ::-1].tobytes()), BGR)
    mono = BGR[..., 0]
    out = decode_image(4, 5, 'mono8', 5, mono.tobytes())
    assert out.shape == (4, 5, 3) and np.array_equal(out[..., 2], mono)


@pytest.mark.parametrize('args, match', [
    ((4, 5, 'yuv422', 10, bytes(40)), "unsupported encoding 'yuv422'"),
    ((4, 5, '16UC1', 10, bytes(40)), 'unsupported encoding'),
    ((0, 0, 'bgr8', 0, b''), 'empty image'),
    ((4, 5, 'bgr8', 12, bytes(48)), 'step 12 is shorter'),
    ((4, 5, 'bgr8', 15, bytes(59)), 'data holds 59 bytes'),
])
def test_bad_buffers_are_refused(args: tuple, match: str) -> None:
    """Unsupported encodings, empty frames, short steps and wrong sizes raise FrameError."""
    with pytest.raises(FrameError, match=match):
        decode_image(*args)


def test_image_message_round_trip() -> None:
    """bgr_to_image then image_to_bgr gives the array back, with stamp and frame."""
    header = Header(frame_id='cam')
    msg = bgr_to_image(BGR, header.stamp, 'cam')
    assert (msg.encoding, msg.step, msg.header.frame_id) == ('bgr8', 15, 'cam')
    assert np.array_equal(image_to_bgr(msg), BGR)


def test_camera_info_round_trip_and_uncalibrated() -> None:
    """A model survives CameraInfo; an all-zero K (uncalibrated) is refused."""
    model = fisheye_camera(640, 480, 180.0)
    back = camera_info_to_model(model_to_camera_info(model, Header().stamp, 'cam'))
    np.testing.assert_allclose(back.k, model.k)
    assert back.distortion_model == 'equidistant'
    with pytest.raises(CameraModelError, match='uncalibrated'):
        camera_info_to_model(CameraInfo(width=640, height=480))
    unnamed = CameraInfo(width=640, height=480, k=model.k.ravel().tolist())
    assert camera_info_to_model(unnamed).distortion_model == 'plumb_bob'
    unnamed.d = [0.1, 0.0, 0.0, 0.0, 0.0]
    with pytest.raises(CameraModelError, match="unsupported distortion model ''"):
        camera_info_to_model(unnamed)


def test_observation_messages() -> None:
    """No estimate: visible false and NaNs; an estimate: its values, the image's stamp."""
    header = Header(frame_id='cam')
    header.stamp.sec, header.stamp.nanosec = 12, 345
    empty = observation(header, None, 'base_link')
    assert not empty.visible and math.isnan(empty.alpha) and math.isnan(empty.distance)
    full = observation(header, Estimate(0.25, 1.5, True), 'robot/base_link')
    assert full.visible and full.partial and full.header.stamp.nanosec == 345
    assert (full.header.stamp.sec, full.header.frame_id) == (12, 'robot/base_link')
    assert empty.header.frame_id == 'base_link' and header.frame_id == 'cam'
    assert full.alpha == pytest.approx(0.25) and full.distance == pytest.approx(1.5)


def test_pose_and_quaternion() -> None:
    """The pose carries PnP's position; a quarter turn about z is (0, 0, sin 45, cos 45)."""
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(quaternion_of(turn), [0, 0, math.sqrt(0.5), math.sqrt(0.5)])
    np.testing.assert_allclose(quaternion_of(np.eye(3)), [0, 0, 0, 1])
    msg = pose_stamped(Header(frame_id='cam'), Estimate(0.0, 1.0, False,
                                                        np.array([0.1, 0.0, 0.9]), turn))
    assert msg.pose.position.x == pytest.approx(0.1) and msg.header.frame_id == 'cam'
    assert pose_stamped(Header(), Estimate(0.0, 1.0, True)) is None
