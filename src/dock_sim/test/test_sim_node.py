"""sim_node in-process: parameters refused by name, reset modes, odometry, the solid wall."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from typing import Any, Callable, Iterator

import numpy as np
import pytest
import rclpy
from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.params import ParamError
from dock_ros.qos import LATCHED_QOS, TRIAL_QOS
from geometry_msgs.msg import Twist, Vector3
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import Bool

from dock_sim.bringup import next_domain_id
from dock_sim.sim_node import SimNode

FAST = {'real_time_factor': 20.0, 'noise_std': 0.0, 'seed': 3}


class Rig:
    """sim_node and a probe node on one executor in a context of their own."""

    def __init__(self, context: Context) -> None:
        self.context = context
        self.probe = Node('probe', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.probe)

    def sim(self, **params: Any) -> SimNode:
        overrides = [Parameter(k, value=v) for k, v in {**FAST, **params}.items()]
        node = SimNode(context=self.context, parameter_overrides=overrides)
        self.executor.add_node(node)
        return node

    def listen(self, topic: str, msg_type: Any, qos: Any = 10) -> list:
        box: list = []
        self.probe.create_subscription(msg_type, topic, box.append, qos)
        return box

    def spin_until(self, condition: Callable[[], bool], timeout_s: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
        return condition()

    def spin_sim_s(self, sim: SimNode, seconds: float, publish: Callable[[], None] = None,
                   period_s: float = 0.1) -> None:
        """Spin until the sim's clock advanced by seconds, calling publish every period_s."""
        end = sim._now_s() + seconds
        next_t = sim._now_s()
        while sim._now_s() < end:
            if publish is not None and sim._now_s() >= next_t:
                publish()
                next_t += period_s
            self.executor.spin_once(timeout_sec=0.01)


@pytest.fixture
def rig() -> Iterator[Rig]:
    """A fresh context in a ROS domain of its own, with a probe; all destroyed afterwards.

    A domain of its own: commands other tests or programs on this machine publish in the
    default domain never reach this sim.
    """
    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id())
    r = Rig(context)
    try:
        yield r
    finally:
        for node in list(r.executor.get_nodes()):
            node.destroy_node()
        r.executor.shutdown()
        rclpy.try_shutdown(context=context)


def test_an_integer_real_time_factor_is_accepted(rig: Rig) -> None:
    """real_time_factor:=3 is taken as 3.0 (the one typing policy)."""
    assert rig.sim(real_time_factor=3).params.real_time_factor == 3.0


@pytest.mark.parametrize('name, value, allowed', [
    ('real_time_factor', math.nan, 'finite'), ('real_time_factor', -1.0, '> 0'),
    ('cmd_timeout_s', 0.0, '> 0'), ('cmd_timeout_s', -1.0, '> 0'),
    ('camera_rate_hz', 0.0, '> 0'), ('physics_period_s', 0.0, '>= 0.001'),
    ('real_time_factor', 1e6, '<= 100'), ('physics_period_s', 1e-9, '>= 0.001'),
    ('seed', -1, '>= 0'), ('square_size_m', 0.0, '> 0'), ('noise_std', -1.0, '>= 0'),
    ('blur_sigma', -1.0, '>= 0 <= 20'),
    ('reset', 'carry', "'teleport', 'drive'"), ('camera', 'pinhole', "'fisheye', 'webcam'"),
    ('robot', 'bogus', "'kinematic', 'serial'"),
    ('serial_link', '/nonexistent/dir/rfcomm0', 'existing folder'),
])
def test_bad_parameters_are_refused_by_name(rig: Rig, name: str, value: Any,
                                            allowed: str) -> None:
    """A bad value raises ParamError naming the parameter, the value and what is allowed."""
    extra = {'robot': 'serial'} if name == 'serial_link' else {}
    with pytest.raises(ParamError, match=f'parameter {name}:') as error:
        rig.sim(**{name: value}, **extra)
    assert allowed in str(error.value)


