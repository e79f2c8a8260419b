"""perception_node: camera images in, the paper's state (alpha, distance) out.

Subscribes `camera/image_raw` and `camera/camera_info` best effort (REP-2003: a consumer
matches any publisher); publishes `dock/observation` (the stamp of the image it came from, the
frame `base_frame_id` its values are measured in; visible false when no square is found),
`dock/debug_image` (the detection drawn, reliable, only while someone listens) and
`detected_dock_pose` (the square's pose in the camera's optical frame, from PnP, when all four
corners are seen). Warnings are throttled per kind, so one fault never hides another.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
from dock_interfaces.msg import DockObservation
from dock_ros.params import declare_params, Param
from dock_ros.qos import SENSOR_SUB_QOS
from dock_ros.run import run_node
from dock_task.robot import ROBOT
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from dock_perception.camera_model import CameraModel
from dock_perception.errors import CalibrationError, CameraModelError, DockPerceptionError, \
    FrameError
from dock_perception.estimators import (INTERPOLATIONS, Estimate, GeometricEstimator,
                                        PaperEstimator, read_paper_calibration)
from dock_perception.ros_conversions import (bgr_to_image, camera_info_to_model, image_to_bgr,
                                             observation, pose_stamped)
from dock_perception.square_detector import Detection, SquareDetector
from dock_perception.throttle import KindThrottle

ESTIMATORS = ('geometric', 'paper')

DEBUG_IMAGE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
"""`dock/debug_image`: a processed image, reliable so RViz's defaults show it; shallow."""

PARAMS = {
    'estimator': Param('geometric', 'geometric (camera model and PnP) or paper (Eq. 14 and '
                       'the 1 m / 2 m calibration)', choices=ESTIMATORS),
    'square_size_m': Param(0.20, 'side of the orange square, metres', low=0.0, low_open=True),
    'camera_forward_m': Param(ROBOT.camera_forward_m, "how far ahead of the robot's centre the "
                              'camera sits, metres', low=-1.0, high=1.0),
    'base_frame_id': Param('base_link', 'frame_id of dock/observation: the frame of the '
                           "robot's centre that alpha and distance are measured from"),
    'calibration_file': Param('', 'calibration YAML written by `calibrate`, for '
                              'estimator:=paper'),
    'interpolation': Param('linear', 'paper estimator distance interpolation: linear (the '
                           'paper) or inverse', choices=INTERPOLATIONS),
    'warn_period_s': Param(5.0, 'at most one warning of each kind per this many seconds',
                           low=0.0),
}
"""The node's parameters: default, description and what is allowed (read once at start)."""


@dataclasses.dataclass(frozen=True)
class PerceptionParams:
    """The node's parameters, read once at start; PARAMS says what each means."""

    estimator: str
    square_size_m: float
    camera_forward_m: float
    base_frame_id: str
    calibration_file: str
    interpolation: str
    warn_period_s: float


