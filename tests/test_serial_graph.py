"""The serial path: sim_node's virtual Roomba driven by driver_node over a real pty."""

from __future__ import annotations

import pathlib

from geometry_msgs.msg import Twist, Vector3
from nav_msgs.msg import Odometry

from graph_harness import Graph
from sim_helpers import latest_truth, start_with_square_on_the_left


def test_driver_turns_the_simulated_robot_over_serial(graph: Graph,
                                                      tmp_path: pathlib.Path) -> None:
    """cmd_vel to driver_node moves sim_node's robot through OI bytes, REP-103 signs kept."""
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
