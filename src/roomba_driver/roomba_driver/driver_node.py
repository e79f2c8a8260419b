"""ROS wiring of the Roomba driver: parameters, `cmd_vel` in, odometry, TF, battery, state out."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from dock_ros.geometry import quaternion_from_yaw
from dock_ros.params import declare_params, Param
from dock_ros.qos import LATCHED_QOS, SENSOR_PUB_QOS
from dock_ros.run import run_node
from dock_ros.tf import TfSender, transform_stamped
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Bool

from roomba_driver import oi
from roomba_driver.driver import (DriverConfig, LinkState, MODES, RoombaDriver, TURN_MODES,
                                  USABLE_BAUDS)
from roomba_driver.kinematics import (covariance_6x6, odom_transform, OdometryStep,
                                      PLANAR_VARIANCE)
from roomba_driver.kinematics import Odometry as WheelOdometry

POLL_PERIOD_S = 0.005
"""Three reads per 15 ms stream frame: a hazard's stop goes out within ~5 ms of its frame."""
STATUS_PERIOD_S = 1.0
BATTERY_LOW = 0.10
"""Charge fraction under which the battery status is a warning."""

CHARGING_STATUS = {
    0: BatteryState.POWER_SUPPLY_STATUS_DISCHARGING,
    1: BatteryState.POWER_SUPPLY_STATUS_CHARGING,
    2: BatteryState.POWER_SUPPLY_STATUS_CHARGING,
    3: BatteryState.POWER_SUPPLY_STATUS_CHARGING,
    4: BatteryState.POWER_SUPPLY_STATUS_NOT_CHARGING,
    5: BatteryState.POWER_SUPPLY_STATUS_NOT_CHARGING,
}
CHARGING_WORDS = {0: 'not charging', 1: 'reconditioning', 2: 'full charging',
                  3: 'trickle charging', 4: 'waiting', 5: 'charging fault'}
OI_MODES = {mode.value: mode.name.lower() for mode in oi.OIMode}
LINK_LEVEL = {
    LinkState.UP: DiagnosticStatus.OK,
    LinkState.UNKNOWN: DiagnosticStatus.WARN,
    LinkState.DOWN: DiagnosticStatus.ERROR,
}


def parameters() -> dict[str, Param]:
    """The node's parameters, their defaults from DriverConfig."""
    d = DriverConfig()
    return {
        'port': Param(d.port, 'serial device of the robot, e.g. /dev/rfcomm0'),
        'baud': Param(d.baud, 'serial rate: 115200 (Roomba 600, Create 2) or 57600',
                      choices=USABLE_BAUDS),
        'mode': Param(d.mode, "OI mode to drive in: 'safe' or 'full' (no safety)",
                      choices=MODES),
        'cmd_timeout_s': Param(d.cmd_timeout_s,
                               'stop the wheels when no command came for this long',
                               low=0.0, low_open=True),
        'link_timeout_s': Param(d.link_timeout_s,
                                'declare the link lost after this long without valid data',
                                low=0.0, low_open=True),
        'turn_mode': Param(d.turn_mode, "'direct': send the commanded wheel speeds; 'dither': "
                           'alternate them between wheel speed steps so their mean is right',
                           choices=TURN_MODES),
        'wheel_quantum_mm_s': Param(d.wheel_quantum_mm_s,
                                    "the wheel controller's speed step (turn_mode 'dither')",
                                    low=0.0, low_open=True, high=100.0),
        'stamped': Param(False, 'cmd_vel carries geometry_msgs/TwistStamped'),
        'publish_tf': Param(True, 'broadcast the odom -> base_footprint transform on /tf'),
        'odom_frame_id': Param('odom', 'frame of the odometry pose'),
        'base_frame_id': Param('base_footprint', 'frame of the robot body'),
    }


@dataclasses.dataclass(frozen=True)
class NodeConfig:
    """The node's parameters, read once at start-up."""

    driver: DriverConfig
    """Port, baud, mode, timeouts and turn mode of the serial driver."""
    stamped: bool = False
    """Take geometry_msgs/TwistStamped on cmd_vel instead of Twist."""
    publish_tf: bool = True
    """Broadcast odom -> base_footprint on /tf."""
    odom_frame_id: str = 'odom'
    """Frame of the odometry pose."""
    base_frame_id: str = 'base_footprint'
    """Frame of the robot body (child frame of the odometry)."""


