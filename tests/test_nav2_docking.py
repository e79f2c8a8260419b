"""The Nav2 docking example turns perception's square pose into the dock pose Table IV means.

Nav2's SimpleChargingDock (opennav_docking, Jazzy) takes detected_dock_pose, moves it into its
fixed frame through TF, composes its orientation with the rotation
`setRPY(external_detection_rotation_roll, _pitch, _yaw)`, keeps the yaw, and shifts it by
`external_detection_translation_x/y` along that yaw. This test does that arithmetic on what
perception estimates from a rendered frame, with the robot's static frames, and checks the dock
lands where docking means: 0.18 m out of the wall, facing it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from dock_perception.camera_model import camera_from_info
from dock_perception.estimators import GeometricEstimator
from dock_perception.square_detector import SquareDetector
from dock_sim.launch_xml import find_package_share
from dock_sim.render import Renderer
from dock_task.robot import ROBOT
from dock_task.task import TaskConfig

PARAMS = yaml.safe_load((find_package_share('dock_bringup') / 'config' /
                         'nav2_docking.yaml').read_text())['docking_server']['ros__parameters']
DOCK = PARAMS[PARAMS['dock_plugins'][0]]
# camera_link -> camera_optical_frame (roll -pi/2, yaw -pi/2): optical x right, y down, z ahead.
OPTICAL_IN_CAMERA = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """tf2's setRPY: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
            @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


@pytest.mark.parametrize('pose', [(1.0, 0.0, math.pi), (1.2, 0.4, math.pi - 0.1),
                                  (0.8, -0.3, math.pi + 0.5)])
def test_dock_pose_is_the_goal_in_front_of_the_square(pose: tuple[float, float, float]) -> None:
    """From a rendered view, the example's parameters put the dock 0.18 m out, facing the wall."""
    renderer = Renderer(rng=np.random.default_rng(0))
    camera = camera_from_info(renderer.camera.camera_info())
    detection = SquareDetector(camera=camera).detect(renderer.render(np.array(pose)))
    estimate = GeometricEstimator(camera, renderer.scene.square_size_m,
                                  ROBOT.camera_forward_m).estimate(detection)
    # detected_dock_pose in base_link, through the launch files' static frames.
    position = OPTICAL_IN_CAMERA @ estimate.position_m + [ROBOT.camera_forward_m, 0.0,
                                                           ROBOT.camera_height_m]
    rotation = OPTICAL_IN_CAMERA @ estimate.rotation
    dock_rotation = rotation @ rpy(DOCK['external_detection_rotation_roll'],
                                   DOCK['external_detection_rotation_pitch'],
                                   DOCK['external_detection_rotation_yaw'])
    yaw = math.atan2(dock_rotation[1, 0], dock_rotation[0, 0])
    dock = position[:2] + DOCK['external_detection_translation_x'] * np.array(
        [math.cos(yaw), math.sin(yaw)]) + DOCK['external_detection_translation_y'] * np.array(
        [-math.sin(yaw), math.cos(yaw)])
    # Truth in base_link: the goal point (goal distance out of the wall), heading into it.
    x, y, theta = pose
    goal = np.array([TaskConfig().goal_distance_m, 0.0]) - [x, y]
    truth = np.array([[math.cos(theta), math.sin(theta)], [-math.sin(theta), math.cos(theta)]]
                     ) @ goal
    np.testing.assert_allclose(dock, truth, atol=0.03)
    heading_error = (yaw - (math.pi - theta) + math.pi) % (2 * math.pi) - math.pi
    assert abs(heading_error) < math.radians(3)
    assert -DOCK['external_detection_translation_x'] == pytest.approx(
        TaskConfig().goal_distance_m)
