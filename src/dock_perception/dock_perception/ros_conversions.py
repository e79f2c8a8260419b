"""Messages to and from the core types: Image, CameraInfo, DockObservation, PoseStamped."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from dock_perception.camera_model import CameraModel
from dock_perception.errors import CameraModelError
from dock_perception.estimators import Estimate
from dock_perception.frames import decode_image

__all__ = ['bgr_to_image', 'camera_info_to_model', 'image_to_bgr', 'model_to_camera_info',
           'observation', 'pose_stamped', 'quaternion_of']


def image_to_bgr(msg: Image) -> np.ndarray:
    """Return a bgr8 array for an Image; raise FrameError when it cannot be read."""
    return decode_image(msg.height, msg.width, msg.encoding, msg.step, msg.data)


def bgr_to_image(bgr: np.ndarray, stamp: Time, frame_id: str) -> Image:
    """Return a bgr8 Image message holding an HxWx3 uint8 array."""
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(bgr.shape[0]), int(bgr.shape[1])
    msg.encoding = 'bgr8'
    msg.is_bigendian = 0
    msg.step = msg.width * 3
    msg.data = np.ascontiguousarray(bgr).tobytes()
    return msg


def camera_info_to_model(msg: CameraInfo) -> CameraModel:
    """Return the camera model of a CameraInfo; raise CameraModelError if it has none."""
    k = np.asarray(msg.k, dtype=np.float64).reshape(3, 3)
    if not np.any(k):
        raise CameraModelError('camera_info is uncalibrated: K is all zeros')
    d = np.asarray(msg.d, np.float64)
    model = msg.distortion_model
    if not model and not np.any(d):  # some drivers name no model for an undistorted camera
        model = 'plumb_bob'
    return CameraModel(int(msg.width), int(msg.height), k, d, model)


def model_to_camera_info(model: CameraModel, stamp: Time, frame_id: str) -> CameraInfo:
    """Return a CameraInfo for a model (monocular: R the identity, P = [K | 0])."""
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.width, msg.height = model.width, model.height
    msg.distortion_model = model.distortion_model
    msg.d = [float(v) for v in model.d]
    msg.k = [float(v) for v in model.k.ravel()]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [float(v) for v in np.hstack([model.k, np.zeros((3, 1))]).ravel()]
    return msg


def observation(header: Header, estimate: Estimate | None, frame_id: str) -> DockObservation:
    """Return the DockObservation of an estimate (None: not visible, alpha and distance NaN).

    The stamp is the image's (header's); frame_id names the robot frame the values are in.
    """
    msg = DockObservation()
    msg.header.stamp = header.stamp
    msg.header.frame_id = frame_id
    if estimate is None:
        msg.visible, msg.partial = False, False
        msg.alpha = msg.distance = math.nan
        return msg
    msg.visible, msg.partial = True, bool(estimate.partial)
    msg.alpha, msg.distance = float(estimate.alpha_rad), float(estimate.distance_m)
    return msg


def quaternion_of(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """Return (x, y, z, w) of a rotation matrix."""
    m = rotation
    w = math.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    return x, y, z, w


def pose_stamped(header: Header, estimate: Estimate) -> PoseStamped | None:
    """Return the square's pose in the image's optical frame, or None without PnP."""
    if estimate.position_m is None or estimate.rotation is None:
        return None
    msg = PoseStamped()
    msg.header = header
    p = msg.pose.position
    p.x, p.y, p.z = (float(v) for v in estimate.position_m)
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = quaternion_of(estimate.rotation)
    return msg
