"""From a detected square to the paper's state: alpha (bearing) and distance.

Both are measured from the robot's centre as the paper defines them (Section V.A): alpha is the
angle between the heading and the line from the robot's centre to the square's centre, positive
to the left (REP-103), distance the horizontal distance between the two. The camera looks along
the heading, level, `camera_forward_m` ahead of the centre.

`GeometricEstimator` uses the camera model: the undistorted corners' diagonals meet on the ray
to the square's centre, PnP on the four corners gives its range and the square's orientation;
the centre is then moved from the camera to the robot's centre. `PaperEstimator` is Section V.B:
alpha by Eq. 14 from the upper corners, distance interpolated between the square's rows and
columns in two calibration images at 1 m and 2 m.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from typing import NamedTuple

import cv2
import numpy as np
import yaml

from dock_perception.camera_model import CameraModel
from dock_perception.errors import CalibrationError
from dock_perception.square_detector import cross, Detection

__all__ = ['INTERPOLATIONS', 'Estimate', 'GeometricEstimator', 'PaperCalibration',
           'PaperEstimator', 'eq14_alpha', 'read_paper_calibration', 'robot_state',
           'write_paper_calibration']

_BORDER_PX = 3

INTERPOLATIONS = ('linear', 'inverse')
"""The paper's linear interpolation in size, and linear in 1 / size as a pinhole implies."""


class Estimate(NamedTuple):
    """The state of the paper's Table IV, and the square's pose when PnP gave one."""

    alpha_rad: float
    """Bearing of the square's centre from the heading, positive to the left."""
    distance_m: float
    """Horizontal distance from the robot's centre to the square's centre (NaN if unknown)."""
    partial: bool
    """Estimated from part of the square."""
    position_m: np.ndarray | None = None
    """Square centre in the camera's optical frame (x right, y down, z forward)."""
    rotation: np.ndarray | None = None
    """Rotation (3x3) of the square's frame (x right, y down, z into the wall), optical frame."""


def robot_state(point_optical: np.ndarray, camera_forward_m: float) -> tuple[float, float]:
    """Return (alpha, distance) from the robot's centre of a point in the optical frame."""
    x, _, z = point_optical
    forward, left = camera_forward_m + z, -x
    return math.atan2(left, forward), math.hypot(forward, left)