class DriverNode(Node):
    """Drive a Roomba over serial from `cmd_vel` and publish what it senses."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('driver', **kwargs)
        values = declare_params(self, parameters())
        driver_keys = {f.name for f in dataclasses.fields(DriverConfig)}
        self.config = NodeConfig(
            driver=DriverConfig(**{k: v for k, v in values.items() if k in driver_keys}),
            **{k: v for k, v in values.items() if k in NodeConfig.__dataclass_fields__})
        self.driver = RoombaDriver(self.config.driver)
        self.odometry = WheelOdometry()
        self._flags: tuple[bool, bool, bool, bool] | None = None
        self._link = self.driver.link
        self._refusals_logged: set[str] = set()
        self.odom_pub = self.create_publisher(Odometry, 'odom', SENSOR_PUB_QOS)
        self.battery_pub = self.create_publisher(BatteryState, 'battery_state', SENSOR_PUB_QOS)
        self.docked_pub = self.create_publisher(Bool, 'docked', LATCHED_QOS)
        self.bumper_pub = self.create_publisher(Bool, 'hazard/bumper', LATCHED_QOS)
        self.cliff_pub = self.create_publisher(Bool, 'hazard/cliff', LATCHED_QOS)
        self.wheel_drop_pub = self.create_publisher(Bool, 'hazard/wheel_drop', LATCHED_QOS)
        # Absolute, as diagnostic_updater publishes it: the aggregator listens on /diagnostics.
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.tf = (TfSender(self, f'{self.config.odom_frame_id} -> '
                                  f'{self.config.base_frame_id}')
                   if self.config.publish_tf else None)
        if self.config.stamped:
            self.create_subscription(TwistStamped, 'cmd_vel', self._on_cmd_vel_stamped, 10)
        else:
            self.create_subscription(Twist, 'cmd_vel', self._on_cmd_vel, 10)
        # The serial link runs in wall-clock time whatever the ROS clock is (use_sim_time).
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(POLL_PERIOD_S, self._on_poll, clock=steady)
        self.create_timer(STATUS_PERIOD_S, self._on_status, clock=steady)
        d = self.config.driver
        self.get_logger().info(f'driving {d.port} at {d.baud} baud in {d.mode} mode, '
                               f'turn mode {d.turn_mode}')

    def _on_cmd_vel(self, msg: Twist) -> None:
        refusal = self.driver.command(msg.linear.x, msg.angular.z)
        if refusal is not None and refusal.kind not in self._refusals_logged:
            self._refusals_logged.add(refusal.kind)
            self.get_logger().warning(
                f'refused cmd_vel: {refusal.reason} (treated as no command; further refusals '
                'of this kind are counted on /diagnostics, not logged)')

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
        flags = (last.bumped, last.cliff, last.wheel_dropped, last.on_home_base)
        if flags != self._flags:
            self._publish_flags(flags)
        # Encoder counts are absolute, so the newest frame of the poll is all odometry needs;
        # its velocities take steady time, as the robot's frames come in wall-clock time.
        step = self.odometry.update(last.left_encoder, last.right_encoder, time.monotonic())
        stamp = self.get_clock().now().to_msg()
        self.odom_pub.publish(self._odometry_msg(step, stamp))
        if self.tf is not None:
            transform = odom_transform(step.pose)
            self.tf.send([transform_stamped(stamp, self.config.odom_frame_id,
                                            self.config.base_frame_id, *transform)])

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

    def _odometry_msg(self, step: OdometryStep, stamp: Any) -> Odometry:
        msg = Odometry()
        msg.header.stamp = stamp
        msg.header.frame_id = self.config.odom_frame_id
        msg.child_frame_id = self.config.base_frame_id
        msg.pose.pose.position.x = step.pose.x_m
        msg.pose.pose.position.y = step.pose.y_m
        q = msg.pose.pose.orientation
        q.x, q.y, q.z, q.w = quaternion_from_yaw(step.pose.theta_rad)
        msg.pose.covariance = covariance_6x6(step.pose_covariance)
        msg.twist.twist.linear.x = step.linear_m_s
        msg.twist.twist.angular.z = step.angular_rad_s
        twist_cov = [0.0] * 36
        twist_cov[0], twist_cov[35] = step.linear_variance, step.angular_variance
        for k in (1, 2, 3, 4):
            twist_cov[7 * k] = PLANAR_VARIANCE
        msg.twist.covariance = twist_cov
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
        msg = DiagnosticArray(status=[self._link_status(), self._battery_status(),
                                      self._safety_status(), self._mode_status()])
        msg.header.stamp = stamp
        return msg

    def _status(self, task: str, level: int, message: str,
                values: dict[str, str]) -> DiagnosticStatus:
        return DiagnosticStatus(
            level=level, name=f'{self.get_name()}: {task}', message=message,
            hardware_id=self.config.driver.port,
            values=[KeyValue(key=k, value=v) for k, v in values.items()])

    def _link_status(self) -> DiagnosticStatus:
        d = self.driver
        message = f'link {d.link.value}' + ('' if d.link is LinkState.UP else f': {d.reason}')
        return self._status('serial link', LINK_LEVEL[d.link], message, {
            'link': d.link.value,
            'baud': str(self.config.driver.baud),
            'frames': str(d.frames),
            'bad checksums': str(d.bad_checksums),
            'discarded bytes': str(d.discarded_bytes),
            'connections': str(d.connections),
        })

    def _battery_status(self) -> DiagnosticStatus:
        s = self.driver.sensors
        if s is None:
            return self._status('battery', DiagnosticStatus.STALE, 'no data (link not up)', {})
        fraction = s.charge_mah / s.capacity_mah if s.capacity_mah else 0.0
        state = CHARGING_WORDS.get(s.charging_state, f'charging state {s.charging_state}')
        if s.charging_state == 5:
            level, message = DiagnosticStatus.ERROR, 'charging fault'
        elif fraction < BATTERY_LOW:
            level, message = DiagnosticStatus.WARN, f'battery low ({fraction:.0%})'
        else:
            level, message = DiagnosticStatus.OK, f'{fraction:.0%}, {state}'
        return self._status('battery', level, message, {
            'voltage V': f'{s.voltage_mv / 1000.0:.3f}',
            'current A': f'{s.current_ma / 1000.0:.3f}',
            'charge mAh': str(s.charge_mah),
            'capacity mAh': str(s.capacity_mah),
            'charging state': state,
        })

    def _safety_status(self) -> DiagnosticStatus:
        d = self.driver
        s = d.sensors
        age = d.command_age_s()
        values = {
            'command age s': 'never' if age is None else f'{age:.3f}',
            'wheels mm/s (left, right)': 'unknown' if d.wheels is None else str(tuple(d.wheels)),
            'refused commands': ', '.join(f'{k} {n}' for k, n in sorted(d.refused.items()))
            or 'none',
        }
        if s is None:
            return self._status('safety', DiagnosticStatus.STALE, 'no data (link not up)',
                                values)
        values.update(bumper=str(s.bumped), cliff=str(s.cliff), wheel_drop=str(s.wheel_dropped))
        if s.cliff or s.wheel_dropped:
            level = DiagnosticStatus.ERROR
            message = 'cliff' if s.cliff else 'wheel drop'
        elif s.bumped:
            level, message = DiagnosticStatus.WARN, 'bumper pressed'
        else:
            level, message = DiagnosticStatus.OK, 'no hazard'
        return self._status('safety', level, message, values)

    def _mode_status(self) -> DiagnosticStatus:
        s = self.driver.sensors
        wanted = self.config.driver.mode
        values = {'requested mode': wanted, 'turn mode': self.config.driver.turn_mode}
        if s is None:
            return self._status('mode', DiagnosticStatus.STALE, 'unknown (link not up)', values)
        mode = OI_MODES.get(s.oi_mode, f'mode {s.oi_mode}')
        values['oi mode'] = mode
        if mode == wanted:
            level, message = DiagnosticStatus.OK, mode
        elif mode == 'passive' and s.on_home_base:
            level, message = DiagnosticStatus.OK, 'passive on the Home Base (charging)'
        else:
            level, message = DiagnosticStatus.WARN, f'{mode}, not {wanted}'
        return self._status('mode', level, message, values)

    def on_exit(self) -> None:
        """Leave the robot stopped and in Passive (run_node calls it on every way out)."""
        self.driver.shutdown()


def main(args: list[str] | None = None) -> None:
    """Run driver_node; a bad parameter is one FATAL line and exit code 2."""
    run_node(DriverNode, args, name='driver')
