"""Frames with known geometry for the tests: the square seen by the project's fisheye camera.

The world is dock_sim's: the square's centre at the origin, 0.25 m up, on a wall along the y
axis facing +x; the robot at (x, y, theta), its camera `forward_m` ahead of its centre at the
square's height, looking along the heading.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from dock_perception.camera_model import CameraModel, fisheye_camera

FOCAL_PX = 204.0
WIDTH, HEIGHT = 640, 480
WALL_BGR = (196, 204, 210)
FLOOR_BGR = (90, 100, 110)
ORANGE_BGR = (0, 120, 255)


def pose_for(alpha_deg: float, distance_m: float, position_deg: float = 0.0
             ) -> tuple[float, float, float]:
    """Return the robot pose (x, y, theta) that sees the square at this alpha and distance."""
    p = math.radians(position_deg)
    x, y = distance_m * math.cos(p), distance_m * math.sin(p)
    theta = math.atan2(-y, -x) - math.radians(alpha_deg)
    return x, y, theta


def to_optical(points: np.ndarray, pose: tuple[float, float, float],
               forward_m: float = 0.10, height_m: float = 0.25) -> np.ndarray:
    """World points (N, 3) into the camera's optical frame."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    d = points - np.array([x + forward_m * c, y + forward_m * s, height_m])
    ahead = d[:, 0] * c + d[:, 1] * s
    left = -d[:, 0] * s + d[:, 1] * c
    return np.column_stack([-left, -d[:, 2], ahead])


def project(optical: np.ndarray, camera: CameraModel | None = None) -> np.ndarray:
    """Project optical-frame points: the equidistant fisheye (any angle), or a camera model."""
    if camera is not None:
        return camera.project(optical)
    theta = np.arctan2(np.hypot(optical[:, 0], optical[:, 1]), optical[:, 2])
    phi = np.arctan2(optical[:, 1], optical[:, 0])
    return np.column_stack([(WIDTH - 1) / 2 + FOCAL_PX * theta * np.cos(phi),
                            (HEIGHT - 1) / 2 + FOCAL_PX * theta * np.sin(phi)])


def outline(centre_yz: tuple[float, float], half_y: float, half_z: float,
            per_edge: int = 120) -> np.ndarray:
    """Dense outline of an axis-aligned rectangle on the wall plane x = 0."""
    cy, cz = centre_yz
    corners = [(cy + half_y, cz + half_z), (cy - half_y, cz + half_z),
               (cy - half_y, cz - half_z), (cy + half_y, cz - half_z)]
    points = []
    for (y0, z0), (y1, z1) in zip(corners, corners[1:] + corners[:1]):
        t = np.linspace(0, 1, per_edge, endpoint=False)
        points.append(np.column_stack([np.zeros_like(t), y0 + t * (y1 - y0), z0 + t * (z1 - z0)]))
    return np.vstack(points)


def disc(centre_yz: tuple[float, float], radius: float, count: int = 240) -> np.ndarray:
    """Outline of a disc on the wall plane."""
    t = np.linspace(0, 2 * np.pi, count, endpoint=False)
    return np.column_stack([np.zeros_like(t), centre_yz[0] + radius * np.cos(t),
                            centre_yz[1] + radius * np.sin(t)])


SUPERSAMPLE = 8


