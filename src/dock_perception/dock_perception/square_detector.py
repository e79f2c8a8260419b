"""Find the orange square in a bgr8 frame.

The pipeline (Section V.B of the paper detects "an orange square"; these are the steps):

1. Colour: HSV thresholds on a frame shrunk by `search_downscale` (area averaging, which also
   averages sensor noise away); connected components with their areas. Only the
   `max_candidates` largest components go further, so the work per frame is bounded even on
   a frame of pure noise.
2. Each candidate, largest first, is thresholded again in its own region of interest (at full
   resolution, or shrunk when it is large) and its outline traced. Checks: area, colour (the
   outline is filled with orange), solidity (convex), and shape. With a camera model the
   outline is first undistorted into a view frame turned towards it, so a square's edges are
   straight even through a fisheye and even 90 degrees off the axis: four vertices, its area
   that of their quadrilateral; after step 4, its left and right edges vertical (the camera is
   level), not much wider than tall, and a small one filling its corners' quadrilateral.
   Without a camera model looser image-space checks apply. Discs fail the vertex count and
   the fills, bars the width or the verticality.
3. A square touching the image border is reported as partial, without corners, if what is
   seen of it is a convex quadrilateral (undistorted) between a quarter and 1.2 times as wide
   as it is tall, with one of the square's vertical edges: a piece of a square, not of a bar
   or a disc.
4. Corners to sub-pixel: along each edge the linear score R - B (linear, so blur moves its
   half-way crossing nowhere) is sampled across the edge; the half-way crossings are the edge
   points. A line is fitted through them per edge, in undistorted coordinates when the camera
   is known, and adjacent lines intersect in the corners.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import cv2
import numpy as np

from dock_perception.camera_model import CameraModel
from dock_perception.errors import FrameError

__all__ = ['Detection', 'DetectorConfig', 'SquareDetector', 'check_frame', 'cross']

_KERNEL = np.ones((3, 3), np.uint8)
_NEXT = np.array([1, 2, 3, 0])
_PREVIOUS = np.array([3, 0, 1, 2])


@dataclasses.dataclass(frozen=True)
class DetectorConfig:
    """Thresholds of the detector; defaults suit the orange BGR (0, 120, 255) of the world."""

    hue_range: tuple[int, int] = (4, 26)
    """OpenCV hue (0-180) accepted as orange; BGR (0, 120, 255) has hue 14."""
    min_saturation: int = 160
    """Minimum HSV saturation of an orange pixel."""
    min_value: int = 50
    """Minimum HSV value of an orange pixel (dim light)."""
    search_downscale: int = 4
    """Shrink factor (a power of two) of the colour pass that finds the candidate blobs."""
    downscale: int = 2
    """Shrink factor (a power of two) at which a large blob is examined."""
    max_candidates: int = 6
    """At most this many colour blobs are examined per frame, largest first."""
    min_area_px: float = 30.0
    """Smallest outline area in full-resolution pixels (a square at 3 m covers about 150)."""
    min_colour_fill: float = 0.9
    """Fraction of the pixels inside the outline that must be orange."""
    min_solidity: float = 0.9
    """Outline area over its convex hull's area (undistorted when the camera is known)."""
    approx_epsilon: float = 0.04
    """Polygon approximation tolerance, as a fraction of the outline's perimeter."""
    fill_range: tuple[float, float] = (0.85, 1.25)
    """Undistorted outline area over its quadrilateral's area, camera known."""
    image_fill_range: tuple[float, float] = (0.85, 1.4)
    """The same in image space, camera unknown (a fisheye bulges a near square's edges)."""
    max_vertical_tilt: float = 0.2
    """Largest |dx/dy| of the left and right edges, undistorted (0: the camera is level)."""
    max_width_over_height: float = 1.3
    """Largest width over height of the undistorted square (1 seen face on)."""
    max_edge_height_ratio: float = 5.0
    """Largest ratio of the left and right edges' heights (perspective), camera known."""
    min_image_side_ratio: float = 0.25
    """Shortest over longest side of the image quadrilateral, camera unknown."""
    max_field_deg: float = 102.0
    """Outlines reaching farther off the optical axis, away from the image border, are not
    trusted: there a fisheye's field ends in a circle that cuts shapes in any direction."""
    border_px: int = 2
    """An outline this close to the image border is partial."""
    profile_half_px: float = 4.0
    """Half-length of the profile sampled across an edge."""
    points_per_edge: int = 24
    """Profiles sampled per edge."""
    small_px: int = 48
    """A square no wider or taller than this must also fill its corners' quadrilateral."""
    coverage_fill_range: tuple[float, float] = (0.94, 1.08)
    """Its orange area, counted by coverage, over that quadrilateral's area."""
    large_px: int = 96
    """A blob wider or taller than this (full-resolution pixels) is examined shrunk."""

    def __post_init__(self) -> None:
        if not 0 <= self.hue_range[0] < self.hue_range[1] <= 180:
            raise ValueError(f'hue_range must be increasing in [0, 180], got {self.hue_range}')
        for name in ('search_downscale', 'downscale'):
            value = getattr(self, name)
            if value < 1 or value & (value - 1):
                raise ValueError(f'{name} must be a power of two, got {value}')
        if self.max_candidates < 1:
            raise ValueError('max_candidates must be at least 1')


