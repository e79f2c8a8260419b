"""driver_node as a real process, driving the virtual Roomba over a real pty with pyserial."""

from __future__ import annotations

import math
import pathlib
import signal
import time
from typing import Any, Callable, Iterator

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from dock_ros.qos import LATCHED_QOS
from dock_sim.virtual_roomba import PASSIVE, SAFE, VirtualRoomba
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
import pytest
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Bool

from graph_harness import Graph

try:
    from tf2_msgs.msg import TFMessage
except ImportError:
    TFMessage = None

TF_MISSING = 'TF odom -> base_footprint is not broadcast: neither tf2_ros nor tf2_msgs'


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


def statuses(msg: DiagnosticArray) -> dict[str, DiagnosticStatus]:
    """The driver's statuses by concern: 'serial link', 'battery', 'safety', 'mode'."""
    return {status.name.split(': ', 1)[1]: status for status in msg.status}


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
    battery = graph.subscribe('battery_state', BatteryState)
    diagnostics = graph.subscribe('/diagnostics', DiagnosticArray)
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
    link = statuses(diagnostics[-1])['serial link']
    values = {kv.key: kv.value for kv in link.values}
    assert link.level == DiagnosticStatus.OK
    assert values['link'] == 'up' and int(values['discarded bytes']) > 100


def test_pty_closing_and_coming_back_is_recovered(graph: Graph, robot: VirtualRoomba) -> None:
    """Link loss is reported within 1 s; when the port returns the robot waits for new commands."""
    start_driver(graph, robot, cmd_timeout_s=5)
    diagnostics = graph.subscribe('/diagnostics', DiagnosticArray)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (100, 100))
    robot.close_port()
    lost = time.monotonic()

    def links() -> list[DiagnosticStatus]:
        return [statuses(d)['serial link'] for d in diagnostics]

    def level_is(level: int) -> bool:
        return any(link.level == level for link in links())

    graph.spin_until(lambda: level_is(DiagnosticStatus.ERROR), 2.0, 'link loss reported')
    assert time.monotonic() - lost < 1.0
    assert 'read failed' in [link for link in links()
                             if link.level == DiagnosticStatus.ERROR][0].message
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
    bumper = graph.subscribe('hazard/bumper', Bool, LATCHED_QOS)
    docked = graph.subscribe('docked', Bool, LATCHED_QOS)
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


@pytest.mark.parametrize('param, value, allowed', [
    ('baud', 12345, 'one of 28800, 38400, 57600, 115200'),
    ('mode', 'bogus', "one of 'safe', 'full'"),
    ('cmd_timeout_s', 0.0, 'a finite number > 0'),
    ('turn_mode', 'smooth', "one of 'direct', 'dither'"),
])
def test_a_bad_parameter_is_one_fatal_line_and_exit_2(graph: Graph, robot: VirtualRoomba,
                                                      param: str, value: Any,
                                                      allowed: str) -> None:
    """A bad value names the parameter, the value and what is allowed; no traceback, exit 2."""
    process = graph.start('roomba_driver', 'driver_node',
                          params={'port': robot.port, param: value})
    assert process.wait(timeout=20.0) == 2, process.log()
    log = process.log()
    assert f'cannot start: parameter {param}: got {value!r}; allowed: {allowed}' in log
    assert 'Traceback' not in log and robot.commands() == []


def test_non_finite_and_huge_commands_are_refused_not_fatal(graph: Graph,
                                                            robot: VirtualRoomba) -> None:
    """NaN, inf and 1e308 twists: warned once per kind, counted, no motion; the node lives on."""
    process = start_driver(graph, robot)
    diagnostics = graph.subscribe('/diagnostics', DiagnosticArray)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (100, 100))
    for _ in range(3):
        for bad in (twist(math.nan, 0.0), twist(0.1, math.inf), twist(1e308, 0.0)):
            pub.publish(bad)
            graph.spin_for(0.05)
    graph.spin_until(lambda: robot.wheels == (0, 0), 2.0, 'the watchdog stop')

    def refused() -> str:
        safety = statuses(diagnostics[-1])['safety'] if diagnostics else None
        return '' if safety is None else {kv.key: kv.value for kv in safety.values}.get(
            'refused commands', '')

    graph.spin_until(lambda: refused() == 'not_finite 6, speed 3', 3.0,
                     'the refusals counted on /diagnostics')
    log = process.log()
    assert log.count('refused cmd_vel') == 2
    assert 'refused cmd_vel: command (nan, 0.0) is not finite' in log
    assert 'refused cmd_vel: speed 1e+308 m/s exceeds 0.5 m/s' in log
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (100, 100))
    assert process.poll() is None


