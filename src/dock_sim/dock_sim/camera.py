"""The robot's camera: an equidistant fisheye, as OpenCV's fisheye model defines it.

The state space reaches alpha = +-80 deg, so the camera must see nearly a half-sphere: a
pinhole cannot, an equidistant fisheye (r = f theta) can. The model is OpenCV's
(cv2.fisheye: theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)) and
sensor_msgs/CameraInfo names it `equidistant`. The projection here also takes rays at or beyond
90 deg from the optical axis, which cv2.fisheye.projectPoints cannot.

Frames: the world has z up; the camera's optical frame has z forward, x right, y down. The
camera sits `forward_m` ahead of the robot's centre and `height_m` above the floor, level.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

__all__ = ['CameraModel']


@dataclasses.dataclass(frozen=True)
class CameraModel:
    """Intrinsics and mounting of the robot's camera."""

    width: int = 640
    """Image width, pixels."""
    height: int = 480
    """Image height, pixels."""
    fx: float = 180.0
    """Focal length, pixels per radian of field angle: 640 px span +-102 deg."""
    fy: float = 180.0
    """Vertical focal length, pixels."""
    cx: float = 319.5
    """Principal point, x."""
    cy: float = 239.5
    """Principal point, y."""
    distortion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    """Fisheye coefficients k1..k4 (zero: exactly equidistant)."""
    forward_m: float = 0.10
    """Camera ahead of the robot's centre."""
    height_m: float = 0.25
    """Camera above the floor."""
    frame_id: str = 'camera_optical_frame'
    """Frame of the images in ROS."""

    @property
    def k(self) -> np.ndarray:
        """The 3x3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project points (n, 3) in the optical frame to pixels (n, 2), any field angle."""
        x, y, z = np.asarray(points, dtype=float).T
        lateral = np.hypot(x, y)
        theta = np.arctan2(lateral, z)
        k1, k2, k3, k4 = self.distortion
        t2 = theta * theta
        theta_d = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
        scale = np.divide(theta_d, lateral, out=np.zeros_like(theta_d), where=lateral > 0)
        return np.stack([self.fx * x * scale + self.cx, self.fy * y * scale + self.cy], axis=-1)

    def rays(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unit ray directions (..., 3) in the optical frame through pixels (u, v)."""
        mx = (np.asarray(u, float) - self.cx) / self.fx
        my = (np.asarray(v, float) - self.cy) / self.fy
        theta_d = np.hypot(mx, my)
        theta = theta_d.copy()
        k1, k2, k3, k4 = self.distortion
        if any(self.distortion):
            for _ in range(8):
                t2 = theta * theta
                f = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - theta_d
                df = 1 + t2 * (3 * k1 + t2 * (5 * k2 + t2 * (7 * k3 + t2 * 9 * k4)))
                theta = theta - f / df
        sin_over = np.divide(np.sin(theta), theta_d, out=np.ones_like(theta), where=theta_d > 0)
        return np.stack([mx * sin_over, my * sin_over, np.cos(theta)], axis=-1)

    def field_angle(self, points: np.ndarray) -> np.ndarray:
        """Angle (radians) of each point (n, 3) from the optical axis."""
        x, y, z = np.asarray(points, dtype=float).T
        return np.arctan2(np.hypot(x, y), z)

    def world_to_optical(self, pose: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Points (n, 3) in the world (z up) to the optical frame of a robot at (x, y, theta)."""
        x, y, theta = pose
        c, s = math.cos(theta), math.sin(theta)
        rel = np.asarray(points, dtype=float) - np.array(
            [x + self.forward_m * c, y + self.forward_m * s, self.height_m])
        return np.stack([rel[:, 0] * s - rel[:, 1] * c,
                         -rel[:, 2],
                         rel[:, 0] * c + rel[:, 1] * s], axis=1)

    def optical_to_world_rotation(self, theta: float) -> np.ndarray:
        """Rotation (3, 3) taking optical-frame directions to the world for heading theta."""
        c, s = math.cos(theta), math.sin(theta)
        return np.array([[s, 0.0, c], [-c, 0.0, s], [0.0, -1.0, 0.0]])

    def camera_info(self) -> dict[str, Any]:
        """The fields of sensor_msgs/CameraInfo for this camera."""
        k = self.k
        p = np.hstack([k, np.zeros((3, 1))])
        return {
            'width': self.width, 'height': self.height, 'distortion_model': 'equidistant',
            'd': list(self.distortion), 'k': k.ravel().tolist(),
            'r': np.eye(3).ravel().tolist(), 'p': p.ravel().tolist(),
        }
