"""Frames of the demo's docking video: the camera image, what the robot knows, the path.

`annotate` writes the step, alpha, distance, action and (at the end) the outcome over the top
of a camera frame in letters about 16 px high on a dark band, and draws the view from above
(dock_viz.topdown's frame: the square at the origin, x through the start) as an inset in the
bottom-right corner: the goal circle, the path so far, the robot with its heading.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import cv2
import numpy as np

from dock_task.robot import ROBOT
from dock_task.task import TaskConfig

from dock_viz.topdown import Pose2D

__all__ = ['FrameInfo', 'annotate']

_FONT = cv2.FONT_HERSHEY_SIMPLEX
_WHITE = (255, 255, 255)
_ORANGE = (0, 115, 255)
_GREEN = (60, 200, 60)
_RED = (60, 60, 230)


class FrameInfo(NamedTuple):
    """What the overlay says about one frame."""

    trial: int
    step: int
    alpha_rad: float
    distance_m: float
    action: str
    outcome: str = ''
    goal_distance_m: float = TaskConfig().goal_distance_m


def annotate(bgr: np.ndarray, info: FrameInfo, path: Sequence[Pose2D], inset_px: int = 200,
             inset_title: str = 'from above') -> np.ndarray:
    """Return a copy of the frame with the overlay text and the top-down inset."""
    out = bgr.copy()
    height, width = out.shape[:2]
    band = out[:56]
    band[:] = (band * 0.15).astype(np.uint8)
    line1 = f'trial {info.trial}  step {info.step:2d}  action: {info.action}'
    line2 = (f'alpha {math.degrees(info.alpha_rad):+6.1f} deg   '
             f'distance {info.distance_m:4.2f} m')
    cv2.putText(out, line1, (10, 22), _FONT, 0.65, _WHITE, 2, cv2.LINE_AA)
    cv2.putText(out, line2, (10, 47), _FONT, 0.65, _WHITE, 2, cv2.LINE_AA)
    if info.outcome:
        color = _GREEN if info.outcome == 'docked' else _RED
        (w, h), _ = cv2.getTextSize(info.outcome.upper(), _FONT, 1.4, 3)
        org = ((width - w) // 2, height // 2 + h // 2)
        cv2.putText(out, info.outcome.upper(), org, _FONT, 1.4, (0, 0, 0), 7, cv2.LINE_AA)
        cv2.putText(out, info.outcome.upper(), org, _FONT, 1.4, color, 3, cv2.LINE_AA)
    _inset(out, path, info.goal_distance_m, inset_px, inset_title)
    return out


def _inset(out: np.ndarray, path: Sequence[Pose2D], goal_m: float, size: int,
           title: str) -> None:
    height, width = out.shape[:2]
    x0, y0 = width - size - 8, height - size - 8
    panel = out[y0:y0 + size, x0:x0 + size]
    panel[:] = (panel * 0.25 + 40).astype(np.uint8)
    cv2.rectangle(out, (x0, y0), (x0 + size - 1, y0 + size - 1), _WHITE, 1)
    cv2.putText(out, title, (x0 + 6, y0 + 16), _FONT, 0.45, _WHITE, 1, cv2.LINE_AA)
    if not path:
        return
    xs = np.array([p.x for p in path] + [0.0])
    ys = np.array([p.y for p in path] + [0.0])
    # The square sits left of centre, the start to its right: the x axis points right.
    span = max(float(np.ptp(xs)), float(np.ptp(ys)), 0.5) * 1.25
    scale = size / span
    cx, cy = (xs.max() + xs.min()) / 2, (ys.max() + ys.min()) / 2

    def px(x: float, y: float) -> tuple[int, int]:
        return (int(round(x0 + size / 2 + (x - cx) * scale)),
                int(round(y0 + size / 2 - (y - cy) * scale)))

    # The square as a dot: which way its wall faces is not known (dock_viz.topdown).
    square = px(0.0, 0.0)
    cv2.circle(out, square, max(2, int(round(goal_m * scale))), _ORANGE, 1, cv2.LINE_AA)
    cv2.circle(out, square, 4, _ORANGE, -1, cv2.LINE_AA)
    points = np.array([px(p.x, p.y) for p in path], np.int32).reshape(-1, 1, 2)
    cv2.polylines(out, [points], False, _GREEN, 2, cv2.LINE_AA)
    robot = path[-1]
    centre = px(robot.x, robot.y)
    radius = max(3, int(round(ROBOT.body_radius_m * scale)))
    cv2.circle(out, centre, radius, _WHITE, 1, cv2.LINE_AA)
    tip = px(robot.x + 0.3 * math.cos(robot.heading), robot.y + 0.3 * math.sin(robot.heading))
    cv2.line(out, centre, tip, _WHITE, 2, cv2.LINE_AA)