def test_reverse_drives_backwards_through_drive_direct(graph: Graph,
                                                       robot: VirtualRoomba) -> None:
    """-0.1 m/s at -5 deg/s: Drive Direct -110 right, -90 left; the robot and odom go back."""
    start_driver(graph, robot)
    odom = graph.subscribe('odom', Odometry)
    pub = graph.publisher('cmd_vel', Twist)
    graph.spin_until(lambda: odom, 5.0, 'first odom')
    x0, heading0 = robot.pose[0], yaw(odom[-1])
    command = twist(-0.1, -math.radians(5.0))
    drive_until(graph, pub, command, lambda: robot.wheels == (-90, -110))
    assert bytes([145, 0xFF, 0x92, 0xFF, 0xA6]) in robot.commands()
    drive_until(graph, pub, command, lambda: odom[-1].pose.pose.position.x < -0.05)
    assert robot.pose[0] < x0 - 0.05
    assert odom[-1].twist.twist.linear.x == pytest.approx(-0.1, abs=0.02)
    assert odom[-1].twist.twist.angular.z == pytest.approx(-math.radians(5.0), abs=0.03)
    assert yaw(odom[-1]) < heading0 and robot.pose[2] < 0.0


def test_odometry_covariance_grows_as_the_robot_drives(graph: Graph,
                                                       robot: VirtualRoomba) -> None:
    """Pose covariance is zero at the start, positive and growing along x, y and yaw after."""
    start_driver(graph, robot)
    odom = graph.subscribe('odom', Odometry)
    pub = graph.publisher('cmd_vel', Twist)
    graph.spin_until(lambda: odom, 5.0, 'first odom')
    assert odom[0].pose.covariance[0] == 0.0
    drive_until(graph, pub, twist(0.2, 0.3), lambda: odom[-1].pose.pose.position.x > 0.05)
    early = list(odom[-1].pose.covariance)
    drive_until(graph, pub, twist(0.2, 0.3), lambda: odom[-1].pose.pose.position.x > 0.15)
    late = list(odom[-1].pose.covariance)
    for i in (0, 7, 35):
        assert 0.0 < early[i] < late[i]
    assert late[1] == pytest.approx(late[6])
    assert 0.0 < odom[-1].twist.covariance[0] < 1e-3
    assert 0.0 < odom[-1].twist.covariance[35] < 1e-1


def test_tf_is_broadcast_or_its_absence_said_once(graph: Graph, robot: VirtualRoomba) -> None:
    """With tf2_msgs installed /tf carries odom -> base_footprint; without, one warning says so."""
    process = start_driver(graph, robot)
    odom = graph.subscribe('odom', Odometry)
    pub = graph.publisher('cmd_vel', Twist)
    transforms = graph.subscribe('/tf', TFMessage, 100) if TFMessage is not None else None
    drive_until(graph, pub, twist(0.2, 0.5), lambda: odom and odom[-1].pose.pose.position.x > 0.05)
    if transforms is None:
        graph.spin_for(0.5)
        assert process.log().count(TF_MISSING) == 1
        return
    graph.spin_until(lambda: transforms, 5.0, 'a transform on /tf')
    t = transforms[-1].transforms[0]
    assert (t.header.frame_id, t.child_frame_id) == ('odom', 'base_footprint')
    assert t.transform.translation.x > 0.05 and t.transform.rotation.z > 0.0


def test_publish_tf_false_sends_no_tf(graph: Graph, robot: VirtualRoomba) -> None:
    """publish_tf:=false: no TF publisher, and no word about a missing tf2."""
    process = start_driver(graph, robot, publish_tf=False)
    graph.collect('odom', Odometry, 5)
    assert graph.node.count_publishers('/tf') == 0
    assert TF_MISSING not in process.log()