class GeometricEstimator:
    """Alpha and distance from the camera model, the square's size and the camera's mounting."""

    def __init__(self, camera: CameraModel, square_size_m: float = 0.20,
                 camera_forward_m: float = 0.10) -> None:
        if not square_size_m > 0:
            raise ValueError(f'square_size_m must be positive, got {square_size_m}')
        self.camera = camera
        self.square_size_m = square_size_m
        self.camera_forward_m = camera_forward_m
        h = square_size_m / 2
        # The square's frame: x right, y down, z into the wall; corners BL, BR, TR, TL (the
        # order SOLVEPNP_IPPE_SQUARE requires).
        self._object = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], np.float64)

    def estimate(self, detection: Detection) -> Estimate | None:
        """Return the estimate for a detection, or None when nothing can be said."""
        if detection.corners_normalized is None:
            return self._estimate_partial(detection)
        corners = detection.corners_normalized
        image = corners[[3, 2, 1, 0]].reshape(-1, 1, 2)
        ok, rvec, tvec = cv2.solvePnP(self._object, image, np.eye(3), None,
                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        if not ok or not np.all(np.isfinite(tvec)):  # IPPE fails on an exactly frontal view
            ok, rvec, tvec = cv2.solvePnP(self._object, image, np.eye(3), None,
                                          flags=cv2.SOLVEPNP_ITERATIVE)
        if not ok or not np.all(np.isfinite(tvec)) or tvec[2, 0] <= 0:
            return None
        # The diagonals meet at the image of the centre, a better bearing than PnP's off axis.
        h = np.column_stack([corners, np.ones(4)])
        centre = cross(cross(h[0], h[2]), cross(h[1], h[3]))
        if abs(centre[2]) < 1e-12:
            return None
        ray = centre / np.linalg.norm(centre) * np.sign(centre[2])
        view = detection.view_rotation
        position = view @ ray * np.linalg.norm(tvec)
        alpha, distance = robot_state(position, self.camera_forward_m)
        return Estimate(alpha, distance, False, position, view @ cv2.Rodrigues(rvec)[0])

    def _estimate_partial(self, detection: Detection) -> Estimate | None:
        """Range from the tallest visible column of the square, bearing from its inner end.

        The camera is level, so a vertical edge at horizontal range rho spans
        tan(elevation) from -h / rho to +h / rho. The square's centre lies half a side beyond
        the visible end farthest from the border, assuming the square faces the camera.
        """
        rays = self.camera.rays(detection.outline_px)
        horizontal = np.hypot(rays[:, 0], rays[:, 2])
        azimuth = np.arctan2(rays[:, 0], rays[:, 2])
        rise = -rays[:, 1] / np.maximum(horizontal, 1e-9)
        bins = np.round(np.degrees(azimuth) * 2).astype(int)
        order = np.argsort(bins)
        edges = np.flatnonzero(np.diff(bins[order])) + 1
        tallest = max(np.ptp(rise[group]) for group in np.split(order, edges))
        if tallest <= 0:
            return None
        rho = self.square_size_m / tallest
        x, _, width, _ = detection.bbox
        touches_left = x <= _BORDER_PX
        touches_right = x + width >= self.camera.width - _BORDER_PX
        half = math.atan2(self.square_size_m / 2, rho)
        if touches_left and not touches_right:
            centre = azimuth.max() - half
        elif touches_right and not touches_left:
            centre = azimuth.min() + half
        else:
            centre = float(np.median(azimuth))
        point = np.array([rho * math.sin(centre), 0.0, rho * math.cos(centre)])
        alpha, distance = robot_state(point, self.camera_forward_m)
        return Estimate(alpha, distance, True)


def eq14_alpha(upper_left: np.ndarray, upper_right: np.ndarray) -> float:
    """Eq. 14: alpha = acos(r / |upper_right - upper_left|), r the columns between the two.

    The angle is that of the square's top edge against the image rows. Eq. 14 leaves out the
    sign; here it is positive (left) when the left corner sits higher in the image than the
    right one, as for a square on the left of an equidistant fisheye's image, whose tangential
    scale (theta / sin theta) grows off the axis and lifts the square's outer end.
    """
    (il, nl), (ih, nh) = upper_left, upper_right
    length = math.hypot(ih - il, nh - nl)
    if length == 0:
        return 0.0
    r = abs(ih - il)
    alpha = math.acos(min(1.0, r / length))  # Eq. 14
    return alpha if nl <= nh else -alpha


@dataclasses.dataclass(frozen=True)
class PaperCalibration:
    """The square's rows and columns in the two calibration images (Section V.B)."""

    near_rows: float
    """Rows of the square in the image taken at `near_distance_m`."""
    near_columns: float
    """Columns of the square in that image."""
    far_rows: float
    """Rows of the square in the image taken at `far_distance_m`."""
    far_columns: float
    """Columns of the square in that image."""
    near_distance_m: float = 1.0
    """Distance of the robot's centre from the square in the near image."""
    far_distance_m: float = 2.0
    """Distance in the far image."""

    def __post_init__(self) -> None:
        sizes = (self.near_rows, self.near_columns, self.far_rows, self.far_columns)
        if not all(math.isfinite(v) and v > 0 for v in sizes):
            raise CalibrationError(f'rows and columns must be positive, got {sizes}')
        if not 0 < self.near_distance_m < self.far_distance_m:
            raise CalibrationError(
                f'need 0 < near_distance_m < far_distance_m, got {self.near_distance_m}, '
                f'{self.far_distance_m}')
        if self.far_rows >= self.near_rows or self.far_columns >= self.near_columns:
            raise CalibrationError(
                'the square must look smaller in the far image than in the near one: rows '
                f'{self.near_rows} -> {self.far_rows}, columns {self.near_columns} -> '
                f'{self.far_columns}')


def read_paper_calibration(path: pathlib.Path | str) -> PaperCalibration:
    """Read a calibration file written by `calibrate`."""
    try:
        doc = yaml.safe_load(pathlib.Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise CalibrationError(f'cannot read calibration {path}: {exc}') from exc
    names = [f.name for f in dataclasses.fields(PaperCalibration)]
    if not isinstance(doc, dict) or not all(k in doc for k in names[:4]):
        raise CalibrationError(f'calibration {path} needs the keys {", ".join(names[:4])}')
    try:
        return PaperCalibration(**{k: float(doc[k]) for k in names if k in doc})
    except (TypeError, ValueError) as exc:
        raise CalibrationError(f'calibration {path}: {exc}') from exc


def write_paper_calibration(path: pathlib.Path | str, calibration: PaperCalibration) -> None:
    """Write a calibration file the paper's estimator reads."""
    pathlib.Path(path).write_text(yaml.safe_dump(dataclasses.asdict(calibration),
                                                 sort_keys=False))


class PaperEstimator:
    """Section V.B: alpha by Eq. 14, distance interpolated between the 1 m and 2 m images."""

    def __init__(self, calibration: PaperCalibration, interpolation: str = 'linear') -> None:
        if interpolation not in INTERPOLATIONS:
            raise ValueError(f'interpolation must be one of {INTERPOLATIONS}, got '
                             f'{interpolation!r}')
        self.calibration = calibration
        self.interpolation = interpolation

    def distance_of(self, size: float, near: float, far: float) -> float:
        """Interpolate the distance at which the square measures size (rows or columns)."""
        c = self.calibration
        if self.interpolation == 'linear':
            fraction = (size - near) / (far - near)
            return c.near_distance_m + fraction * (c.far_distance_m - c.near_distance_m)
        fraction = (1 / size - 1 / near) / (1 / far - 1 / near)
        return c.near_distance_m + fraction * (c.far_distance_m - c.near_distance_m)

    def estimate(self, detection: Detection) -> Estimate:
        """Return the paper's alpha and distance for a detection."""
        c = self.calibration
        _, _, columns, rows = detection.bbox
        from_rows = self.distance_of(rows, c.near_rows, c.far_rows)
        if detection.corners_px is None:
            left, right = _upper_ends(detection.outline_px)
            return Estimate(eq14_alpha(left, right), from_rows, True)
        from_columns = self.distance_of(columns, c.near_columns, c.far_columns)
        alpha = eq14_alpha(detection.corners_px[0], detection.corners_px[1])
        return Estimate(alpha, (from_rows + from_columns) / 2, False)


def _upper_ends(outline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The upper-left and upper-right extreme points of a (partial) outline."""
    return outline[np.argmin(outline[:, 0] + outline[:, 1])], outline[
        np.argmax(outline[:, 0] - outline[:, 1])]