class Detection(NamedTuple):
    """One detected square, in image pixels (and undistorted when the camera is known)."""

    partial: bool
    """The square touches the image border: corners are None."""
    corners_px: np.ndarray | None
    """(4, 2) corners in pixels: top-left, top-right, bottom-right, bottom-left."""
    corners_normalized: np.ndarray | None
    """The same corners undistorted, (x/z, y/z) in the view frame; None without a camera."""
    view_rotation: np.ndarray | None
    """Rotation (3x3) from the view frame to the optical frame; None without a camera.

    The view frame is the optical frame turned about its vertical axis to look at the square,
    so a square 90 degrees off the camera's axis still has finite undistorted coordinates.
    """
    outline_px: np.ndarray
    """(N, 2) outline of the orange region in pixels."""
    bbox: tuple[int, int, int, int]
    """x, y, columns, rows of the orange region."""


def check_frame(image: np.ndarray) -> None:
    """Raise FrameError unless image is a non-empty uint8 HxWx3 array."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        raise FrameError(f'expected a uint8 numpy image, got {getattr(image, "dtype", image)!r}')
    if image.ndim != 3 or image.shape[2] != 3:
        raise FrameError(f'expected an HxWx3 bgr8 image, got shape {image.shape}')
    if image.shape[0] < 8 or image.shape[1] < 8:
        raise FrameError(f'image is too small to hold a square: {image.shape[1]}x{image.shape[0]}')


class SquareDetector:
    """Detect the orange square; give it the camera model whenever one is known."""

    def __init__(self, config: DetectorConfig | None = None,
                 camera: CameraModel | None = None) -> None:
        self.config = config or DetectorConfig()
        self.camera = camera
        c = self.config
        self._low = np.array([c.hue_range[0], c.min_saturation, c.min_value], np.uint8)
        self._high = np.array([c.hue_range[1], 255, 255], np.uint8)
        self._min_axis_cos = math.cos(math.radians(c.max_field_deg))

    def mask(self, bgr: np.ndarray) -> np.ndarray:
        """Return the opened orange mask (255 where orange) of a bgr8 image."""
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
        return cv2.morphologyEx(cv2.inRange(hsv, self._low, self._high), cv2.MORPH_OPEN, _KERNEL)

    def detect(self, image: np.ndarray) -> Detection | None:
        """Return the largest blob that passes every check, or None."""
        check_frame(image)
        c = self.config
        s = c.search_downscale
        levels = {1: image}  # the frame shrunk by 2, 4, ... by area averaging, 2 x 2 at a time
        while max(levels) < max(s, c.downscale):
            top = levels[max(levels)]
            levels[2 * max(levels)] = cv2.resize(top, (top.shape[1] // 2, top.shape[0] // 2),
                                                 interpolation=cv2.INTER_AREA)
        search = levels[s]
        # Area averaging over s x s pixels has already smoothed the sensor noise away.
        mask = cv2.inRange(cv2.cvtColor(search, cv2.COLOR_BGR2HSV), self._low, self._high)
        _, _, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8,
                                                          ltype=cv2.CV_16U)
        areas = stats[1:, cv2.CC_STAT_AREA]
        margin = int(c.profile_half_px) + 4
        for index in np.argsort(-areas)[:c.max_candidates]:
            if areas[index] * s * s < c.min_area_px / 2:
                break
            x, y, w, h = stats[index + 1, :4] * s
            # A large blob is examined in a shrunk frame: as precise, and the work bounded.
            scale = c.downscale if max(w, h) > c.large_px else 1
            source = levels[scale]
            x, y, w, h = x // scale, y // scale, w // scale, h // scale
            pad = margin + s
            x0, y0 = max(0, x - pad), max(0, y - pad)
            x1, y1 = min(source.shape[1], x + w + pad), min(source.shape[0], y + h + pad)
            detection = self._examine(source, scale, x0, y0, x1, y1)
            if detection is not None:
                return detection
        return None

    def _examine(self, source: np.ndarray, scale: int, x0: int, y0: int, x1: int,
                 y1: int) -> Detection | None:
        """Check one candidate in a region of source, a frame shrunk by scale."""
        c = self.config
        roi = source[y0:y1, x0:x1]
        mask = self.mask(roi)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not contours:
            return None
        contour = max(contours, key=cv2.contourArea)
        area = cv2.contourArea(contour)
        if area * scale * scale < c.min_area_px or len(contour) < 8:
            return None
        filled = np.zeros_like(mask)
        cv2.drawContours(filled, [contour], 0, 255, cv2.FILLED)
        inside = cv2.countNonZero(filled)
        if cv2.countNonZero(cv2.bitwise_and(filled, mask)) < c.min_colour_fill * inside:
            return None
        local = contour.reshape(-1, 2).astype(np.float64) + (x0, y0)
        outline = (local + 0.5) * scale - 0.5
        bx, by, bw, bh = cv2.boundingRect(contour)
        bbox = ((bx + x0) * scale, (by + y0) * scale, bw * scale, bh * scale)
        width, height = source.shape[1] * scale, source.shape[0] * scale
        b = c.border_px / scale
        partial = (bx + x0 <= b or by + y0 <= b or bx + x0 + bw >= source.shape[1] - b
                   or by + y0 + bh >= source.shape[0] - b)
        rotation, space = None, outline
        if self.camera is not None:
            rays = self.camera.rays(outline)
            rim = rays[:, 2] < self._min_axis_cos
            if np.any(rim & ~_on_border(outline, c.border_px + 1, width, height)):
                return None  # cut by the lens's rim, not by the border: not trusted
            mean = rays.mean(axis=0)
            rotation = _yaw(math.atan2(mean[0], mean[2]))
            view = rays @ rotation
            if np.min(view[:, 2]) < 0.2:
                return None
            space = view[:, :2] / view[:, 2:]
        points = space.astype(np.float32)
        if cv2.contourArea(points) < c.min_solidity * cv2.contourArea(cv2.convexHull(points)):
            return None
        if partial:
            return self._partial(space, outline, bbox, rotation, (width, height))
        vertices = self._quadrilateral(space)
        if vertices is None:
            return None
        n = len(outline)
        if (vertices[1] - vertices[0]) % n > (vertices[3] - vertices[0]) % n:
            local, outline, vertices = local[::-1], outline[::-1], n - 1 - vertices
        small = max(bw, bh) * scale <= c.small_px
        points, weights, covered = self._edge_points(roi, mask, filled, x0, y0, local, vertices,
                                                     small)
        points = (points + 0.5) * scale - 0.5
        if self.camera is None:
            corners_px, corners = _intersect_edges(points, weights), None
        else:
            view = self.camera.rays(points.reshape(-1, 2)) @ rotation
            corners = _intersect_edges((view[:, :2] / view[:, 2:]).reshape(points.shape),
                                       weights)
            if corners is None or not _looks_square(corners, c):
                return None
            corners_px = self.camera.project(np.column_stack([corners, np.ones(4)]) @ rotation.T)
        if corners_px is None:
            return None
        if small:
            # Small: the orange area, counted by coverage, fills the corners' quadrilateral
            # (lines fitted to a disc's four arcs meet outside it: 0.88 of it is filled).
            fill = covered * scale * scale / max(cv2.contourArea(corners_px.astype(np.float32)),
                                                 1e-9)
            if not c.coverage_fill_range[0] <= fill <= c.coverage_fill_range[1]:
                return None
        return Detection(False, corners_px, corners, rotation, outline, bbox)

    def _partial(self, space: np.ndarray, outline: np.ndarray, bbox: tuple[int, int, int, int],
                 rotation: np.ndarray | None, size: tuple[int, int]) -> Detection | None:
        """Return a partial detection if the visible piece can be part of a square.

        What is seen must be convex and straight-edged, between a quarter and 1.2 times as wide
        as tall, and show one of the square's vertical edges: an edge not along the border,
        vertical (undistorted) and at least half the piece's height.
        """
        c = self.config
        points = space.astype(np.float32)
        approx = cv2.approxPolyDP(points, c.approx_epsilon * cv2.arcLength(points, True), True)
        if len(approx) not in (4, 5) or not cv2.isContourConvex(approx):
            return None
        fill = cv2.contourArea(points) / max(cv2.contourArea(approx), 1e-12)
        low, high = c.fill_range if self.camera is not None else c.image_fill_range
        corners = approx.reshape(-1, 2).astype(np.float64)
        width, height = np.ptp(corners, axis=0)
        if not low <= fill <= high or not 0.25 * height <= width <= 1.2 * height:
            return None
        pixels = outline[np.argmin(np.linalg.norm(space[:, None, :] - corners[None], axis=2),
                                   axis=0)]
        on_border = _on_border(pixels, c.border_px + 1, *size)
        sides = np.roll(corners, -1, axis=0) - corners
        inner = ~(on_border & np.roll(on_border, -1))
        vertical = (np.abs(sides[:, 0]) <= c.max_vertical_tilt * np.abs(sides[:, 1])) & (
            np.abs(sides[:, 1]) >= 0.5 * height)
        if not np.any(inner & vertical):
            return None
        return Detection(True, None, None, rotation, outline, bbox)

    def _quadrilateral(self, space: np.ndarray) -> np.ndarray | None:
        """Return outline indices of the four corners (TL, TR, BR, BL), or None if no square."""
        c = self.config
        points = space.astype(np.float32)
        perimeter = cv2.arcLength(points, True)
        approx = cv2.approxPolyDP(points, c.approx_epsilon * perimeter, True)
        if len(approx) in (3, 5):  # strong perspective can merge a short edge or add a vertex
            factor = 0.5 if len(approx) == 3 else 1.5
            approx = cv2.approxPolyDP(points, factor * c.approx_epsilon * perimeter, True)
        if len(approx) != 4 or not cv2.isContourConvex(approx):
            return None
        quad = approx.reshape(4, 2).astype(np.float64)
        fill = cv2.contourArea(points) / max(cv2.contourArea(approx), 1e-12)
        low, high = c.fill_range if self.camera is not None else c.image_fill_range
        if not low <= fill <= high:
            return None
        top = np.argsort(quad[:, 1])
        tl, tr = sorted(top[:2], key=lambda i: quad[i, 0])
        bl, br = sorted(top[2:], key=lambda i: quad[i, 0])
        quad = quad[[tl, tr, br, bl]]
        if self.camera is None:
            sides = np.linalg.norm(quad - quad[_NEXT], axis=1)
            if sides.min() < c.min_image_side_ratio * sides.max():
                return None
        distances = np.linalg.norm(space[:, None, :] - quad[None, :, :], axis=2)
        return np.argmin(distances, axis=0)

    def _edge_points(self, roi: np.ndarray, mask: np.ndarray, filled: np.ndarray, x0: int,
                     y0: int, outline: np.ndarray, vertices: np.ndarray, count_area: bool
                     ) -> tuple[np.ndarray, np.ndarray, float]:
        """Return sub-pixel edge points, their weights, and the area counted by coverage.

        Points are 4 edges (TL-TR, TR-BR, BR-BL, BL-TL) x points_per_edge, in the source's
        pixels. A profile without a crossing weighs 0; an edge with fewer than two crossings
        falls back to its outline points. The area is NaN unless count_area.
        """
        c = self.config
        score = roi[:, :, 2].astype(np.float32) - roi[:, :, 0].astype(np.float32)
        high = cv2.mean(score, cv2.erode(mask, _KERNEL, iterations=2))[0]
        around = cv2.dilate(mask, _KERNEL, iterations=2)
        low = cv2.mean(score, cv2.bitwise_not(around))[0]
        covered = math.nan
        if count_area:
            coverage = np.clip((score - low) / max(high - low, 1e-6), 0, 1)
            covered = float(coverage[cv2.dilate(filled, _KERNEL, iterations=2) > 0].sum())
        steps = np.arange(-c.profile_half_px, c.profile_half_px + 0.25, 0.5, dtype=np.float32)
        n = len(outline)
        lengths = (vertices[_NEXT] - vertices) % n
        fractions = np.linspace(0.2, 0.8, c.points_per_edge)
        index = (vertices[:, None] + np.round(fractions * lengths[:, None]).astype(int)) % n
        reach = np.maximum(2, lengths // 10)[:, None]
        tangent = outline[(index + reach) % n] - outline[(index - reach) % n]
        normal = np.stack([tangent[..., 1], -tangent[..., 0]], axis=-1)
        normal /= np.maximum(np.hypot(normal[..., :1], normal[..., 1:]), 1e-9)
        base = outline[index]
        inward = np.sum(normal * (base - outline[vertices].mean(axis=0)), axis=-1) < 0
        normal[inward] *= -1
        samples = (base - (x0, y0))[..., None, :] + steps[:, None] * normal[..., None, :]
        samples = samples.reshape(-1, len(steps), 2).astype(np.float32)
        profile = cv2.remap(score, samples[..., 0], samples[..., 1], cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REPLICATE)
        offset, found = _crossings(profile, steps, (high + low) / 2)
        points = base + offset.reshape(4, -1, 1) * normal
        weights = found.reshape(4, -1).astype(np.float64)
        weak = weights.sum(axis=1) < 2
        points[weak], weights[weak] = base[weak], 1.0
        return points, weights, covered


def _on_border(pixels: np.ndarray, margin: float, width: int, height: int) -> np.ndarray:
    """True for the pixel positions (N, 2) within margin of the image border."""
    return ((pixels[:, 0] <= margin) | (pixels[:, 1] <= margin)
            | (pixels[:, 0] >= width - 1 - margin) | (pixels[:, 1] >= height - 1 - margin))


def _crossings(profile: np.ndarray, steps: np.ndarray, level: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Return, per inside-to-outside profile, the offset where it falls through level."""
    above = profile >= level
    falls = above[:, :-1] & ~above[:, 1:]
    middle = len(steps) // 2
    away = np.where(falls, np.abs(np.arange(len(steps) - 1) - middle), len(steps))
    i = np.argmin(away, axis=1)
    rows = np.arange(len(profile))
    a, b = profile[rows, i], profile[rows, i + 1]
    found = falls[rows, i]
    with np.errstate(divide='ignore', invalid='ignore'):
        t = steps[i] + np.where(found, (a - level) / (a - b), 0) * (steps[1] - steps[0])
    return t, found


