"""The view from above as a Foxglove SceneUpdate: square, robot, paths and field of view.

Everything is drawn in the frame `dock_viz.topdown` describes (frame id `dock`): the square at
the origin, x through the robot's position at the trial's first observation, z up. The wall is
not drawn, since the robot cannot know which way it faces; the goal (Table IV: distance 0.18 m)
is the circle around the square and the state space's edge (3 m) the outer circle.
"""

from __future__ import annotations

import math
from typing import Sequence

from dock_task.robot import ROBOT
from dock_task.task import TaskConfig
from foxglove.messages import (ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive,
                               LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
                               SceneUpdate, TextPrimitive, Timestamp, Vector3)

from dock_viz.topdown import Pose2D

__all__ = ['FRAME_ID', 'scene_update']

FRAME_ID = 'dock'
"""The frame of every entity: the square's, as dock_viz.topdown reconstructs it."""

_ORANGE = Color(r=1.0, g=0.45, b=0.0, a=1.0)
_ROBOT = Color(r=0.2, g=0.4, b=0.9, a=0.9)
_PERCEIVED = Color(r=0.1, g=0.7, b=0.2, a=1.0)
_TRUE = Color(r=0.5, g=0.5, b=0.5, a=1.0)
_FOV = Color(r=0.9, g=0.8, b=0.1, a=0.8)
_RING = Color(r=0.6, g=0.6, b=0.6, a=0.6)
_TASK = TaskConfig()


def _yaw_pose(x: float, y: float, yaw: float, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))


def _circle(radius: float, n: int = 72) -> list[Point3]:
    return [Point3(x=radius * math.cos(2 * math.pi * i / n),
                   y=radius * math.sin(2 * math.pi * i / n)) for i in range(n + 1)]


def _line(path: Sequence[Pose2D], color: Color, thickness: float) -> LinePrimitive:
    return LinePrimitive(points=[Point3(x=p.x, y=p.y, z=0.01) for p in path], color=color,
                         thickness=thickness, scale_invariant=True)


def scene_update(stamp_ns: int, perceived: Sequence[Pose2D], truth: Sequence[Pose2D],
                 fov_half_angle_rad: float, task: TaskConfig = _TASK,
                 label: str = '') -> SceneUpdate:
    """One SceneUpdate: the square, the robot at the newest perceived pose, both paths.

    `perceived` comes from dock/observation, `truth` from sim/ground_truth (empty off the
    simulator); the robot is drawn at the newest perceived pose, or the newest true one when
    nothing was perceived, with its field of view: `fov_half_angle_rad` to either side.
    """
    stamp = Timestamp(sec=stamp_ns // 1_000_000_000, nsec=stamp_ns % 1_000_000_000)

    def entity(name: str, **primitives) -> SceneEntity:
        return SceneEntity(timestamp=stamp, frame_id=FRAME_ID, id=name, **primitives)

    entities = [
        entity('square', cubes=[CubePrimitive(
            pose=_yaw_pose(0.0, 0.0, 0.0, z=0.1), size=Vector3(x=0.01, y=0.2, z=0.2),
            color=_ORANGE)]),
        entity('limits', lines=[
            LinePrimitive(points=_circle(task.goal_distance_m), color=_ORANGE, thickness=1.0,
                          scale_invariant=True),
            LinePrimitive(points=_circle(task.distance_limit_m), color=_RING, thickness=1.0,
                          scale_invariant=True)]),
    ]
    paths = []
    if len(truth) > 1:
        paths.append(_line(truth, _TRUE, 2.0))
    if len(perceived) > 1:
        paths.append(_line(perceived, _PERCEIVED, 3.0))
    entities.append(entity('paths', lines=paths))
    robot = perceived[-1] if perceived else (truth[-1] if truth else None)
    if robot is not None:
        camera_x = robot.x + ROBOT.camera_forward_m * math.cos(robot.heading)
        camera_y = robot.y + ROBOT.camera_forward_m * math.sin(robot.heading)
        reach = task.distance_limit_m
        fov = [Point3(x=camera_x + reach * math.cos(robot.heading + side * fov_half_angle_rad),
                      y=camera_y + reach * math.sin(robot.heading + side * fov_half_angle_rad),
                      z=0.02) for side in (1.0, -1.0)]
        camera = Point3(x=camera_x, y=camera_y, z=0.02)
        entities.append(entity(
            'robot',
            cylinders=[CylinderPrimitive(
                pose=_yaw_pose(robot.x, robot.y, robot.heading, z=0.04),
                size=Vector3(x=2 * ROBOT.body_radius_m, y=2 * ROBOT.body_radius_m, z=0.08),
                bottom_scale=1.0, top_scale=1.0, color=_ROBOT)],
            arrows=[ArrowPrimitive(
                pose=_yaw_pose(robot.x, robot.y, robot.heading, z=0.1), shaft_length=0.2,
                shaft_diameter=0.03, head_length=0.08, head_diameter=0.08, color=_ROBOT)],
            lines=[LinePrimitive(points=[fov[0], camera, fov[1]], color=_FOV, thickness=2.0,
                                 scale_invariant=True)],
            texts=[TextPrimitive(pose=_yaw_pose(robot.x, robot.y, 0.0, z=0.3), billboard=True,
                                 font_size=14.0, scale_invariant=True, text=label,
                                 color=Color(r=1.0, g=1.0, b=1.0, a=1.0))] if label else []))
    return SceneUpdate(entities=entities)
