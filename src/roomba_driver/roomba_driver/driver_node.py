"""ROS wiring of the Roomba driver: parameters, `cmd_vel` in, odometry, battery and state out."""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Bool

from roomba_driver import oi
from roomba_driver.driver import DriverConfig, LinkState, RoombaDriver
from roomba_driver.kinematics import Odometry as WheelOdometry

POLL_PERIOD_S = 0.015
STATUS_PERIOD_S = 1.0

CHARGING_STATUS = {
    0: BatteryState.POWER_SUPPLY_STATUS_DISCHARGING,
    1: BatteryState.POWER_SUPPLY_STATUS_CHARGING,
    2: BatteryState.POWER_SUPPLY_STATUS_CHARGING,
    3: BatteryState.POWER_SUPPLY_STATUS_CHARGING,
    4: BatteryState.POWER_SUPPLY_STATUS_NOT_CHARGING,
    5: BatteryState.POWER_SUPPLY_STATUS_NOT_CHARGING,
}
OI_MODES = {mode.value: mode.name.lower() for mode in oi.OIMode}
LINK_LEVEL = {
    LinkState.UP: DiagnosticStatus.OK,
    LinkState.UNKNOWN: DiagnosticStatus.WARN,
    LinkState.DOWN: DiagnosticStatus.ERROR,
}


@dataclasses.dataclass(frozen=True)
class NodeConfig:
    """The node's parameters, read once at start-up."""

    driver: DriverConfig
    """Port, baud, mode and timeouts of the serial driver."""
    stamped: bool = False
    """Take geometry_msgs/TwistStamped on cmd_vel instead of Twist."""
    odom_frame_id: str = 'odom'
    """Frame of the odometry pose."""
    base_frame_id: str = 'base_footprint'
    """Frame of the robot body (child frame of the odometry)."""


