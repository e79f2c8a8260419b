"""Conversions between dock_sim's core types and ROS messages."""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation
from dock_ros.geometry import quaternion_from_yaw
from geometry_msgs.msg import Quaternion, TransformStamped, Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image

__all__ = ['camera_info_msg', 'image_msg', 'message_class', 'observation_msg', 'odometry_msg',
           'transform_msg', 'twist_command']


def _diagonal(values: tuple[float, ...]) -> list[float]:
    matrix = [0.0] * 36
    for i, value in enumerate(values):
        matrix[i * 7] = value
    return matrix


# Odometry covariance (row-major 6x6 over x, y, z, roll, pitch, yaw): wheel odometry of a
# planar robot, a few centimetres and degrees; z, roll and pitch are not measured (a huge
# variance says so, as planar robots' drivers do).
_POSE_COVARIANCE = _diagonal((1e-3, 1e-3, 1e6, 1e6, 1e6, 3e-3))
_TWIST_COVARIANCE = _diagonal((1e-3, 1e-3, 1e6, 1e6, 1e6, 3e-3))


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


def _quaternion(yaw: float) -> Quaternion:
    x, y, z, w = quaternion_from_yaw(yaw)
    return Quaternion(x=x, y=y, z=z, w=w)


def odometry_msg(pose: Any, speed: float, turn_rate: float, stamp: Time, frame_id: str,
                 child_frame_id: str) -> Odometry:
    """nav_msgs/Odometry of a planar pose (x, y, yaw) and its velocity in the robot's frame."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(pose[0]), float(pose[1])
    msg.pose.pose.orientation = _quaternion(float(pose[2]))
    msg.pose.covariance = _POSE_COVARIANCE
    msg.twist.twist.linear.x = float(speed)
    msg.twist.twist.angular.z = float(turn_rate)
    msg.twist.covariance = _TWIST_COVARIANCE
    return msg


def transform_msg(pose: Any, stamp: Time, frame_id: str,
                  child_frame_id: str) -> TransformStamped:
    """The transform frame_id -> child_frame_id of a planar pose (x, y, yaw)."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.transform.translation.x = float(pose[0])
    msg.transform.translation.y = float(pose[1])
    msg.transform.rotation = _quaternion(float(pose[2]))
    return msg