def test_a_bad_parameter_is_one_fatal_line_and_exit_2() -> None:
    """Run as a program, sim_node refuses a NaN real_time_factor with exit code 2."""
    result = subprocess.run(
        [sys.executable, '-m', 'dock_sim.sim_node', '--ros-args', '-p',
         'real_time_factor:=.nan'], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert 'cannot start: parameter real_time_factor' in result.stderr
    assert 'Traceback' not in result.stderr


def _end_trial(rig: Rig, trial: int, outcome: int) -> None:
    pub = rig.probe.create_publisher(TrialEvent, 'dock/trial', TRIAL_QOS)
    pub.publish(TrialEvent(trial=trial, outcome=outcome))


def test_teleport_moves_the_robot_and_drive_never_does(rig: Rig) -> None:
    """A trial end teleports with reset:=teleport; with reset:=drive the pose stays."""
    teleport = rig.sim()
    drive = rig.sim(reset='drive', seed=4)
    drive_before = drive.robot.pose.copy()
    teleport_before = teleport.robot.pose.copy()
    _end_trial(rig, 1, TrialEvent.OUTCOME_DOCKED)
    assert rig.spin_until(lambda: not np.array_equal(teleport.robot.pose, teleport_before))
    rig.spin_sim_s(drive, 1.0)
    np.testing.assert_array_equal(drive.robot.pose, drive_before)


def test_drive_logs_where_each_trial_starts_and_ends_off_the_wall_normal(
        rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """reset:=drive: the true state and position angle, which the robot itself cannot see."""
    sim = rig.sim(reset='drive', seed=4)
    infos = _logged(sim, 'info', monkeypatch)
    sim.robot.pose = np.array([1.0, -1.0, 0.75 * math.pi])  # 45 deg to the right, facing it
    _end_trial(rig, 3, TrialEvent.OUTCOME_STARTED)
    _end_trial(rig, 3, TrialEvent.OUTCOME_MISSED)
    assert rig.spin_until(lambda: len(infos) >= 2)
    where = "alpha 0.0 deg, distance 1.41 m, -45 deg off the wall's normal"
    assert infos[:2] == [f'trial 3 started at {where}',
                         f'trial 3 ended (missed) at {where}; reset:=drive: the robot stays '
                         'there'], infos


def _logged(node: Node, level: str, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The texts a node logs at one level from now on."""
    emitted: list[str] = []
    monkeypatch.setattr(node.get_logger(), level, lambda text, **kw: emitted.append(text))
    return emitted


@pytest.mark.parametrize('outcome', [99, 255])
def test_unknown_outcomes_are_skipped(rig: Rig, outcome: int,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """An outcome TrialEvent does not define: warned, naming it; no reset, the node goes on."""
    sim = rig.sim()
    warnings = _logged(sim, 'warning', monkeypatch)
    before = sim.robot.pose.copy()
    _end_trial(rig, 7, outcome)
    rig.spin_sim_s(sim, 1.0)
    np.testing.assert_array_equal(sim.robot.pose, before)
    assert warnings == [f'ignoring dock/trial event of trial 7: unknown outcome {outcome} '
                        '(known: [0, 1, 2, 3, 4, 5, 6])']
    _end_trial(rig, 8, TrialEvent.OUTCOME_TIMED_OUT)
    assert rig.spin_until(lambda: not np.array_equal(sim.robot.pose, before))


@pytest.mark.parametrize('trial', [0, 2**32 - 1])
def test_trial_numbers_at_the_limits_of_uint32_end_a_trial(
        rig: Rig, trial: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Trial 0 and trial 2^32-1 are trial numbers like any: the end resets the robot, logged."""
    sim = rig.sim()
    infos = _logged(sim, 'info', monkeypatch)
    before = sim.robot.pose.copy()
    _end_trial(rig, trial, TrialEvent.OUTCOME_DOCKED)
    assert rig.spin_until(lambda: not np.array_equal(sim.robot.pose, before))
    assert any(text.startswith(f'trial {trial} ended (docked); new start') for text in infos)


def test_a_burst_of_trial_events_resets_and_the_sim_goes_on(
        rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """200 trial ends at once: each one delivered resets the robot; the clock goes on.

    dock/trial keeps the newest 10 events (TRIAL_QOS), so a burst larger than that reaches
    the sim in part: at least the last one, never more than were sent. Afterwards a command
    still drives the robot.
    """
    sim = rig.sim()
    infos = _logged(sim, 'info', monkeypatch)
    pub = rig.probe.create_publisher(TrialEvent, 'dock/trial', TRIAL_QOS)
    assert rig.spin_until(lambda: pub.get_subscription_count() > 0)
    for trial in range(1, 201):
        pub.publish(TrialEvent(trial=trial, outcome=TrialEvent.OUTCOME_DOCKED))
    assert rig.spin_until(lambda: any(t.startswith('trial 200 ended') for t in infos))
    resets = [t for t in infos if ' ended (docked); new start' in t]
    assert 1 <= len(resets) <= 200
    rig.spin_sim_s(sim, 0.5)
    start = sim.robot.pose.copy()
    cmd = rig.probe.create_publisher(Twist, 'cmd_vel', 10)
    rig.spin_sim_s(sim, 1.0, lambda: cmd.publish(Twist(linear=Vector3(x=0.1))))
    assert math.dist(sim.robot.pose[:2], start[:2]) > 0.05


FLOOD = """
import math, sys, time
import rclpy
from geometry_msgs.msg import Twist, Vector3
rclpy.init(domain_id=int(sys.argv[1]))
node = rclpy.create_node('flood')
pub = node.create_publisher(Twist, 'cmd_vel', 10)
deadline = time.monotonic() + 20.0
while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
    time.sleep(0.01)
kinds = [Twist(linear=Vector3(x=math.nan)), Twist(linear=Vector3(x=math.inf)),
         Twist(linear=Vector3(x=5.0)), Twist(angular=Vector3(z=-math.inf)),
         Twist(angular=Vector3(z=50.0)), Twist(linear=Vector3(x=0.2))]
sent, end = 0, time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    pub.publish(kinds[sent % len(kinds)])
    sent += 1
print(sent)
"""
"""A process that floods cmd_vel as fast as it can: every kind of bad command, and valid ones."""


def test_a_cmd_vel_flood_is_gated_and_the_sim_keeps_time(
        rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """Another process floods cmd_vel for 3 s: valid, NaN, inf, too fast, turning too fast.

    Each bad kind is refused and logged once; the valid ones drive; the clock goes on; when
    the flood stops the robot stops within cmd_timeout_s.
    """
    sim = rig.sim(real_time_factor=2.0)
    warnings = _logged(sim, 'warning', monkeypatch)
    start = sim.robot.pose.copy()
    flood = subprocess.Popen([sys.executable, '-c', FLOOD, str(rig.context.get_domain_id()),
                              '3.0'], stdout=subprocess.PIPE, text=True)
    try:
        assert rig.spin_until(lambda: len(warnings) == 3, timeout_s=30.0), warnings
        sim_start = sim._now_s()
        assert rig.spin_until(lambda: flood.poll() is not None, timeout_s=30.0)
        sent = int(flood.stdout.read())
    finally:
        flood.kill()
        flood.wait()
    assert sent > 3000, sent
    assert sim._now_s() - sim_start > 1.0, 'the clock went on through the flood'
    assert math.dist(sim.robot.pose[:2], start[:2]) > 0.1, 'the valid commands drove'
    for kind in ('is not finite', 'speed 5.000 m/s exceeds 0.5 m/s',
                 'turn rate 50.000 rad/s exceeds 4.25 rad/s'):
        assert sum(kind in w for w in warnings) == 1, (kind, warnings)
    assert all(w.endswith('treated as no command (logged once per kind)') for w in warnings)
    rig.spin_sim_s(sim, sim.params.cmd_timeout_s + 0.2)
    stopped = sim.robot.pose.copy()
    rig.spin_sim_s(sim, 0.5)
    np.testing.assert_array_equal(sim.robot.pose, stopped)


def test_odometry_follows_the_wheels_backwards_too_and_ignores_teleports(rig: Rig) -> None:
    """Odometry (frame odom, child base_footprint) starts at zero, follows a reverse drive.

    The command is kept for cmd_timeout_s after the last one: about 0.14 m in all. A teleport
    does not move odometry.
    """
    sim = rig.sim(seed=5)
    odom = rig.listen('odom', Odometry)
    cmd = rig.probe.create_publisher(Twist, 'cmd_vel', 10)
    assert rig.spin_until(lambda: odom)
    assert odom[0].header.frame_id == 'odom' and odom[0].child_frame_id == 'base_footprint'
    assert odom[0].pose.pose.position.x == 0.0 and odom[0].pose.covariance[0] > 0
    _, start_distance = sim.robot.state()
    rig.spin_sim_s(sim, 1.0, lambda: cmd.publish(Twist(linear=Vector3(x=-0.1))))
    rig.spin_sim_s(sim, 1.0)
    x = odom[-1].pose.pose.position.x
    assert -0.17 < x < -0.11
    assert sim.robot.state()[1] - start_distance == pytest.approx(-x, abs=0.02)
    _end_trial(rig, 1, TrialEvent.OUTCOME_DOCKED)
    rig.spin_sim_s(sim, 0.5)
    assert odom[-1].pose.pose.position.x == pytest.approx(x)


def test_the_wall_is_solid_with_reset_drive(rig: Rig) -> None:
    """reset:=drive: driving into the wall stops the body there; hazard/bumper turns true.

    Forward commands are then ignored until a reverse one, which clears the bumper.
    """
    sim = rig.sim(reset='drive', real_time_factor=40.0)
    bumper = rig.listen('hazard/bumper', Bool, LATCHED_QOS)
    truth = rig.listen('sim/ground_truth', DockObservation)
    assert rig.spin_until(lambda: bumper and truth)
    assert bumper[-1].data is False
    sim.robot.reset(np.array([0.4, 0.3, math.pi]))
    cmd = rig.probe.create_publisher(Twist, 'cmd_vel', 10)
    forward = Twist(linear=Vector3(x=0.3))
    rig.spin_sim_s(sim, 2.0, lambda: cmd.publish(forward))
    assert rig.spin_until(lambda: bumper[-1].data is True)
    assert sim.robot.pose[0] == pytest.approx(sim.robot.body_radius_m, abs=1e-6)
    stalled = sim.robot.pose.copy()
    rig.spin_sim_s(sim, 1.0, lambda: cmd.publish(forward))
    np.testing.assert_array_equal(sim.robot.pose, stalled)
    rig.spin_sim_s(sim, 1.0, lambda: cmd.publish(Twist(linear=Vector3(x=-0.1))))
    assert rig.spin_until(lambda: bumper[-1].data is False)
    assert sim.robot.pose[0] > sim.robot.body_radius_m + 0.05


def test_teleport_mode_has_no_bumper_and_no_wall(rig: Rig) -> None:
    """reset:=teleport keeps today's world: the wall is scenery, no hazard topic."""
    sim = rig.sim()
    assert not sim.robot.wall
    assert not rig.probe.get_publishers_info_by_topic('/hazard/bumper')


def test_webcam_camera_info_is_plumb_bob(rig: Rig) -> None:
    """camera:=webcam publishes the webcam's plumb_bob camera_info."""
    rig.sim(camera='webcam')
    info = rig.listen('camera/camera_info', CameraInfo)
    assert rig.spin_until(lambda: info)
    assert info[0].distortion_model == 'plumb_bob' and len(info[0].d) == 5
    assert info[0].k[0] == pytest.approx(502.0)


@pytest.mark.parametrize('reset, wall', [('drive', 0.0), ('teleport', None)])
def test_serial_robot_gets_the_wall_with_reset_drive(rig: Rig, tmp_path, reset: str,
                                                     wall: float | None) -> None:
    """robot:=serial: the virtual Roomba's wall is the square's (x = 0) with reset:=drive."""
    sim = rig.sim(robot='serial', serial_link=str(tmp_path / 'rfcomm0'), reset=reset,
                  real_time_factor=1.0)
    assert sim.roomba.wall_x_m == wall
    assert sim._odom_pub is None and sim._bumper_pub is None