def _yaw(angle: float) -> np.ndarray:
    """Rotation about the optical frame's vertical (y) axis taking z to azimuth angle."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of 3-vectors along the last axis (np.cross is slow on small arrays)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _intersect_edges(points: np.ndarray, weights: np.ndarray) -> np.ndarray | None:
    """Fit a line to each edge's weighted points and return the corners where adjacent meet."""
    total = weights.sum(axis=1, keepdims=True)
    mean = (weights[..., None] * points).sum(axis=1) / total
    d = (points - mean[:, None, :]) * np.sqrt(weights)[..., None]
    sxx = np.sum(d[..., 0] * d[..., 0], axis=1)
    syy = np.sum(d[..., 1] * d[..., 1], axis=1)
    sxy = np.sum(d[..., 0] * d[..., 1], axis=1)
    angle = 0.5 * np.arctan2(2 * sxy, sxx - syy)  # direction of the total least squares line
    normal = np.stack([-np.sin(angle), np.cos(angle)], axis=-1)
    lines = np.concatenate([normal, -np.sum(normal * mean, axis=1, keepdims=True)], axis=1)
    corners = cross(lines[_PREVIOUS], lines)  # edge j-1 ends where edge j starts
    if np.any(np.abs(corners[:, 2]) < 1e-12):
        return None
    return corners[:, :2] / corners[:, 2:]


def _looks_square(quad: np.ndarray, config: DetectorConfig) -> bool:
    """True if quad (TL, TR, BR, BL, undistorted view frame) can be the image of the square.

    The camera is level and the square hangs on a vertical wall, so in the view frame its left
    and right edges are vertical, the nearer one the taller, and it never looks much wider than
    tall (narrower, yes: seen obliquely). These hold at any size; a homography's shape test
    does not, being ill-conditioned for a square a dozen pixels wide.
    """
    sides = quad[_NEXT] - quad  # top, right, bottom, left
    heights = np.abs(sides[[1, 3], 1])
    if np.any(np.abs(sides[[1, 3], 0]) > config.max_vertical_tilt * heights):
        return False
    if heights.max() > config.max_edge_height_ratio * heights.min():
        return False
    return np.abs(sides[[0, 2], 0]).mean() <= config.max_width_over_height * heights.mean()
