"""sim_node in its own process: images, camera info, clock, and REP-103 turning."""

from __future__ import annotations

import math

from dock_interfaces.msg import TrialEvent
from dock_ros.qos import LATCHED_QOS, TRIAL_QOS
from geometry_msgs.msg import Twist, Vector3
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Bool

from graph_harness import Graph
from sim_helpers import latest_truth, start_with_square_on_the_left

SIM_PARAMS = {'real_time_factor': 2.0, 'camera_rate_hz': 10.0, 'seed': 4}


def test_sim_publishes_camera_and_clock(graph: Graph) -> None:
    """Frames are 640x480 bgr8 with fisheye camera info, and /clock advances."""
    graph.start('dock_sim', 'sim_node', params=SIM_PARAMS)
    graph.wait_for_topics(['camera/image_raw', 'camera/camera_info', 'sim/ground_truth',
                           '/clock'])
    frames = graph.collect('camera/image_raw', Image, 3)
    assert all((f.width, f.height, f.encoding) == (640, 480, 'bgr8') for f in frames)
    assert all(len(f.data) == f.step * f.height for f in frames)
    info = graph.collect('camera/camera_info', CameraInfo, 1)[0]
    assert info.distortion_model == 'equidistant' and info.k[0] > 0
    ticks = graph.collect('/clock', Clock, 10)
    times = [t.clock.sec + t.clock.nanosec * 1e-9 for t in ticks]
    assert all(b > a for a, b in zip(times, times[1:]))
    truth = latest_truth(graph)
    assert truth.visible and 1.0 < truth.distance < 2.7


def test_start_preset_vicinity_starts_every_trial_in_the_fig5_world(graph: Graph) -> None:
    """start_preset:=vicinity: the first start and each teleport 0.6-1.5 m from the square.

    The default (wide) starts 1.2-2.6 m away: most of these would fail the bound.
    """
    graph.start('dock_sim', 'sim_node', params={**SIM_PARAMS, 'start_preset': 'vicinity'})
    graph.wait_for_topics(['sim/ground_truth'])
    trial = graph.publisher('dock/trial', TrialEvent, qos=TRIAL_QOS)
    starts = [latest_truth(graph)]
    for n in range(1, 9):
        trial.publish(TrialEvent(trial=n, outcome=TrialEvent.OUTCOME_TIMED_OUT))
        # The robot stands still between teleports: a new distance is the new start.
        graph.spin_until(lambda: abs(latest_truth(graph).distance - starts[-1].distance) > 1e-6,
                         10.0, f'the teleport after trial {n}')
        starts.append(latest_truth(graph))
    distances = [s.distance for s in starts]
    assert all(0.6 - 1e-6 <= d <= 1.5 + 1e-6 for d in distances), distances
    assert all(abs(s.alpha) <= math.radians(15.0) + 1e-6 for s in starts)


def test_positive_turn_rate_shrinks_a_left_alpha(graph: Graph) -> None:
    """REP-103: angular.z > 0 turns left, so a square on the left (alpha > 0) comes ahead."""
    graph.start('dock_sim', 'sim_node', params=SIM_PARAMS)
    graph.wait_for_topics(['sim/ground_truth'])
    truth = start_with_square_on_the_left(graph, 5)

    cmd = graph.publisher('cmd_vel', Twist)

    def drive(turn_rate: float, seconds: float) -> None:
        for _ in range(int(seconds / 0.1)):
            cmd.publish(Twist(linear=Vector3(x=0.05), angular=Vector3(z=turn_rate)))
            graph.spin_for(0.1)

    drive(0.3, 1.0)
    after_left = latest_truth(graph)
    assert after_left.alpha < truth.alpha - 0.2
    drive(-0.3, 1.0)
    after_right = latest_truth(graph)
    assert after_right.alpha > after_left.alpha + 0.2


def test_bad_commands_are_survived_and_the_robot_stops(graph: Graph) -> None:
    """NaN and too-fast commands are refused with a warning; without commands it stops."""
    sim = graph.start('dock_sim', 'sim_node', params=SIM_PARAMS)
    graph.wait_for_topics(['sim/ground_truth'])
    cmd = graph.publisher('cmd_vel', Twist)
    bad = Twist()
    bad.linear.x = math.nan
    fast = Twist()
    fast.linear.x = 3.0
    for msg in (bad, fast, bad):
        cmd.publish(msg)
    graph.spin_for(1.0)
    before = latest_truth(graph)
    graph.spin_for(1.0)
    after = latest_truth(graph)
    assert sim.poll() is None, sim.log()
    assert after.distance == before.distance and after.alpha == before.alpha
    log = sim.log()
    assert 'not finite' in log and 'exceeds' in log
    assert log.count('not finite') == 1


def test_reset_drive_keeps_the_robot_and_reports_odometry_and_the_bumper(graph: Graph) -> None:
    """reset:=drive: odom and a latched hazard/bumper, reverse works, a trial end moves nothing."""
    graph.start('dock_sim', 'sim_node', params={**SIM_PARAMS, 'reset': 'drive'})
    graph.wait_for_topics(['sim/ground_truth', 'odom', 'hazard/bumper'])
    bumper = graph.collect('hazard/bumper', Bool, 1, qos=LATCHED_QOS)[0]
    assert bumper.data is False
    odom = graph.collect('odom', Odometry, 1)[0]
    assert (odom.header.frame_id, odom.child_frame_id) == ('odom', 'base_footprint')
    before = latest_truth(graph)
    cmd = graph.publisher('cmd_vel', Twist)
    for _ in range(10):
        cmd.publish(Twist(linear=Vector3(x=-0.1)))
        graph.spin_for(0.1)
    graph.spin_for(1.0)
    backed = latest_truth(graph)
    assert backed.distance > before.distance + 0.05
    trial = graph.publisher('dock/trial', TrialEvent, qos=TRIAL_QOS)
    trial.publish(TrialEvent(trial=1, outcome=TrialEvent.OUTCOME_DOCKED))
    graph.spin_for(1.0)
    after = latest_truth(graph)
    assert (after.distance, after.alpha) == (backed.distance, backed.alpha)
