"""sim_node: the simulated robot and camera, standing in for the Roomba and its camera.

Subscribes `cmd_vel` (Twist, or TwistStamped with stamped:=true) and `dock/trial`; publishes
`camera/image_raw`, `camera/camera_info`, `sim/ground_truth` and `/clock`. The node owns
simulated time: it advances it by `physics_period_s` per tick, `real_time_factor` times faster
than the wall clock, and every other node of the graph follows it with use_sim_time:=true.
When a trial ends (a TrialEvent other than OUTCOME_STARTED), the robot is put at a new random
start.

With robot:=serial the robot is a virtual Roomba behind a pseudo-terminal at `serial_link`,
driven by driver_node over the Open Interface, real serial bytes included; sim_node then takes
no cmd_vel and renders the virtual Roomba's pose. That robot runs on the wall clock, so the
real-time factor is 1 in this mode.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist, TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, Image

from dock_sim.camera import CameraModel
from dock_sim.render import Renderer, Scene
from dock_sim.robot import CommandGate, SimRobot
from dock_sim.ros_conversions import camera_info_msg, image_msg, observation_msg, twist_command
from dock_sim.virtual_roomba import VirtualRoomba
from dock_sim.world import WorldConfig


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
    robot: str
    serial_link: str


_DESCRIPTIONS = {
    'real_time_factor': (1.0, 'Simulated seconds per wall-clock second.'),
    'physics_period_s': (0.05, 'Simulated time advanced per tick; /clock is published per tick.'),
    'camera_rate_hz': (10.0, 'Camera frames per simulated second.'),
    'cmd_timeout_s': (0.5, 'Stop the robot when no valid command came for this long (sim time).'),
    'stamped': (False, 'Subscribe to cmd_vel as geometry_msgs/TwistStamped instead of Twist.'),
    'seed': (0, 'Seed of the start poses, actuation noise and image noise.'),
    'square_size_m': (0.20, 'Side of the orange square.'),
    'distractors': (False, 'Put orange and square objects that are not the dock on the wall.'),
    'noise_std': (4.0, 'Image sensor noise, standard deviation in intensity levels.'),
    'blur_sigma': (0.0, 'Gaussian blur of the optics in pixels (0 is sharp).'),
    'frame_id': ('camera_optical_frame', 'frame_id of the images and camera info.'),
    'robot': ('kinematic', 'kinematic: follow cmd_vel; serial: a virtual Roomba on a pty that '
                           'driver_node drives.'),
    'serial_link': ('/tmp/virtual_roomba', 'robot:=serial: path of the virtual Roomba port.'),
}


class SimNode(Node):
    """Simulate the robot, its camera and the clock."""

    def __init__(self, **kwargs) -> None:
        super().__init__('sim', **kwargs)
        for name, (default, description) in _DESCRIPTIONS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=description))
        p = SimParams(**{name: self.get_parameter(name).value for name in _DESCRIPTIONS})
        if p.real_time_factor <= 0 or p.physics_period_s <= 0 or p.camera_rate_hz <= 0:
            raise ValueError('real_time_factor, physics_period_s and camera_rate_hz must be '
                             f'positive, got {p.real_time_factor}, {p.physics_period_s}, '
                             f'{p.camera_rate_hz}')
        if p.robot not in ('kinematic', 'serial'):
            raise ValueError(f"robot must be 'kinematic' or 'serial', got {p.robot!r}")
        if p.robot == 'serial' and p.real_time_factor != 1.0:
            self.get_logger().warning('robot:=serial runs on the wall clock: real_time_factor '
                                      f'{p.real_time_factor} ignored, using 1.0')
            p = dataclasses.replace(p, real_time_factor=1.0)
        self.params = p
        rng = np.random.default_rng(p.seed)
        self.camera = CameraModel(frame_id=p.frame_id)
        self.renderer = Renderer(self.camera, Scene(square_size_m=p.square_size_m,
                                                    distractors=p.distractors,
                                                    noise_std=p.noise_std,
                                                    blur_sigma=p.blur_sigma), rng)
        self.robot = SimRobot(WorldConfig(), rng)
        self.gate = CommandGate(timeout_s=p.cmd_timeout_s)
        self.roomba = None
        if p.robot == 'serial':
            self.roomba = VirtualRoomba(link_path=p.serial_link)
            self.roomba.set_pose(*self.robot.pose)
        self._camera_info = self.camera.camera_info()
        self._sim_ns = 0
        self._period_ns = round(p.physics_period_s * 1e9)
        self._frame_ns = round(1e9 / p.camera_rate_hz)
        self._next_frame_ns = 0
        self._refused: set[str] = set()

        qos = QoSProfile(depth=2)
        self._image_pub = self.create_publisher(Image, 'camera/image_raw', qos)
        self._info_pub = self.create_publisher(CameraInfo, 'camera/camera_info', qos)
        self._truth_pub = self.create_publisher(DockObservation, 'sim/ground_truth', 10)
        self._clock_pub = self.create_publisher(ClockMsg, '/clock', 10)
        if self.roomba is not None:
            self.get_logger().info(f'virtual Roomba on {self.roomba.port}: run driver_node '
                                   f'with port:={self.roomba.port}')
        elif p.stamped:
            self.create_subscription(TwistStamped, 'cmd_vel',
                                     lambda m: self._on_cmd_vel(m.twist), 10)
        else:
            self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
        self.create_subscription(TrialEvent, 'dock/trial', self._on_dock_trial, TRIAL_QOS)
        self.create_timer(p.physics_period_s / p.real_time_factor, self._on_tick,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'simulating at {p.real_time_factor}x real time, camera at {p.camera_rate_hz} Hz, '
            f'robot starts at alpha/distance {self.robot.state()}')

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
        if event.outcome == TrialEvent.OUTCOME_STARTED:
            return
        self.gate = CommandGate(timeout_s=self.params.cmd_timeout_s)
        pose = self.robot.reset()
        if self.roomba is not None:
            self.roomba.set_pose(*pose)
        alpha, distance = self.robot.state()
        self.get_logger().info(
            f'trial {event.trial} ended (outcome {event.outcome}); new start at alpha '
            f'{np.degrees(alpha):.1f} deg, distance {distance:.2f} m')

    def _on_tick(self) -> None:
        self._sim_ns += self._period_ns
        if self.roomba is not None:
            self.robot.pose = np.array(self.roomba.pose)
        else:
            speed, turn_rate = self.gate.command(self._now_s())
            self.robot.drive(speed, turn_rate, self.params.physics_period_s)
        stamp = self._stamp()
        self._clock_pub.publish(ClockMsg(clock=stamp))
        if self._sim_ns >= self._next_frame_ns:
            self._next_frame_ns += self._frame_ns
            self._publish_frame(stamp)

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


def main(args=None) -> None:
    rclpy.init(args=args)
    node = SimNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
