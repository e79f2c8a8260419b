"""Benchmark the graph's end-to-end latency: from a camera image to the cmd_vel it causes.

sim_node (real time, camera at 30 Hz), perception_node and learner_node (LSPI+, stamped
commands, a decision every 0.1 s so that many are measured) run as separate processes. A probe
takes the images too; learner_node stamps each new command with the stamp of the image it
decided on, so the latency of a decision is when the command reached the probe minus when
that image reached it, both as DDS received them (so the probe's own queue does not count):
perception, learning and two DDS hops. Prints a table, writes results/bench/latency.json.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile

import numpy as np
from geometry_msgs.msg import TwistStamped
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from benchlib import table, write
from dock_sim.bringup import (exit_on_signals, graph_env, next_domain_id, NodeSpec, start_nodes,
                              stop_all)
from dock_sim.ros_probe import Probe

DURATION_S = 40.0


def main() -> int:
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args()  # --help
    exit_on_signals()
    domain = next_domain_id()
    env = graph_env(domain)
    logs = pathlib.Path(tempfile.mkdtemp(prefix='bench_latency_'))
    sim_time = {'use_sim_time': True}
    specs = [
        NodeSpec('dock_sim', 'sim_node', {'camera_rate_hz': 30.0, 'seed': 1}),
        NodeSpec('dock_perception', 'perception_node', sim_time),
        NodeSpec('dock_learning', 'learner_node', {**sim_time, 'stamped': True,
                                                   'control_period_s': 0.1, 'eval_every': 0}),
    ]
    processes = start_nodes(specs, env, logs)
    probe = Probe(domain, 'latency_probe')
    arrivals: dict[tuple[int, int], float] = {}
    latencies: list[float] = []
    seen: set[tuple[int, int]] = set()

    def on_image(msg: Image, info: dict) -> None:
        arrivals[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = info['received_timestamp']

    def on_cmd(msg: TwistStamped, info: dict) -> None:
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if key in seen or key not in arrivals:
            return
        seen.add(key)
        latencies.append((info['received_timestamp'] - arrivals[key]) * 1e-9)

    probe.node.create_subscription(Image, 'camera/image_raw', on_image, qos_profile_sensor_data)
    probe.node.create_subscription(TwistStamped, 'cmd_vel', on_cmd, 100)
    try:
        probe.spin_for(5.0)
        latencies.clear()
        probe.spin_for(DURATION_S)
    finally:
        stop_all(processes)
        probe.close()
    if len(latencies) < 50:
        print(f'bench_latency: only {len(latencies)} decisions measured; logs in {logs}',
              file=sys.stderr)
        return 1
    ms = 1e3 * np.array(latencies)
    results = {'decisions': len(ms), 'median_ms': float(np.median(ms)),
               'p95_ms': float(np.percentile(ms, 95)), 'p99_ms': float(np.percentile(ms, 99)),
               'max_ms': float(ms.max())}
    print(table(f'Image to cmd_vel across sim_node -> perception_node -> learner_node '
                f'(30 Hz camera, {len(ms)} decisions in {DURATION_S:.0f} s)',
                ['measure', 'ms', 'target'], [
                    ['median', results['median_ms'], ''],
                    ['p95', results['p95_ms'], ''],
                    ['p99', results['p99_ms'], '<= 30'],
                    ['max', results['max_ms'], ''],
                ]))
    print(f'wrote {write("latency", results)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