def fill(image: np.ndarray, world: np.ndarray, pose: tuple[float, float, float],
         bgr: tuple[int, int, int], camera: CameraModel | None = None) -> None:
    """Blend a filled world outline into a float image by its pixel coverage (in place).

    Coverage comes from the polygon filled in a patch supersampled 8 times each way, so edges
    land within about 1/16 pixel of where the camera model puts them.
    """
    optical = to_optical(world, pose)
    off_axis = np.arctan2(np.hypot(optical[:, 0], optical[:, 1]), optical[:, 2])
    if np.any(off_axis > (1.5 if camera is not None else 3.0)):
        return
    pixels = project(optical, camera)
    x0, y0 = np.floor(pixels.min(axis=0)).astype(int) - 1
    x1, y1 = np.ceil(pixels.max(axis=0)).astype(int) + 2
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, WIDTH), min(y1, HEIGHT)
    if x1 <= x0 or y1 <= y0:
        return
    f = SUPERSAMPLE
    fine = (pixels - (x0, y0) + 0.5) * f - 0.5
    patch = np.zeros(((y1 - y0) * f, (x1 - x0) * f), np.uint8)
    cv2.fillPoly(patch, [np.round(fine * 256).astype(np.int32).reshape(-1, 1, 2)], 255,
                 cv2.LINE_8, shift=8)
    cover = cv2.resize(patch.astype(np.float32) / 255, (x1 - x0, y1 - y0),
                       interpolation=cv2.INTER_AREA)[..., None]
    region = image[y0:y1, x0:x1]
    region[:] = region * (1 - cover) + np.asarray(bgr, np.float32) * cover


def render(pose: tuple[float, float, float], rng: np.random.Generator | None = None, *,
           square: bool = True, square_size_m: float = 0.20, noise: float = 4.0,
           blur_px: float = 0.0, light: float = 1.0, distractors: tuple[str, ...] = (),
           camera: CameraModel | None = None) -> np.ndarray:
    """Return a 640x480 bgr8 frame of the wall, the square and distractors seen from pose."""
    image = np.empty((HEIGHT, WIDTH, 3), np.float32)
    image[:] = WALL_BGR
    image[HEIGHT // 2 + 60:] = FLOOR_BGR
    h = square_size_m / 2
    if 'disc' in distractors:
        fill(image, disc((0.5, 0.25), 0.12), pose, ORANGE_BGR, camera)
    if 'bar' in distractors:
        fill(image, outline((-0.5, 0.25), 0.3, 0.03), pose, ORANGE_BGR, camera)
    if 'blue_square' in distractors:
        fill(image, outline((0.35, 0.6), h, h), pose, (200, 80, 20), camera)
    if square:
        fill(image, outline((0.0, 0.25), h, h), pose, ORANGE_BGR, camera)
    if blur_px > 0:
        image = cv2.GaussianBlur(image, (0, 0), blur_px)
    image *= light
    if rng is not None and noise > 0:
        image += rng.normal(0, noise, image.shape).astype(np.float32)
    return np.clip(image, 0, 255).astype(np.uint8)


def truth(pose: tuple[float, float, float]) -> tuple[float, float]:
    """The true (alpha, distance) of the square from the robot's centre."""
    x, y, theta = pose
    alpha = (math.atan2(-y, -x) - theta + math.pi) % (2 * math.pi) - math.pi
    return alpha, math.hypot(x, y)


def square_corners_px(pose: tuple[float, float, float], square_size_m: float = 0.20,
                      camera: CameraModel | None = None) -> np.ndarray:
    """The square's corners (TL, TR, BR, BL as the camera sees them) in pixels."""
    h = square_size_m / 2
    world = np.array([[0, -h, 0.25 + h], [0, h, 0.25 + h], [0, h, 0.25 - h],
                      [0, -h, 0.25 - h]])
    return project(to_optical(world, pose), camera)


CAMERA = fisheye_camera(WIDTH, HEIGHT, FOCAL_PX)
"""The model of the camera these frames are drawn with."""


def whole_square_in_view(pose: tuple[float, float, float], margin_px: float = 3.0) -> bool:
    """True when the square's whole (curved) outline is inside the image, off the border."""
    pixels = project(to_optical(outline((0.0, 0.25), 0.1, 0.1), pose))
    return bool(np.all(pixels >= margin_px) and np.all(pixels[:, 0] <= WIDTH - 1 - margin_px)
                and np.all(pixels[:, 1] <= HEIGHT - 1 - margin_px))
