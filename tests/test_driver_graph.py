"""driver_node as a real process, driving the virtual Roomba over a real pty with pyserial."""

from __future__ import annotations

import math
import pathlib
import signal
import time
from typing import Any, Callable, Iterator

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from dock_sim.virtual_roomba import PASSIVE, SAFE, VirtualRoomba
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
import pytest
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Bool

from graph_harness import Graph


@pytest.fixture
def robot(tmp_path: pathlib.Path) -> Iterator[VirtualRoomba]:
    """A virtual Roomba in this process, its port a symlink like /dev/rfcomm0."""
    with VirtualRoomba(tmp_path / 'rfcomm0') as roomba:
        yield roomba


def start_driver(graph: Graph, robot: VirtualRoomba, **params: Any) -> Any:
    """Start driver_node on the robot's port and wait until it drives the robot in Safe."""
    process = graph.start('roomba_driver', 'driver_node',
                          params={'port': robot.port, 'cmd_timeout_s': 0.3, **params})
    graph.spin_until(lambda: robot.mode == SAFE, 15.0, 'the driver putting the robot in Safe')
    return process


def twist(linear: float, angular: float) -> Twist:
    msg = Twist()
    msg.linear.x, msg.angular.z = linear, angular
    return msg


def drive_until(graph: Graph, pub: Any, msg: Any, condition: Callable[[], bool],
                timeout_s: float = 5.0, what: str = 'condition') -> None:
    """Publish msg at 20 Hz while spinning the probe, until condition() holds."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f'{what} not met within {timeout_s} s\n{graph.logs()}')
        pub.publish(msg)
        graph.spin_for(0.05)


def yaw(msg: Odometry) -> float:
    q = msg.pose.pose.orientation
    return 2.0 * math.atan2(q.z, q.w)


def test_commands_reach_the_wheels_with_rep103_signs(graph: Graph,
                                                      robot: VirtualRoomba) -> None:
    """Forward moves both wheels and odom x; a positive angular z turns left in wheels and odom."""
    start_driver(graph, robot)
    odom = graph.subscribe('odom', Odometry)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.2, 0.0), lambda: robot.wheels == (200, 200))
    drive_until(graph, pub, twist(0.2, 0.0), lambda: odom and odom[-1].pose.pose.position.x > 0.05)
    assert odom[-1].twist.twist.linear.x == pytest.approx(0.2, abs=0.05)
    heading = yaw(odom[-1])
    drive_until(graph, pub, twist(0.0, 1.0), lambda: robot.wheels == (-118, 118))
    drive_until(graph, pub, twist(0.0, 1.0), lambda: yaw(odom[-1]) > heading + 0.3)
    assert robot.pose[2] > 0.3
    assert odom[-1].header.frame_id == 'odom' and odom[-1].child_frame_id == 'base_footprint'


def test_stamped_commands(graph: Graph, robot: VirtualRoomba) -> None:
    """With stamped:=true, TwistStamped on cmd_vel drives the wheels."""
    start_driver(graph, robot, stamped=True)
    pub = graph.publisher('cmd_vel', TwistStamped)
    msg = TwistStamped()
    msg.twist = twist(-0.1, 0.0)
    drive_until(graph, pub, msg, lambda: robot.wheels == (-100, -100))


def test_watchdog_stops_the_wheels(graph: Graph, robot: VirtualRoomba) -> None:
    """When commands stop, the wheels stop within cmd_timeout_s (0.3 s) plus a poll."""
    start_driver(graph, robot)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.15, 0.0), lambda: robot.wheels == (150, 150))
    pub.publish(twist(0.15, 0.0))
    last = time.monotonic()
    graph.spin_until(lambda: robot.wheels == (0, 0), 2.0, 'the watchdog stopping the wheels')
    assert time.monotonic() - last < 0.6
    assert robot.mode == SAFE


def test_garbage_and_cut_frames_are_survived(graph: Graph, robot: VirtualRoomba) -> None:
    """Through garbage and cut frames, odom and battery keep coming and the link stays up."""
    start_driver(graph, robot)
    odom = graph.subscribe('odom', Odometry)
    battery = graph.subscribe('battery', BatteryState)
    diagnostics = graph.subscribe('diagnostics', DiagnosticArray)
    graph.spin_until(lambda: odom, 10.0, 'first odom')
    odom.clear()
    battery.clear()
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        robot.inject_garbage(bytes([19, 34, 7, 0, 255, 19, 19]))
        robot.cut_next_frame()
        graph.spin_for(0.03)
    assert len(odom) >= 30
    assert battery and 10.0 < battery[-1].voltage < 20.0
    assert 0.0 < battery[-1].percentage <= 1.0
    graph.spin_until(lambda: diagnostics and diagnostics[-1].status, 3.0, 'diagnostics')
    values = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
    assert diagnostics[-1].status[0].level == DiagnosticStatus.OK
    assert values['link'] == 'up' and int(values['discarded bytes']) > 100


def test_pty_closing_and_coming_back_is_recovered(graph: Graph, robot: VirtualRoomba) -> None:
    """Link loss is reported within 1 s; when the port returns the robot waits for new commands."""
    start_driver(graph, robot, cmd_timeout_s=5)
    diagnostics = graph.subscribe('diagnostics', DiagnosticArray)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (100, 100))
    robot.close_port()
    lost = time.monotonic()

    def level_is(level: int) -> bool:
        return any(d.status[0].level == level for d in diagnostics)

    graph.spin_until(lambda: level_is(DiagnosticStatus.ERROR), 2.0, 'link loss reported')
    assert time.monotonic() - lost < 1.0
    assert 'read failed' in [d for d in diagnostics
                             if d.status[0].level == DiagnosticStatus.ERROR][0].status[0].message
    graph.spin_for(0.5)
    diagnostics.clear()
    robot.reopen_port()
    graph.spin_until(lambda: level_is(DiagnosticStatus.OK), 5.0, 'link up again')
    assert robot.mode == SAFE and robot.wheels == (0, 0)
    graph.spin_for(0.2)
    assert robot.wheels == (0, 0)
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (100, 100))


def test_docked_and_hazards_are_published(graph: Graph, robot: VirtualRoomba) -> None:
    """Bumper and Home Base show on their topics; a bump stops forward driving."""
    start_driver(graph, robot)
    bumper = graph.subscribe('bumper', Bool)
    docked = graph.subscribe('docked', Bool)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (100, 100))
    robot.world.bump_right = True
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (0, 0) and bumper
                and bumper[-1].data)
    robot.world.bump_right = False
    robot.world.on_home_base = True
    graph.spin_until(lambda: docked and docked[-1].data, 3.0, 'docked')
    assert robot.mode == PASSIVE


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_shutdown_leaves_the_robot_stopped_in_passive(graph: Graph, robot: VirtualRoomba,
                                                       sig: int) -> None:
    """Ctrl-C or SIGTERM while driving: clean exit, wheels stopped, robot in Passive."""
    process = start_driver(graph, robot, cmd_timeout_s=5.0)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.2, 0.0), lambda: robot.wheels == (200, 200))
    process.signal(sig)
    assert process.wait(timeout=10.0) == 0, process.log()
    assert robot.wheels == (0, 0) and robot.mode == PASSIVE
    assert robot.commands()[-1] == b'\x80'