class PerceptionNode(Node):
    """Detect the orange square in each image and publish alpha and distance."""

    def __init__(self, **kwargs) -> None:
        super().__init__('perception', **kwargs)
        self.params = p = PerceptionParams(**declare_params(self, PARAMS))
        self._paper = None
        if p.estimator == 'paper':
            if not p.calibration_file:
                raise CalibrationError('estimator:=paper needs calibration_file (run calibrate)')
            self._paper = PaperEstimator(read_paper_calibration(p.calibration_file),
                                         p.interpolation)
        self._camera: CameraModel | None = None
        self._detector = SquareDetector()
        self._geometric: GeometricEstimator | None = None
        self._throttle = KindThrottle(p.warn_period_s)
        self._observation_pub = self.create_publisher(DockObservation, 'dock/observation', 10)
        self._debug_pub = self.create_publisher(Image, 'dock/debug_image', DEBUG_IMAGE_QOS)
        self._pose_pub = self.create_publisher(PoseStamped, 'detected_dock_pose', 10)
        self.create_subscription(CameraInfo, 'camera/camera_info', self._on_camera_info,
                                 SENSOR_SUB_QOS)
        self.create_subscription(Image, 'camera/image_raw', self._on_image_raw, SENSOR_SUB_QOS)
        self.get_logger().info(
            f'estimator {p.estimator}, square {p.square_size_m} m, camera '
            f'{p.camera_forward_m} m ahead of the centre')

    def _warn(self, kind: str, text: str) -> None:
        """Log a warning unless one of the same kind was logged within warn_period_s."""
        if not self._throttle.ready(kind):
            return
        held = self._throttle.take_held(kind)
        self.get_logger().warning(text + (f' ({held} more of this kind were not logged)'
                                          if held else ''))

    def _on_camera_info(self, msg: CameraInfo) -> None:
        try:
            camera = camera_info_to_model(msg)
        except CameraModelError as exc:
            self._warn('camera_info', f'ignoring camera_info: {exc}')
            return
        if self._camera is not None and _same_camera(self._camera, camera):
            return
        self._camera = camera
        self._detector = SquareDetector(camera=camera)
        self._geometric = GeometricEstimator(camera, self.params.square_size_m,
                                             self.params.camera_forward_m)
        self.get_logger().info(
            f'camera model: {camera.distortion_model} {camera.width}x{camera.height}, '
            f'fx {camera.k[0, 0]:.1f}')

    def _on_image_raw(self, msg: Image) -> None:
        try:
            bgr = image_to_bgr(msg)
        except FrameError as exc:
            self._warn(exc.kind, f'ignoring image: {exc}')
            return
        if msg.encoding == 'mono8':
            self._warn('mono8',
                       'mono8 images carry no colour: the orange square cannot be seen')
        if self._camera is not None and (bgr.shape[1], bgr.shape[0]) != (
                self._camera.width, self._camera.height):
            self._warn('camera_size', f'ignoring image: {bgr.shape[1]}x{bgr.shape[0]} but '
                       f'camera_info says {self._camera.width}x{self._camera.height}')
            return
        if self._paper is None and self._geometric is None:
            self._warn('no_camera_info', 'no calibrated camera_info received on '
                       'camera/camera_info yet: the geometric estimator needs one; no '
                       'observation published')
            return
        try:
            detection = self._detector.detect(bgr)
        except FrameError as exc:
            self._warn(exc.kind, f'ignoring image: {exc}')
            return
        estimate = None
        if detection is not None:
            estimate = self._estimate(detection)
        self._observation_pub.publish(observation(msg.header, estimate,
                                                  self.params.base_frame_id))
        if self._geometric is not None and detection is not None:
            geometric = estimate if self._paper is None else self._geometric.estimate(detection)
            pose = pose_stamped(msg.header, geometric) if geometric is not None else None
            if pose is not None:
                self._pose_pub.publish(pose)
        if self._debug_pub.get_subscription_count() > 0:
            self._debug_pub.publish(bgr_to_image(draw(bgr, detection, estimate),
                                                 msg.header.stamp, msg.header.frame_id))

    def _estimate(self, detection: Detection) -> Estimate | None:
        if self._paper is not None:
            return self._paper.estimate(detection)
        return self._geometric.estimate(detection)


def _same_camera(a: CameraModel, b: CameraModel) -> bool:
    return (a.width, a.height, a.distortion_model) == (b.width, b.height, b.distortion_model) \
        and np.array_equal(a.k, b.k) and np.array_equal(a.d, b.d)


def draw(bgr: np.ndarray, detection: Detection | None, estimate: Estimate | None) -> np.ndarray:
    """Return a copy of the image with the detection and the estimate drawn on it."""
    out = bgr.copy()
    if detection is None:
        cv2.putText(out, 'no square', (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 255), 2)
        return out
    outline = np.round(detection.outline_px).astype(np.int32).reshape(-1, 1, 2)
    cv2.polylines(out, [outline], True, (255, 255, 0) if detection.partial else (0, 255, 0), 1)
    if detection.corners_px is not None:
        for u, v in detection.corners_px:
            cv2.circle(out, (int(round(u)), int(round(v))), 3, (255, 0, 255), -1)
    if estimate is not None:
        text = (f'alpha {np.degrees(estimate.alpha_rad):+.1f} deg  '
                f'distance {estimate.distance_m:.2f} m' + ('  partial' if estimate.partial
                                                           else ''))
        cv2.putText(out, text, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 255, 0), 2)
    return out


def main(args=None):
    run_node(PerceptionNode, args, name='perception', refusals=(DockPerceptionError,))


if __name__ == '__main__':
    main()