class DriverNode(Node):
    """Drive a Roomba over serial from `cmd_vel` and publish what it senses."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('driver', **kwargs)
        self.config = self._read_parameters()
        self.driver = RoombaDriver(self.config.driver)
        self.odometry = WheelOdometry()
        self._flags: tuple[bool, bool, bool, bool] | None = None
        self._link = self.driver.link
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.odom_pub = self.create_publisher(Odometry, 'odom', 10)
        self.battery_pub = self.create_publisher(BatteryState, 'battery', 10)
        self.docked_pub = self.create_publisher(Bool, 'docked', latched)
        self.bumper_pub = self.create_publisher(Bool, 'bumper', latched)
        self.cliff_pub = self.create_publisher(Bool, 'cliff', latched)
        self.wheel_drop_pub = self.create_publisher(Bool, 'wheel_drop', latched)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, 'diagnostics', 10)
        if self.config.stamped:
            self.create_subscription(TwistStamped, 'cmd_vel', self._on_cmd_vel_stamped, 10)
        else:
            self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
        self.create_timer(POLL_PERIOD_S, self._on_poll)
        self.create_timer(STATUS_PERIOD_S, self._on_status)
        self.get_logger().info(
            f'driving {self.config.driver.port} at {self.config.driver.baud} baud in '
            f'{self.config.driver.mode} mode')

    def _read_parameters(self) -> NodeConfig:
        defaults = DriverConfig()
        described = {
            'port': (defaults.port, 'serial device of the robot, e.g. /dev/rfcomm0'),
            'baud': (defaults.baud, 'serial rate: 115200 (Roomba 600, Create 2) or 57600'),
            'mode': (defaults.mode, "OI mode to drive in: 'safe' or 'full' (no safety)"),
            'cmd_timeout_s': (defaults.cmd_timeout_s,
                              'stop the wheels when no command came for this long'),
            'link_timeout_s': (defaults.link_timeout_s,
                               'declare the link lost after this long without valid data'),
            'stamped': (False, 'cmd_vel carries geometry_msgs/TwistStamped'),
            'odom_frame_id': ('odom', 'frame of the odometry pose'),
            'base_frame_id': ('base_footprint', 'frame of the robot body'),
        }
        # Floats are dynamically typed so that `cmd_timeout_s:=1` is accepted as well as 1.0.
        values = {
            name: self.declare_parameter(name, default, ParameterDescriptor(
                description=text, dynamic_typing=isinstance(default, float))).value
            for name, (default, text) in described.items()}
        driver = DriverConfig(
            port=values['port'], baud=values['baud'], mode=values['mode'],
            cmd_timeout_s=float(values['cmd_timeout_s']),
            link_timeout_s=float(values['link_timeout_s']))
        return NodeConfig(driver=driver, stamped=values['stamped'],
                          odom_frame_id=values['odom_frame_id'],
                          base_frame_id=values['base_frame_id'])

    def _on_cmd_vel(self, msg: Twist) -> None:
        self.driver.command(msg.linear.x, msg.angular.z)

    def _on_cmd_vel_stamped(self, msg: TwistStamped) -> None:
        self._on_cmd_vel(msg.twist)

    def _on_poll(self) -> None:
        states = self.driver.step()
        for event in self.driver.pop_events():
            if event.warning:
                self.get_logger().warning(event.text)
            else:
                self.get_logger().info(event.text)
        if self.driver.link is not self._link:
            self._link = self.driver.link
            self.diagnostics_pub.publish(self._diagnostics_msg(self.get_clock().now().to_msg()))
        if not states:
            return
        last = states[-1]
        # Encoder counts are absolute, so the newest frame of the poll is all odometry needs;
        # its velocities take steady time, as the robot's frames come in wall-clock time.
        step = self.odometry.update(last.left_encoder, last.right_encoder, time.monotonic())
        self.odom_pub.publish(self._odometry_msg(step, self.get_clock().now().to_msg()))
        flags = (last.bumped, last.cliff, last.wheel_dropped, last.on_home_base)
        if flags != self._flags:
            self._publish_flags(flags)

    def _on_status(self) -> None:
        stamp = self.get_clock().now().to_msg()
        sensors = self.driver.sensors
        if sensors is not None:
            self.battery_pub.publish(self._battery_msg(sensors, stamp))
            self._publish_flags((sensors.bumped, sensors.cliff, sensors.wheel_dropped,
                                   sensors.on_home_base))
        self.diagnostics_pub.publish(self._diagnostics_msg(stamp))

    def _publish_flags(self, flags: tuple[bool, bool, bool, bool]) -> None:
        self._flags = flags
        pubs = (self.bumper_pub, self.cliff_pub, self.wheel_drop_pub, self.docked_pub)
        for pub, value in zip(pubs, flags):
            pub.publish(Bool(data=value))

    def _odometry_msg(self, step: Any, stamp: Any) -> Odometry:
        msg = Odometry()
        msg.header.stamp = stamp
        msg.header.frame_id = self.config.odom_frame_id
        msg.child_frame_id = self.config.base_frame_id
        msg.pose.pose.position.x = step.pose.x_m
        msg.pose.pose.position.y = step.pose.y_m
        msg.pose.pose.orientation.z = math.sin(step.pose.theta_rad / 2.0)
        msg.pose.pose.orientation.w = math.cos(step.pose.theta_rad / 2.0)
        msg.twist.twist.linear.x = step.linear_m_s
        msg.twist.twist.angular.z = step.angular_rad_s
        return msg

    def _battery_msg(self, sensors: oi.SensorState, stamp: Any) -> BatteryState:
        msg = BatteryState()
        msg.header.stamp = stamp
        msg.voltage = sensors.voltage_mv / 1000.0
        msg.current = sensors.current_ma / 1000.0
        msg.charge = sensors.charge_mah / 1000.0
        msg.capacity = sensors.capacity_mah / 1000.0
        msg.design_capacity = float('nan')
        msg.temperature = float('nan')
        msg.percentage = (sensors.charge_mah / sensors.capacity_mah
                          if sensors.capacity_mah else float('nan'))
        msg.power_supply_status = CHARGING_STATUS.get(
            sensors.charging_state, BatteryState.POWER_SUPPLY_STATUS_UNKNOWN)
        msg.power_supply_health = (BatteryState.POWER_SUPPLY_HEALTH_UNSPEC_FAILURE
                                   if sensors.charging_state == 5
                                   else BatteryState.POWER_SUPPLY_HEALTH_UNKNOWN)
        msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_NIMH
        msg.present = True
        return msg

    def _diagnostics_msg(self, stamp: Any) -> DiagnosticArray:
        d = self.driver
        status = DiagnosticStatus(
            level=LINK_LEVEL[d.link], name=f'{self.get_name()}: Roomba serial link',
            hardware_id=self.config.driver.port,
            message=f'link {d.link.value}' + ('' if d.link is LinkState.UP else f': {d.reason}'))
        age = d.command_age_s()
        values = {
            'link': d.link.value,
            'baud': str(self.config.driver.baud),
            'requested mode': self.config.driver.mode,
            'oi mode': OI_MODES.get(d.sensors.oi_mode, 'unknown') if d.sensors else 'unknown',
            'command age s': 'never' if age is None else f'{age:.3f}',
            'wheels mm/s (left, right)': 'unknown' if d.wheels is None else str(tuple(d.wheels)),
            'frames': str(d.frames),
            'bad checksums': str(d.bad_checksums),
            'discarded bytes': str(d.discarded_bytes),
            'connections': str(d.connections),
        }
        if d.sensors is not None:
            values['battery voltage V'] = f'{d.sensors.voltage_mv / 1000.0:.3f}'
            values['battery charge mAh'] = str(d.sensors.charge_mah)
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = stamp
        return msg

    def shutdown_robot(self) -> None:
        """Leave the robot stopped and in Passive."""
        self.driver.shutdown()


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = DriverNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # A signal can shut the context down while spin() builds its wait set (ros2/rclpy#398).
        if rclpy.ok():
            raise
    finally:
        node.shutdown_robot()
        node.destroy_node()
        rclpy.try_shutdown()
