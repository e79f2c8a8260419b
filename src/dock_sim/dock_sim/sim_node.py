"""sim_node: the simulated robot and camera, standing in for the Roomba and its camera.

Subscribes `cmd_vel` (Twist, or TwistStamped with stamped:=true) and `dock/trial`; publishes
`camera/image_raw`, `camera/camera_info`, `sim/ground_truth`, `odom` (with the TF
odom -> base_footprint where tf2 is installed) and `/clock`. The node owns simulated time: it
advances it by `physics_period_s` per tick, `real_time_factor` times faster than the wall clock,
and every other node of the graph follows it with use_sim_time:=true.

When a trial ends (a TrialEvent other than OUTCOME_STARTED), reset:=teleport puts the robot at
a new random start of `start_preset`'s distribution (as is the first); reset:=drive never
moves it: the robot's own reset behaviour must drive it to a new start, and the wall the square
hangs on is solid (`hazard/bumper` while the body touches it, the wheels stopped until a
command moves the robot away).

With robot:=serial the robot is a virtual Roomba behind a pseudo-terminal at `serial_link`,
driven by driver_node over the Open Interface, real serial bytes included; sim_node then takes
no cmd_vel, publishes no odometry or hazards (driver_node does, from the virtual Roomba, whose
body the wall stops with reset:=drive) and renders the virtual Roomba's pose. That
robot runs on the wall clock, so the real-time factor is 1 in this mode.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import pathlib

import numpy as np
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.params import declare_params, Param, ParamError
from dock_ros.qos import LATCHED_QOS, TRIAL_QOS
from dock_ros.run import run_node
from dock_task.starts import START_PRESETS
from dock_task.task import Outcome
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Bool

from dock_sim.camera import CAMERA_PRESETS
from dock_sim.render import Renderer, Scene
from dock_sim.robot import CommandGate, SimRobot
from dock_sim.ros_conversions import (camera_info_msg, image_msg, observation_msg,
                                      odometry_msg, transform_msg, twist_command)
from dock_sim.virtual_roomba import VirtualRoomba
from dock_sim.world import WorldConfig

PARAMS = {
    'real_time_factor': Param(1.0, 'Simulated seconds per wall-clock second.', low=0.0,
                              low_open=True, high=100.0),
    'physics_period_s': Param(0.05, 'Simulated time advanced per tick; /clock is published per '
                              'tick.', low=0.001, high=0.5),
    'camera_rate_hz': Param(10.0, 'Camera frames per simulated second.', low=0.0,
                            low_open=True, high=100.0),
    'cmd_timeout_s': Param(0.5, 'Stop the robot when no valid command came for this long '
                           '(sim time).', low=0.0, low_open=True, high=10.0),
    'stamped': Param(False, 'Subscribe to cmd_vel as geometry_msgs/TwistStamped instead of '
                     'Twist.'),
    'seed': Param(0, 'Seed of the start poses, actuation noise and image noise.', low=0),
    'square_size_m': Param(0.20, 'Side of the orange square.', low=0.0, low_open=True,
                           high=2.0),
    'distractors': Param(False, 'Put orange and square objects that are not the dock on the '
                         'wall.'),
    'noise_std': Param(4.0, 'Image sensor noise, standard deviation in intensity levels.',
                       low=0.0, high=100.0),
    'blur_sigma': Param(0.0, 'Gaussian blur of the optics in pixels (0 is sharp).', low=0.0,
                        high=20.0),
    'frame_id': Param('camera_optical_frame', 'frame_id of the images and camera info.'),
    'camera': Param('fisheye', 'fisheye: the ~205 deg equidistant lens; webcam: a 66 deg '
                    'pinhole USB webcam (plumb_bob).', choices=tuple(CAMERA_PRESETS)),
    'start_preset': Param('wide', 'Start distribution of the first start and the teleports '
                          '(dock_task.starts.START_PRESETS): wide, 1.2-2.6 m; vicinity, 0.6-1.5 '
                          'm, the Fig. 5 world.', choices=tuple(START_PRESETS)),
    'reset': Param('teleport', 'teleport: a new random start after each trial; drive: never '
                   'move the robot (its own reset behaviour must), the wall solid.',
                   choices=('teleport', 'drive')),
    'odom_frame_id': Param('odom', 'Frame of the odometry (header.frame_id of odom).'),
    'base_frame_id': Param('base_footprint', 'The robot frame odometry tracks '
                           '(child_frame_id).'),
    'robot': Param('kinematic', 'kinematic: follow cmd_vel; serial: a virtual Roomba on a pty '
                   'that driver_node drives.', choices=('kinematic', 'serial')),
    'serial_link': Param('/tmp/virtual_roomba', 'robot:=serial: path of the virtual Roomba '
                         'port.'),
}
"""sim_node's parameters, each with its range or allowed values."""

_KNOWN_OUTCOMES = {int(o) for o in Outcome}


