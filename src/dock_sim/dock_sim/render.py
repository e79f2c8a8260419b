"""What the robot's camera sees: the orange square on a wall, rendered to a bgr8 image.

The scene: the floor (z = 0) with tiles, a light wall along x = 0 up to `wall_height_m`, the
orange square centred at the world origin's wall point at `square_height_m`, optional
distractors on the wall (an orange disc, an orange bar, a blue square), a room beyond. The
background is ray-cast at a quarter of the resolution and scaled up (it only has to look
plausible); the square and the distractors are drawn at full resolution as polygons whose
outlines are projected through the camera model point by point, since straight edges curve
under a fisheye, and painted by their exact pixel coverage. Then lighting, blur and sensor
noise.
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np

from dock_sim.camera import CameraModel

__all__ = ['Renderer', 'Scene']


@dataclasses.dataclass(frozen=True)
class Scene:
    """What is in the world and how the picture degrades."""

    square_size_m: float = 0.20
    """Side of the orange square."""
    square_height_m: float = 0.25
    """Height of the square's centre above the floor (level with the camera)."""
    wall_height_m: float = 2.0
    """Height of the wall the square hangs on."""
    square_bgr: tuple[int, int, int] = (0, 120, 255)
    """Colour of the square under unit lighting."""
    square: bool = True
    """Draw the orange square (off: frames with only distractors, to count false detections)."""
    distractors: bool = False
    """Add orange and square-shaped objects that are not the dock."""
    lighting: tuple[float, float] = (0.75, 1.2)
    """Range of the per-frame brightness gain."""
    noise_std: float = 4.0
    """Standard deviation of the sensor noise, intensity levels (0 turns it off)."""
    blur_sigma: float = 0.0
    """Gaussian blur of the optics, pixels (0 turns it off)."""
    max_field_deg: float = 105.0
    """The lens's field: directions farther from the axis are not imaged."""


_WALL_BGR = np.array([196, 206, 212], dtype=np.float32)
_FLOOR_BGR = (np.array([70, 100, 140], dtype=np.float32), np.array([90, 125, 165],
                                                                   dtype=np.float32))
_ROOM_BGR = np.array([120, 118, 115], dtype=np.float32)
_NOISE_BANKS = 6
_SUPERSAMPLE = 8


def _square_outline(center_y: float, center_z: float, width: float, height: float,
                    per_edge: int = 24) -> np.ndarray:
    """Points (n, 3) around a rectangle on the wall x = 0, corners first on each edge."""
    t = np.linspace(0.0, 1.0, per_edge, endpoint=False)
    hw, hh = width / 2, height / 2
    corners = [(-hw, hh), (hw, hh), (hw, -hh), (-hw, -hh)]
    edges = []
    for (y0, z0), (y1, z1) in zip(corners, corners[1:] + corners[:1]):
        edges.append(np.stack([np.zeros_like(t), center_y + y0 + (y1 - y0) * t,
                               center_z + z0 + (z1 - z0) * t], axis=1))
    return np.concatenate(edges)


