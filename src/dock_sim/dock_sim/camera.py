"""The robot's camera: an equidistant fisheye, or a pinhole webcam with plumb_bob distortion.

The state space reaches alpha = +-80 deg, so a camera that sees all of it must see nearly a
half-sphere: a pinhole cannot, an equidistant fisheye (r = f theta) can. The fisheye model is
OpenCV's (cv2.fisheye: theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8))
and sensor_msgs/CameraInfo names it `equidistant`; its projection here also takes rays at or
beyond 90 deg from the optical axis, which cv2.fisheye.projectPoints cannot. The webcam is the
camera most robots really carry: a pinhole with OpenCV's radial-tangential distortion
(cv2.projectPoints; CameraInfo `plumb_bob`, D = k1, k2, p1, p2, k3), about 65 deg across, which
loses the square at large bearings. `CAMERA_PRESETS` holds both.

Frames: the world has z up; the camera's optical frame has z forward, x right, y down. The
camera sits `forward_m` ahead of the robot's centre and `height_m` above the floor, level.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

__all__ = ['CAMERA_PRESETS', 'CameraModel']

DISTORTION_MODELS = ('equidistant', 'plumb_bob')
"""The lens models CameraModel knows, by their CameraInfo names."""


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
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    """equidistant: k1..k4 (zero: exactly equidistant); plumb_bob: k1, k2, p1, p2, k3."""
    distortion_model: str = 'equidistant'
    """The lens model, one of DISTORTION_MODELS (CameraInfo's `distortion_model`)."""
    forward_m: float = 0.10
    """Camera ahead of the robot's centre."""
    height_m: float = 0.25
    """Camera above the floor."""
    frame_id: str = 'camera_optical_frame'
    """Frame of the images in ROS."""

    def __post_init__(self) -> None:
        sizes = {'equidistant': 4, 'plumb_bob': 5}
        if self.distortion_model not in sizes:
            raise ValueError(f'distortion_model must be one of {", ".join(DISTORTION_MODELS)}, '
                             f'got {self.distortion_model!r}')
        if len(self.distortion) != sizes[self.distortion_model]:
            raise ValueError(f'{self.distortion_model} takes {sizes[self.distortion_model]} '
                             f'distortion coefficients, got {len(self.distortion)}')

    @property
    def k(self) -> np.ndarray:
        """The 3x3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project points (n, 3) in the optical frame to pixels (n, 2).

        The fisheye takes any field angle; the pinhole only points in front (z > 0).
        """
        if self.distortion_model == 'plumb_bob':
            return self._project_pinhole(points)
        x, y, z = np.asarray(points, dtype=float).T
        lateral = np.hypot(x, y)
        theta = np.arctan2(lateral, z)
        k1, k2, k3, k4 = self.distortion
        t2 = theta * theta
        theta_d = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
        scale = np.divide(theta_d, lateral, out=np.zeros_like(theta_d), where=lateral > 0)
        return np.stack([self.fx * x * scale + self.cx, self.fy * y * scale + self.cy], axis=-1)

    def _project_pinhole(self, points: np.ndarray) -> np.ndarray:
        x, y, z = np.asarray(points, dtype=float).T
        a, b = x / z, y / z
        k1, k2, p1, p2, k3 = self.distortion
        r2 = a * a + b * b
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = a * radial + 2 * p1 * a * b + p2 * (r2 + 2 * a * a)
        yd = b * radial + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], axis=-1)

    def rays(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unit ray directions (..., 3) in the optical frame through pixels (u, v)."""
        mx = (np.asarray(u, float) - self.cx) / self.fx
        my = (np.asarray(v, float) - self.cy) / self.fy
        if self.distortion_model == 'plumb_bob':
            return self._pinhole_rays(mx, my)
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

    def _pinhole_rays(self, xd: np.ndarray, yd: np.ndarray) -> np.ndarray:
        """Undistort normalised points by fixed-point iteration, as cv2.undistortPoints does."""
        k1, k2, p1, p2, k3 = self.distortion
        a, b = xd.copy(), yd.copy()
        for _ in range(20):
            r2 = a * a + b * b
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            a = (xd - 2 * p1 * a * b - p2 * (r2 + 2 * a * a)) / radial
            b = (yd - p1 * (r2 + 2 * b * b) - 2 * p2 * a * b) / radial
        rays = np.stack([a, b, np.ones_like(a)], axis=-1)
        return rays / np.linalg.norm(rays, axis=-1, keepdims=True)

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
            'width': self.width, 'height': self.height,
            'distortion_model': self.distortion_model,
            'd': list(self.distortion), 'k': k.ravel().tolist(),
            'r': np.eye(3).ravel().tolist(), 'p': p.ravel().tolist(),
        }


CAMERA_PRESETS: dict[str, tuple[CameraModel, float]] = {
    # The default: about 205 deg across, the whole state space in view from 0.7 m.
    'fisheye': (CameraModel(), 105.0),
    # A common 640x480 USB webcam: 66 deg across, 51 deg high (fx = 320 / tan(32.5 deg) with
    # mild barrel distortion, of the size such webcams' calibrations report).
    'webcam': (CameraModel(fx=502.0, fy=502.0, distortion=(-0.08, 0.05, 0.0, 0.0, 0.0),
                           distortion_model='plumb_bob'), 60.0),
}
"""name -> (camera, the lens's field: Scene.max_field_deg, degrees from the axis it images)."""