def test_the_poll_runs_on_a_steady_clock_under_sim_time(graph: Graph,
                                                        robot: VirtualRoomba) -> None:
    """use_sim_time with no /clock at all: the driver still drives, streams and times out."""
    start_driver(graph, robot, use_sim_time=True)
    odom = graph.subscribe('odom', Odometry)
    pub = graph.publisher('cmd_vel', Twist)
    drive_until(graph, pub, twist(0.1, 0.0), lambda: robot.wheels == (100, 100))
    graph.spin_until(lambda: len(odom) > 20, 3.0, 'odom on the steady poll')
    pub.publish(twist(0.1, 0.0))
    graph.spin_until(lambda: robot.wheels == (0, 0), 2.0, 'the watchdog stop')


def test_diagnostics_have_one_status_per_concern(graph: Graph, robot: VirtualRoomba) -> None:
    """/diagnostics carries link, battery, safety and mode; a cliff makes safety an ERROR."""
    start_driver(graph, robot)
    diagnostics = graph.subscribe('/diagnostics', DiagnosticArray)
    cliff = graph.subscribe('hazard/cliff', Bool, LATCHED_QOS)
    graph.spin_until(lambda: diagnostics and statuses(diagnostics[-1])['mode'].message
                     == 'safe', 5.0, 'diagnostics with the robot in Safe')
    by_name = statuses(diagnostics[-1])
    assert sorted(by_name) == ['battery', 'mode', 'safety', 'serial link']
    assert all(s.level == DiagnosticStatus.OK for s in by_name.values())
    assert all(s.name.startswith('driver: ') and s.hardware_id == robot.port
               for s in by_name.values())
    assert '%' in by_name['battery'].message
    robot.world.cliff_left = True
    graph.spin_until(lambda: cliff and cliff[-1].data, 3.0, 'hazard/cliff true')
    graph.spin_until(lambda: statuses(diagnostics[-1])['safety'].level
                     == DiagnosticStatus.ERROR, 3.0, 'safety ERROR')
    by_name = statuses(diagnostics[-1])
    assert by_name['safety'].message == 'cliff'
    assert by_name['mode'].level == DiagnosticStatus.WARN
    robot.world.cliff_left = False
    graph.spin_until(lambda: not cliff[-1].data, 3.0, 'hazard/cliff false')


def test_the_wall_bump_is_reported_and_stops_the_wheels_in_one_frame(
        graph: Graph, tmp_path: pathlib.Path) -> None:
    """Into the virtual Roomba's wall 3 times: hazard/bumper, the wheels 0 by the next frame.

    The driver sends the stop in the poll that reads the bumped frame
    (test_driver_on_virtual_roomba.py proves it without timing); here the stop, through a real
    process, reaches the robot before it streams its next frame in the median of three bumps
    and never more than two frames late (a machine that starves the driver for over 15 ms makes
    single bumps late).
    """
    with VirtualRoomba(tmp_path / 'walled', wall_x_m=0.0) as roomba:
        roomba.set_pose(0.25, 0.0, math.pi)
        start_driver(graph, roomba)
        bumper = graph.subscribe('hazard/bumper', Bool, LATCHED_QOS)
        pub = graph.publisher('cmd_vel', Twist)
        frames_late = []
        for _ in range(3):
            drive_until(graph, pub, twist(0.15, 0.0), lambda: roomba.wheels == (150, 150))
            drive_until(graph, pub, twist(0.15, 0.0), lambda: roomba.touching_wall
                        and roomba.wheels == (0, 0) and bumper and bumper[-1].data)
            stop, bump = roomba.wheels_changed, roomba.bump_reported
            assert stop.time_s >= bump.time_s
            frames_late.append(stop.frames - bump.frames)
            assert roomba.pose[0] == pytest.approx(0.17, abs=0.002)
            for _ in range(4):
                pub.publish(twist(0.15, 0.0))
                graph.spin_for(0.05)
            assert roomba.wheels == (0, 0)
            drive_until(graph, pub, twist(-0.15, 0.0), lambda: roomba.pose[0] > 0.2
                        and bumper[-1].data is False)
        assert sorted(frames_late)[1] == 0 and max(frames_late) <= 2, frames_late
