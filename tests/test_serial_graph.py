"""The serial path: sim_node's virtual Roomba driven by driver_node over a real pty."""

from __future__ import annotations

import math
import pathlib

from dock_interfaces.msg import TrialEvent
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist, Vector3
from nav_msgs.msg import Odometry

from graph_harness import Graph
from sim_helpers import latest_truth, start_with_square_on_the_left


def test_driver_turns_the_simulated_robot_over_serial(graph: Graph,
                                                      tmp_path: pathlib.Path) -> None:
    """cmd_vel to driver_node moves sim_node's robot through OI bytes, REP-103 signs kept.

    Only sim_node and driver_node: serial_sim.launch.xml's learner would drive the robot too.
    """
    link = tmp_path / 'roomba'
    sim = graph.start('dock_sim', 'sim_node', params={
        'robot': 'serial', 'serial_link': str(link), 'camera_rate_hz': 5.0, 'seed': 2})
    graph.spin_until(link.exists, 30.0, 'the virtual Roomba port')
    graph.start('roomba_driver', 'driver_node', params={'port': str(link)})
    graph.wait_for_topics(['sim/ground_truth', 'odom'])
    graph.collect('odom', Odometry, 1)
    truth = start_with_square_on_the_left(graph, 10)
    cmd = graph.publisher('cmd_vel', Twist)
    for _ in range(15):
        cmd.publish(Twist(linear=Vector3(x=0.05), angular=Vector3(z=0.4)))
        graph.spin_for(0.1)
    after = latest_truth(graph)
    assert after.alpha < truth.alpha - 0.2, (truth.alpha, after.alpha)
    assert after.distance < truth.distance
    assert sim.poll() is None, sim.log()
    assert 'virtual Roomba on' in sim.log()


def test_serial_sim_launch_file_drives_the_virtual_roomba_through_the_driver(
        graph: Graph, tmp_path: pathlib.Path) -> None:
    """serial_sim.launch.xml whole: the learner's commands move the robot through driver_node.

    The odometry is driver_node's (sim_node publishes none with robot:=serial), and it and the
    simulator's ground truth both move while a trial runs.
    """
    link = tmp_path / 'roomba'
    graph.launch('serial_sim.launch.xml', serial_link=str(link), seed=2)
    trials = graph.subscribe('dock/trial', TrialEvent, qos=TRIAL_QOS)
    graph.wait_for_topics(['sim/ground_truth', 'odom', 'dock/observation', 'cmd_vel'],
                          timeout_s=60.0)
    odometry = graph.subscribe('odom', Odometry)
    graph.spin_until(lambda: any(t.outcome == TrialEvent.OUTCOME_STARTED for t in trials)
                     and odometry, 60.0, 'a trial started, with odometry')
    assert graph.publisher_nodes('odom') == {'driver'}
    start, truth = odometry[-1].pose.pose.position, latest_truth(graph)

    def travelled() -> float:
        now = odometry[-1].pose.pose.position
        return math.hypot(now.x - start.x, now.y - start.y)

    graph.spin_until(lambda: travelled() > 0.05, 30.0, 'the driver reporting the robot moving')
    after = latest_truth(graph)
    assert (after.alpha, after.distance) != (truth.alpha, truth.distance)