def _disc_outline(center_y: float, center_z: float, radius: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.stack([np.zeros(n), center_y + radius * np.cos(a), center_z + radius * np.sin(a)],
                    axis=1)


class Renderer:
    """Render camera frames of the docking scene for robot poses."""

    def __init__(self, camera: CameraModel | None = None, scene: Scene | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.camera = camera or CameraModel()
        self.scene = scene or Scene()
        self.rng = rng if rng is not None else np.random.default_rng()
        cam = self.camera
        self._small = (cam.width // 4, cam.height // 4)
        u = (np.arange(self._small[0]) + 0.5) * 4 - 0.5
        v = (np.arange(self._small[1]) + 0.5) * 4 - 0.5
        uu, vv = np.meshgrid(u, v)
        self._rays = cam.rays(uu, vv).reshape(-1, 3)
        self._imaged = np.degrees(np.arccos(np.clip(self._rays[:, 2], -1, 1))) \
            <= self.scene.max_field_deg
        s = self.scene
        self.square_outline = _square_outline(0.0, s.square_height_m, s.square_size_m,
                                              s.square_size_m)
        self.square_corners = self.square_outline[::24][:4]
        orange = s.square_bgr
        self._distractors = [
            (_disc_outline(0.55, 0.30, 0.09), orange),
            (_square_outline(-0.60, 0.45, 0.50, 0.05), orange),
            (_square_outline(0.95, 0.25, 0.20, 0.20), (170, 90, 30)),
        ] if s.distractors else []
        self._noise = self._noise_banks() if s.noise_std > 0 else []

    def _noise_banks(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Pre-drawn noise, split into the parts to add and to subtract (uint8 saturates)."""
        shape = (self.camera.height, self.camera.width, 3)
        banks = []
        for _ in range(_NOISE_BANKS):
            noise = self.rng.normal(0.0, self.scene.noise_std, shape)
            banks.append((np.clip(noise, 0, 255).astype(np.uint8),
                          np.clip(-noise, 0, 255).astype(np.uint8)))
        return banks

    def corners_px(self, pose: np.ndarray) -> np.ndarray:
        """Pixel positions (4, 2) of the square's corners.

        The order is the outline's: the wall's (-y, top), (+y, top), (+y, bottom), (-y, bottom),
        which a robot in front of the wall sees as top-left, top-right, bottom-right, bottom-left.
        """
        return self.camera.project(self.camera.world_to_optical(pose, self.square_corners))

    def square_in_view(self, pose: np.ndarray) -> bool:
        """True when the whole square is imaged: in front of the camera and inside the frame."""
        cam = self.camera
        if pose[0] + cam.forward_m * math.cos(pose[2]) <= 0:
            return False
        pts = cam.world_to_optical(pose, self.square_outline)
        if np.degrees(cam.field_angle(pts)).max() > self.scene.max_field_deg:
            return False
        px = cam.project(pts)
        return bool((px[:, 0] >= 0).all() and (px[:, 0] <= cam.width - 1).all()
                    and (px[:, 1] >= 0).all() and (px[:, 1] <= cam.height - 1).all())

    def render(self, pose: np.ndarray) -> np.ndarray:
        """The camera image (height, width, 3) uint8 BGR of a robot at pose (x, y, theta)."""
        s = self.scene
        gain = self.rng.uniform(*s.lighting)
        image = self._background(pose, gain)
        square = [(self.square_outline, s.square_bgr)] if s.square else []
        for outline, bgr in self._distractors + square:
            self._draw(image, pose, outline, bgr, gain)
        if s.blur_sigma > 0:
            image = cv2.GaussianBlur(image, (0, 0), s.blur_sigma)
        if self._noise:
            plus, minus = self._noise[int(self.rng.integers(len(self._noise)))]
            cv2.add(image, plus, dst=image)
            cv2.subtract(image, minus, dst=image)
        return image

    def _background(self, pose: np.ndarray, gain: float) -> np.ndarray:
        cam, s = self.camera, self.scene
        x, y, theta = pose
        origin = np.array([x + cam.forward_m * math.cos(theta),
                           y + cam.forward_m * math.sin(theta), cam.height_m])
        d = self._rays @ cam.optical_to_world_rotation(theta).T
        with np.errstate(divide='ignore', invalid='ignore'):
            t_wall = np.where(d[:, 0] < 0, -origin[0] / d[:, 0], np.inf)
            t_floor = np.where(d[:, 2] < 0, -origin[2] / d[:, 2], np.inf)
        if origin[0] <= 0:
            t_wall[:] = np.inf
        wall_z = origin[2] + t_wall * d[:, 2]
        on_wall = (t_wall < t_floor) & (wall_z <= s.wall_height_m)
        on_floor = ~on_wall & np.isfinite(t_floor)
        colour = np.broadcast_to(_ROOM_BGR, (d.shape[0], 3)).copy()
        colour[on_wall] = _WALL_BGR * (0.92 + 0.08 * wall_z[on_wall, None] / s.wall_height_m)
        fx = origin[0] + t_floor[on_floor] * d[on_floor, 0]
        fy = origin[1] + t_floor[on_floor] * d[on_floor, 1]
        tile = ((np.floor(fx / 0.4) + np.floor(fy / 0.4)) % 2).astype(bool)
        colour[on_floor] = np.where(tile[:, None], _FLOOR_BGR[0], _FLOOR_BGR[1])
        colour[~self._imaged] = 0.0
        small = np.clip(colour * gain, 0, 255).astype(np.uint8).reshape(
            self._small[1], self._small[0], 3)
        return cv2.resize(small, (cam.width, cam.height), interpolation=cv2.INTER_LINEAR)

    def _draw(self, image: np.ndarray, pose: np.ndarray, outline: np.ndarray,
              bgr: tuple[int, int, int], gain: float) -> None:
        """Paint a wall polygon by its exact pixel coverage.

        cv2.fillPoly's anti-aliasing puts edges up to 0.7 px outside the polygon, which at 3 m
        (a 12 px square) is a 10% error in the size a camera would measure; filling a patch
        supersampled 8 x 8 and averaging it down puts edges within about 0.06 px.
        """
        cam = self.camera
        if pose[0] + cam.forward_m * math.cos(pose[2]) <= 0:
            return
        pts = cam.world_to_optical(pose, outline)
        if np.degrees(cam.field_angle(pts)).max() > self.scene.max_field_deg:
            pts = self._clip_to_field(pts)
            if pts is None:
                return
        px = cam.project(pts)
        x0, y0 = np.maximum(np.floor(px.min(axis=0)).astype(int) - 1, 0)
        x1 = min(int(np.ceil(px[:, 0].max())) + 2, cam.width)
        y1 = min(int(np.ceil(px[:, 1].max())) + 2, cam.height)
        if x1 <= x0 or y1 <= y0:
            return
        patch = np.zeros(((y1 - y0) * _SUPERSAMPLE, (x1 - x0) * _SUPERSAMPLE), np.uint8)
        fine = ((px - (x0, y0) + 0.5) * _SUPERSAMPLE - 0.5) * 256
        cv2.fillPoly(patch, [np.round(fine).astype(np.int32)], 255, cv2.LINE_8, shift=8)
        cover = cv2.resize(patch, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
        cover = cover[..., None].astype(np.float32) / 255
        colour = np.array([min(255.0, c * gain) for c in bgr], np.float32)
        region = image[y0:y1, x0:x1]
        region[:] = np.clip(region * (1 - cover) + colour * cover, 0, 255).astype(np.uint8)

    def _clip_to_field(self, pts: np.ndarray) -> np.ndarray | None:
        """Keep the part of an outline inside the lens's field (approximately, by points)."""
        inside = np.degrees(self.camera.field_angle(pts)) <= self.scene.max_field_deg
        return pts[inside] if inside.sum() >= 3 else None
