"""The camera model of a sensor_msgs/CameraInfo: pixels to rays and back.

Two distortion models, named as CameraInfo names them: `plumb_bob` (and its 8-coefficient
`rational_polynomial` form), OpenCV's pinhole model, and `equidistant`, OpenCV's fisheye model
(theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8), image radius
f theta_d). A fisheye sees beyond 90 degrees, where a pinhole's normalized coordinates do not
exist, so the model speaks in unit rays; `normalized` is only for rays in front of the camera.
Frames follow REP-103's optical convention: z forward, x right, y down.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np

from dock_perception.errors import CameraModelError

__all__ = ['DISTORTION_MODELS', 'CameraModel', 'camera_from_info', 'fisheye_camera']

DISTORTION_MODELS = {'plumb_bob': (4, 5, 8, 12, 14), 'rational_polynomial': (8, 12, 14),
                     'equidistant': (4,)}
"""Supported distortion models and the numbers of coefficients each accepts."""

_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12)


def _undistort_points(pixels: np.ndarray, k: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Normalized coordinates (N, 1, 2) of pixels (N, 1, 2), iterated to _UNDISTORT_CRITERIA.

    OpenCV's default of 5 iterations leaves 3e-6 of error in the normalized coordinates of
    test_camera_model's plumb_bob camera (k1 -0.2), these criteria 2e-15. OpenCV 4 takes
    iteration criteria only through `undistortPointsIter`; OpenCV 5 dropped that function and
    gave `undistortPoints` a `criteria` argument instead.
    """
    if hasattr(cv2, 'undistortPointsIter'):
        return cv2.undistortPointsIter(pixels, k, d, None, None, _UNDISTORT_CRITERIA)
    return cv2.undistortPoints(pixels, k, d, None, None, None, _UNDISTORT_CRITERIA)


@dataclasses.dataclass(frozen=True)
class CameraModel:
    """Intrinsics and distortion of one camera, as a CameraInfo carries them."""

    width: int
    """Image width in pixels."""
    height: int
    """Image height in pixels."""
    k: np.ndarray
    """3x3 intrinsic matrix."""
    d: np.ndarray
    """Distortion coefficients, as many as the model takes."""
    distortion_model: str = 'plumb_bob'
    """`plumb_bob`, `rational_polynomial` or `equidistant`."""

    def __post_init__(self) -> None:
        k = np.asarray(self.k, dtype=np.float64)
        d = np.asarray(self.d, dtype=np.float64).ravel()
        if self.distortion_model not in DISTORTION_MODELS:
            raise CameraModelError(
                f'unsupported distortion model {self.distortion_model!r}; supported: '
                f'{", ".join(sorted(DISTORTION_MODELS))}')
        if d.size == 0:
            d = np.zeros(DISTORTION_MODELS[self.distortion_model][0])
        if d.size not in DISTORTION_MODELS[self.distortion_model]:
            raise CameraModelError(
                f'{self.distortion_model} takes {DISTORTION_MODELS[self.distortion_model]} '
                f'coefficients, got {d.size}')
        if k.shape != (3, 3) or not np.all(np.isfinite(k)):
            raise CameraModelError(f'K must be a finite 3x3 matrix, got {k.tolist()}')
        if not np.all(np.isfinite(d)):
            raise CameraModelError(f'D must be finite, got {d.tolist()}')
        if not (k[0, 0] > 0 and k[1, 1] > 0):
            raise CameraModelError(f'focal lengths must be positive, got {k[0, 0]}, {k[1, 1]}')
        if self.width <= 0 or self.height <= 0:
            raise CameraModelError(f'image size must be positive, got {self.width}x{self.height}')
        object.__setattr__(self, 'k', k)
        object.__setattr__(self, 'd', d)

    @property
    def fisheye(self) -> bool:
        """True for the equidistant (fisheye) model."""
        return self.distortion_model == 'equidistant'

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """Return unit rays (N, 3) in the optical frame for pixel positions (N, 2)."""
        pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        if self.fisheye:
            return self._fisheye_rays(pixels)
        xy = _undistort_points(pixels.reshape(-1, 1, 2), self.k, self.d).reshape(-1, 2)
        rays = np.column_stack([xy, np.ones(len(xy))])
        return rays / np.linalg.norm(rays, axis=1, keepdims=True)

    def normalized(self, pixels: np.ndarray) -> np.ndarray:
        """Return undistorted normalized coordinates (x/z, y/z) for pixels in front of it."""
        rays = self.rays(pixels)
        return rays[:, :2] / rays[:, 2:]

    def project(self, points: np.ndarray) -> np.ndarray:
        """Return pixel positions (N, 2) of points (N, 3) given in the optical frame."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 1, 3)
        zero = np.zeros(3)
        if self.fisheye:
            pixels, _ = cv2.fisheye.projectPoints(points, zero, zero, self.k, self.d)
        else:
            pixels, _ = cv2.projectPoints(points, zero, zero, self.k, self.d)
        return pixels.reshape(-1, 2)

    def _fisheye_rays(self, pixels: np.ndarray) -> np.ndarray:
        fx, fy, cx, cy, skew = (self.k[0, 0], self.k[1, 1], self.k[0, 2], self.k[1, 2],
                                self.k[0, 1])
        yd = (pixels[:, 1] - cy) / fy
        xd = (pixels[:, 0] - cx - skew * yd) / fx
        theta_d = np.hypot(xd, yd)
        theta = theta_d.copy()
        k1, k2, k3, k4 = self.d
        if np.any(self.d):
            for _ in range(10):  # Newton on theta (1 + k1 t^2 + ...) = theta_d
                t2 = theta * theta
                f = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - theta_d
                df = 1 + t2 * (3 * k1 + t2 * (5 * k2 + t2 * (7 * k3 + t2 * 9 * k4)))
                theta = theta - f / df
        scale = np.divide(np.sin(theta), theta_d, out=np.ones_like(theta), where=theta_d > 0)
        return np.column_stack([xd * scale, yd * scale, np.cos(theta)])


def camera_from_info(info: dict) -> CameraModel:
    """The model of a camera given as CameraInfo fields (width, height, k, d, distortion_model)."""
    return CameraModel(info['width'], info['height'], np.reshape(info['k'], (3, 3)),
                       np.asarray(info['d'], dtype=float), info['distortion_model'])


def fisheye_camera(width: int = 640, height: int = 480, focal_px: float = 204.0) -> CameraModel:
    """Return the project's simulated camera: an undistorted equidistant fisheye, centred."""
    k = np.array([[focal_px, 0.0, (width - 1) / 2], [0.0, focal_px, (height - 1) / 2],
                  [0.0, 0.0, 1.0]])
    return CameraModel(width, height, k, np.zeros(4), 'equidistant')