@dataclasses.dataclass(frozen=True)
class SimParams:
    """sim_node's parameters, read once at start."""

    real_time_factor: float
    physics_period_s: float
    camera_rate_hz: float
    cmd_timeout_s: float
    stamped: bool
    seed: int
    square_size_m: float
    distractors: bool
    noise_std: float
    blur_sigma: float
    frame_id: str
    camera: str
    start_preset: str
    reset: str
    odom_frame_id: str
    base_frame_id: str
    robot: str
    serial_link: str


def _tf_message_class() -> type | None:
    """tf2_msgs/TFMessage where tf2 is installed (a full ROS install), else None."""
    try:
        return importlib.import_module('tf2_msgs.msg').TFMessage
    except ImportError:
        return None


class SimNode(Node):
    """Simulate the robot, its camera and the clock."""

    def __init__(self, **kwargs) -> None:
        super().__init__('sim', **kwargs)
        p = SimParams(**declare_params(self, PARAMS))
        if p.robot == 'serial' and not pathlib.Path(p.serial_link).parent.is_dir():
            raise ParamError(f'parameter serial_link: got {p.serial_link!r}, whose folder does '
                             'not exist; allowed: a path in an existing folder')
        if p.robot == 'serial' and p.real_time_factor != 1.0:
            self.get_logger().warning('robot:=serial runs on the wall clock: real_time_factor '
                                      f'{p.real_time_factor} ignored, using 1.0')
            p = dataclasses.replace(p, real_time_factor=1.0)
        self.params = p
        rng = np.random.default_rng(p.seed)
        model, field_deg = CAMERA_PRESETS[p.camera]
        self.camera = dataclasses.replace(model, frame_id=p.frame_id)
        self.renderer = Renderer(self.camera, Scene(square_size_m=p.square_size_m,
                                                    distractors=p.distractors,
                                                    noise_std=p.noise_std,
                                                    blur_sigma=p.blur_sigma,
                                                    max_field_deg=field_deg), rng)
        self.robot = SimRobot(WorldConfig(**dataclasses.asdict(START_PRESETS[p.start_preset])),
                              rng, wall=p.reset == 'drive')
        self.gate = CommandGate(timeout_s=p.cmd_timeout_s)
        self.roomba = None
        if p.robot == 'serial':
            # reset:=drive: the virtual Roomba's body is kept out of the square's wall (x = 0)
            # and presses its bumper there, reported by driver_node.
            self.roomba = VirtualRoomba(link_path=p.serial_link,
                                        wall_x_m=0.0 if p.reset == 'drive' else None)
            self.roomba.set_pose(*self.robot.pose)
        self._camera_info = self.camera.camera_info()
        self._sim_ns = 0
        self._period_ns = round(p.physics_period_s * 1e9)
        self._frame_ns = round(1e9 / p.camera_rate_hz)
        self._next_frame_ns = 0
        self._refused: set[str] = set()
        self._odom_pose = np.zeros(3)
        self._bumper: bool | None = None

        qos = QoSProfile(depth=2)
        self._image_pub = self.create_publisher(Image, 'camera/image_raw', qos)
        self._info_pub = self.create_publisher(CameraInfo, 'camera/camera_info', qos)
        self._truth_pub = self.create_publisher(DockObservation, 'sim/ground_truth', 10)
        self._clock_pub = self.create_publisher(ClockMsg, '/clock', 10)
        self._odom_pub = self._tf_pub = self._bumper_pub = None
        if self.roomba is not None:
            self.get_logger().info(f'virtual Roomba on {self.roomba.port}: run driver_node '
                                   f'with port:={self.roomba.port}')
        else:
            if p.stamped:
                self.create_subscription(TwistStamped, 'cmd_vel',
                                         lambda m: self._on_cmd_vel(m.twist), 10)
            else:
                self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
            self._odom_pub = self.create_publisher(Odometry, 'odom', 10)
            tf_message = _tf_message_class()
            if tf_message is None:
                self.get_logger().info('tf2_msgs is not installed: no TF published, odom only')
            else:
                self._tf_message = tf_message
                self._tf_pub = self.create_publisher(tf_message, '/tf', 10)
            if p.reset == 'drive':
                self._bumper_pub = self.create_publisher(Bool, 'hazard/bumper', LATCHED_QOS)
        self.create_subscription(TrialEvent, 'dock/trial', self._on_dock_trial, TRIAL_QOS)
        self.create_timer(p.physics_period_s / p.real_time_factor, self._on_tick,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        alpha, distance = self.robot.state()
        self.get_logger().info(
            f'simulating at {p.real_time_factor}x real time, camera {p.camera} at '
            f'{p.camera_rate_hz} Hz, reset:={p.reset}, starts of preset {p.start_preset}, '
            'robot starts at alpha '
            f'{math.degrees(alpha):.1f} deg, distance {distance:.2f} m')

    def _stamp(self) -> Time:
        return Time(sec=self._sim_ns // 1_000_000_000, nanosec=self._sim_ns % 1_000_000_000)

    def _now_s(self) -> float:
        return self._sim_ns * 1e-9

    def _on_cmd_vel(self, twist: Twist) -> None:
        refusal = self.gate.offer(*twist_command(twist), self._now_s())
        if refusal is not None and refusal[0] not in self._refused:
            self._refused.add(refusal[0])
            self.get_logger().warning(
                f'refused cmd_vel: {refusal[1]}; treated as no command (logged once per kind)')

    def _on_dock_trial(self, event: TrialEvent) -> None:
        if event.outcome not in _KNOWN_OUTCOMES:
            self.get_logger().warning(
                f'ignoring dock/trial event of trial {event.trial}: unknown outcome '
                f'{event.outcome} (known: {sorted(_KNOWN_OUTCOMES)})')
            return
        drive = self.params.reset == 'drive'
        if event.outcome == TrialEvent.OUTCOME_STARTED:
            if drive:  # where the robot's own reset put it: the position angle it cannot see
                self.get_logger().info(f'trial {event.trial} started at {self._where()}')
            return
        outcome = Outcome(event.outcome).name.lower()
        if drive:
            self.get_logger().info(f'trial {event.trial} ended ({outcome}) at {self._where()}; '
                                   'reset:=drive: the robot stays there')
            return
        self.gate = CommandGate(timeout_s=self.params.cmd_timeout_s)
        pose = self.robot.reset()
        if self.roomba is not None:
            self.roomba.set_pose(*pose)
        alpha, distance = self.robot.state()
        self.get_logger().info(
            f'trial {event.trial} ended ({outcome}); new start at alpha '
            f'{math.degrees(alpha):.1f} deg, distance {distance:.2f} m')

    def _where(self) -> str:
        """The robot's true state, and its position angle from the wall's normal (x axis)."""
        alpha, distance = self.robot.state()
        x, y = self.robot.pose[:2]
        return (f'alpha {math.degrees(alpha):.1f} deg, distance {distance:.2f} m, '
                f"{math.degrees(math.atan2(y, x)):.0f} deg off the wall's normal")

    def _on_tick(self) -> None:
        self._sim_ns += self._period_ns
        dt = self.params.physics_period_s
        if self.roomba is not None:
            self.robot.pose = np.array(self.roomba.pose)
            speed = turn_rate = 0.0
        else:
            speed, turn_rate = self.gate.command(self._now_s())
            before = self.robot.pose.copy()
            after = self.robot.drive(speed, turn_rate, dt)
            self._odom_pose = _carry(self._odom_pose, before, after)
        stamp = self._stamp()
        self._clock_pub.publish(ClockMsg(clock=stamp))
        if self._odom_pub is not None:
            self._publish_odom(stamp, *self.robot.velocity)
        if self._bumper_pub is not None and self.robot.bumper != self._bumper:
            self._bumper = self.robot.bumper
            self._bumper_pub.publish(Bool(data=self._bumper))
            if self._bumper:
                self.get_logger().info('bumper: the body touches the wall; wheels stopped '
                                       'until a command moves the robot away')
        if self._sim_ns >= self._next_frame_ns:
            self._next_frame_ns += self._frame_ns
            self._publish_frame(stamp)

    def _publish_odom(self, stamp: Time, speed: float, turn_rate: float) -> None:
        p = self.params
        self._odom_pub.publish(odometry_msg(self._odom_pose, speed, turn_rate, stamp,
                                            p.odom_frame_id, p.base_frame_id))
        if self._tf_pub is not None:
            self._tf_pub.publish(self._tf_message(transforms=[transform_msg(
                self._odom_pose, stamp, p.odom_frame_id, p.base_frame_id)]))

    def _publish_frame(self, stamp: Time) -> None:
        pose = self.robot.pose
        frame_id = self.params.frame_id
        self._image_pub.publish(image_msg(self.renderer.render(pose), stamp, frame_id))
        self._info_pub.publish(camera_info_msg(self._camera_info, stamp, frame_id))
        alpha, distance = self.robot.state()
        self._truth_pub.publish(observation_msg(alpha, distance,
                                                self.renderer.square_in_view(pose), stamp))

    def destroy_node(self) -> None:
        """Release the virtual Roomba's pty with the node."""
        if self.roomba is not None:
            self.roomba.close()
        super().destroy_node()


def _carry(odom: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Odometry moved by the robot's motion from pose before to after (world frame).

    As wheel odometry does: it starts at zero and follows the wheels, so a teleport (the
    robot carried to a start) does not move it.
    """
    c, s = math.cos(before[2]), math.sin(before[2])
    dx, dy = after[0] - before[0], after[1] - before[1]
    forward, left = c * dx + s * dy, -s * dx + c * dy
    c, s = math.cos(odom[2]), math.sin(odom[2])
    yaw = math.remainder(odom[2] + after[2] - before[2], 2 * math.pi)
    return np.array([odom[0] + c * forward - s * left, odom[1] + s * forward + c * left, yaw])


def main(args=None) -> None:
    run_node(SimNode, args, name='sim')


if __name__ == '__main__':
    main()
