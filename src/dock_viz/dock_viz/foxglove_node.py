"""foxglove_node: the graph live in the Foxglove app, over its WebSocket protocol.

It subscribes the graph's topics and serves them with the `foxglove-sdk` package, so the app
(desktop or browser: "Open connection", Foxglove WebSocket, `ws://localhost:8765`) shows the
robot on any install, without ROS on the viewing side. Channels:

- `/camera/image`, `/dock/debug_image` (foxglove.CompressedImage, JPEG): camera/image_raw and
  perception's image with the detection drawn, at most `image_rate_hz`, subscribed on the graph
  only while a client watches them;
- `/camera/calibration` (foxglove.CameraCalibration): camera/camera_info, at the same rate, for
  the Image panel (which places an image by its calibration) and the 3D panel's camera;
- `/dock/observation`, `/sim/ground_truth` (JSON): visible, alpha in degrees, distance in metres;
- `/cmd_vel` (JSON): forward speed and turn rate in degrees per second;
- `/dock/trial` (JSON): trial, outcome by name, steps, return, learning, reason;
- `/dock/scene` (foxglove.SceneUpdate): the view from above in the square's frame (`dock`):
  the square, the goal and state-space circles, the robot with its field of view, the path as
  perceived (green) and, from sim/ground_truth where there is one, the true path (grey). The
  frame is dock_viz.topdown's: the square at the origin, x through the trial's first position,
  the heading integrated from odom (when published) or from the commanded turns.

Every message is stamped with the ROS clock (sim time under use_sim_time:=true).
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import foxglove
import numpy as np
from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.geometry import yaw_from_quaternion
from dock_ros.params import declare_params, Param
from dock_ros.qos import SENSOR_SUB_QOS, TRIAL_QOS
from dock_ros.run import run_node
from dock_task.task import Outcome, TaskConfig
from foxglove.channels import (CameraCalibrationChannel, CompressedImageChannel,
                               SceneUpdateChannel)
from foxglove.messages import CameraCalibration, CompressedImage, Timestamp
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image

from dock_viz.scene import scene_update
from dock_viz.topdown import PathTracker

CHANNELS = ('/camera/image', '/dock/debug_image', '/camera/calibration', '/dock/observation',
            '/sim/ground_truth', '/cmd_vel', '/dock/trial', '/dock/scene')
"""Every channel the node advertises."""

# ROS's name of OpenCV's fisheye model (REP-104) is Foxglove's kannala_brandt; the others match.
_FOXGLOVE_DISTORTION = {'equidistant': 'kannala_brandt'}

_OBSERVATION_SCHEMA = {'type': 'object', 'properties': {
    'visible': {'type': 'boolean'}, 'partial': {'type': 'boolean'},
    'alpha_deg': {'type': 'number'}, 'distance_m': {'type': 'number'}}}
_CMD_SCHEMA = {'type': 'object', 'properties': {
    'forward_m_s': {'type': 'number'}, 'turn_deg_s': {'type': 'number'}}}
_TRIAL_SCHEMA = {'type': 'object', 'properties': {
    'trial': {'type': 'integer'}, 'outcome': {'type': 'string'},
    'steps': {'type': 'integer'}, 'total_reward': {'type': 'number'},
    'learning': {'type': 'boolean'}, 'reason': {'type': 'string'}}}

PARAMS = {
    'host': Param('127.0.0.1', 'Address the WebSocket server listens on (0.0.0.0: every '
                  'interface, to watch from another machine).'),
    'port': Param(8765, 'TCP port of the WebSocket server (0: any free port, logged).',
                  low=0, high=65535),
    'image_rate_hz': Param(5.0, 'Images per second at most on each image channel (ROS clock).',
                           low=0.0, low_open=True),
    'scene_rate_hz': Param(5.0, 'Scene updates per second (wall clock).', low=0.0,
                           low_open=True),
    'jpeg_quality': Param(80, 'JPEG quality of the image channels.', low=1, high=100),
    'stamped': Param(False, 'Subscribe to cmd_vel as geometry_msgs/TwistStamped.'),
    'fov_half_angle_deg': Param(TaskConfig().alpha_limit_deg, 'Half the field of view drawn '
                                'in the scene (default: the state space, Table IV).',
                                low=0.0, high=180.0),
}


class FoxgloveNode(Node):
    """Serve the graph's topics to Foxglove over its WebSocket protocol."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('foxglove', **kwargs)
        p = declare_params(self, PARAMS)
        self._image_period_ns = round(1e9 / p['image_rate_hz'])
        self._jpeg_quality = p['jpeg_quality']
        self._fov = math.radians(p['fov_half_angle_deg'])
        self._fox = foxglove.Context()
        self._server = foxglove.start_server(name='dock-lspi', host=p['host'], port=p['port'],
                                             context=self._fox)
        self.port = self._server.port
        ctx = self._fox
        self._images = {
            'camera/image_raw': CompressedImageChannel('/camera/image', context=ctx),
            'dock/debug_image': CompressedImageChannel('/dock/debug_image', context=ctx)}
        self._calibration = CameraCalibrationChannel('/camera/calibration', context=ctx)
        # When each image_rate_hz-limited channel was last sent, by the topic it comes from.
        self._last_sent_ns = dict.fromkeys([*self._images, 'camera/camera_info'],
                                           -self._image_period_ns)
        self._observation = foxglove.Channel('/dock/observation', schema=_OBSERVATION_SCHEMA,
                                             context=ctx)
        self._truth = foxglove.Channel('/sim/ground_truth', schema=_OBSERVATION_SCHEMA,
                                       context=ctx)
        self._cmd = foxglove.Channel('/cmd_vel', schema=_CMD_SCHEMA, context=ctx)
        self._trial = foxglove.Channel('/dock/trial', schema=_TRIAL_SCHEMA, context=ctx)
        self._scene = SceneUpdateChannel('/dock/scene', context=ctx)
        self._perceived = PathTracker()
        self._true_path = PathTracker()
        self._in_trial = False
        self._label = ''

        self._image_subscriptions: dict[str, Any] = {}
        self.create_subscription(DockObservation, 'dock/observation', self._on_observation, 10)
        self.create_subscription(DockObservation, 'sim/ground_truth', self._on_ground_truth, 10)
        if p['stamped']:
            self.create_subscription(TwistStamped, 'cmd_vel',
                                     lambda m: self._on_cmd_vel(m.twist), 10)
        else:
            self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
        self.create_subscription(TrialEvent, 'dock/trial', self._on_dock_trial, TRIAL_QOS)
        self.create_subscription(Odometry, 'odom', self._on_odom, 10)
        self.create_subscription(CameraInfo, 'camera/camera_info', self._on_camera_info,
                                 SENSOR_SUB_QOS)
        self.create_timer(1.0 / p['scene_rate_hz'], self._on_scene_timer,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'serving Foxglove on ws://{p["host"]}:{self.port} '
                               f'(channels {", ".join(CHANNELS)})')

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _due(self, topic: str, channel: Any, now: int) -> bool:
        """Whether a client watches the channel and image_rate_hz allows a message now."""
        return (channel.has_sinks()
                and now - self._last_sent_ns[topic] >= self._image_period_ns)

    def _on_image(self, topic: str, msg: Image) -> None:
        channel = self._images[topic]
        now = self._now_ns()
        if not self._due(topic, channel, now):
            return
        channels = {'bgr8': 3, 'rgb8': 3, 'mono8': 1}.get(msg.encoding)
        if channels is None:
            return
        pixels = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.step)
        pixels = pixels[:, :msg.width * channels].reshape(msg.height, msg.width, channels)
        if msg.encoding == 'rgb8':
            pixels = pixels[:, :, ::-1]
        ok, jpeg = cv2.imencode('.jpg', pixels, [cv2.IMWRITE_JPEG_QUALITY, self._jpeg_quality])
        if not ok:
            return
        self._last_sent_ns[topic] = now
        stamp = msg.header.stamp
        channel.log(CompressedImage(timestamp=Timestamp(sec=stamp.sec, nsec=stamp.nanosec),
                                    frame_id=msg.header.frame_id, data=jpeg.tobytes(),
                                    format='jpeg'), log_time=now)

    def _on_camera_info(self, msg: CameraInfo) -> None:
        now = self._now_ns()
        if not self._due('camera/camera_info', self._calibration, now):
            return
        self._last_sent_ns['camera/camera_info'] = now
        stamp = msg.header.stamp
        self._calibration.log(CameraCalibration(
            timestamp=Timestamp(sec=stamp.sec, nsec=stamp.nanosec),
            frame_id=msg.header.frame_id, width=msg.width, height=msg.height,
            distortion_model=_FOXGLOVE_DISTORTION.get(msg.distortion_model, msg.distortion_model),
            D=list(msg.d), K=list(msg.k), R=list(msg.r), P=list(msg.p)), log_time=now)

    def _log_observation(self, channel: foxglove.Channel, msg: DockObservation) -> None:
        channel.log({'visible': msg.visible, 'partial': msg.partial,
                     'alpha_deg': _finite(math.degrees(msg.alpha)),
                     'distance_m': _finite(msg.distance)}, log_time=self._now_ns())

    def _on_observation(self, msg: DockObservation) -> None:
        self._log_observation(self._observation, msg)
        if self._in_trial and msg.visible:
            self._perceived.on_observation(self._now_ns() * 1e-9, msg.alpha, msg.distance)

    def _on_ground_truth(self, msg: DockObservation) -> None:
        self._log_observation(self._truth, msg)
        if self._in_trial:
            self._true_path.on_observation(self._now_ns() * 1e-9, msg.alpha, msg.distance)

    def _on_cmd_vel(self, msg: Twist) -> None:
        t = self._now_ns() * 1e-9
        for tracker in (self._perceived, self._true_path):
            tracker.on_turn_rate(t, msg.angular.z)
        self._cmd.log({'forward_m_s': msg.linear.x, 'turn_deg_s': math.degrees(msg.angular.z)},
                      log_time=self._now_ns())

    def _on_odom(self, msg: Odometry) -> None:
        q = msg.pose.pose.orientation
        yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
        for tracker in (self._perceived, self._true_path):
            tracker.on_yaw(yaw)

    def _on_dock_trial(self, msg: TrialEvent) -> None:
        outcome = _outcome_name(msg.outcome)
        self._trial.log({'trial': msg.trial, 'outcome': outcome, 'steps': msg.steps,
                         'total_reward': msg.total_reward, 'learning': msg.learning,
                         'reason': msg.reason}, log_time=self._now_ns())
        kind = 'learning' if msg.learning else 'evaluation'
        if msg.outcome == TrialEvent.OUTCOME_STARTED:
            self._perceived.start_trial()
            self._true_path.start_trial()
            self._in_trial = True
            self._label = f'trial {msg.trial} ({kind})'
        else:
            self._in_trial = False
            self._label = f'trial {msg.trial} ({kind}): {outcome}'

    def _sync_image_subscriptions(self) -> None:
        # Images are taken from the graph only while a client watches them: a 640x480 frame
        # costs a deserialisation here, and perception draws its debug image only when it has
        # a subscriber.
        for topic, channel in self._images.items():
            watched = channel.has_sinks()
            if watched and topic not in self._image_subscriptions:
                self._image_subscriptions[topic] = self.create_subscription(
                    Image, topic, lambda m, t=topic: self._on_image(t, m), SENSOR_SUB_QOS)
            elif not watched and topic in self._image_subscriptions:
                self.destroy_subscription(self._image_subscriptions.pop(topic))

    def _on_scene_timer(self) -> None:
        self._sync_image_subscriptions()
        if not self._scene.has_sinks():
            return
        self._scene.log(scene_update(self._now_ns(), self._perceived.path,
                                     self._true_path.path, self._fov, label=self._label),
                        log_time=self._now_ns())

    def destroy_node(self) -> None:
        """Close the WebSocket server with the node."""
        self._server.stop()
        super().destroy_node()


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _outcome_name(outcome: int) -> str:
    if outcome == TrialEvent.OUTCOME_STARTED:
        return 'started'  # Outcome's first name for 0 is RUNNING
    try:
        return Outcome(outcome).name.lower()
    except ValueError:
        return f'outcome {outcome}'


def main(args: list[str] | None = None) -> None:
    run_node(FoxgloveNode, args, name='foxglove')


if __name__ == '__main__':
    main()
