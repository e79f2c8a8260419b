"""Conversions between dock_sim's core types and ROS messages."""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation
from geometry_msgs.msg import Twist
from sensor_msgs.msg import CameraInfo, Image

__all__ = ['camera_info_msg', 'image_msg', 'message_class', 'observation_msg', 'twist_command']


def image_msg(image: np.ndarray, stamp: Time, frame_id: str) -> Image:
    """A bgr8 sensor_msgs/Image of an (h, w, 3) uint8 array."""
    msg = Image()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = image.shape[:2]
    msg.encoding = 'bgr8'
    msg.is_bigendian = 0
    msg.step = msg.width * 3
    msg.data = image.tobytes()
    return msg


def camera_info_msg(fields: dict[str, Any], stamp: Time, frame_id: str) -> CameraInfo:
    """A sensor_msgs/CameraInfo from CameraModel.camera_info() fields."""
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.width, msg.height = fields['width'], fields['height']
    msg.distortion_model = fields['distortion_model']
    msg.d = [float(v) for v in fields['d']]
    msg.k = [float(v) for v in fields['k']]
    msg.r = [float(v) for v in fields['r']]
    msg.p = [float(v) for v in fields['p']]
    return msg


def observation_msg(alpha: float, distance: float, visible: bool, stamp: Time,
                    frame_id: str = 'base_link', partial: bool = False) -> DockObservation:
    """A DockObservation carrying the given values whether or not the square is visible."""
    msg = DockObservation()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.visible = bool(visible)
    msg.partial = bool(partial)
    msg.alpha = float(alpha)
    msg.distance = float(distance)
    return msg


def twist_command(twist: Twist) -> tuple[float, float]:
    """The (forward speed m/s, turn rate rad/s) a Twist asks of a ground robot."""
    return float(twist.linear.x), float(twist.angular.z)


def message_class(msgtype: str) -> type:
    """The Python class of a ROS type name such as 'sensor_msgs/msg/Image'."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)
