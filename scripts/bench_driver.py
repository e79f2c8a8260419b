"""Benchmark driver_node against the virtual Roomba: bump-to-stop latency, odom rate, CPU.

driver_node runs as its own process on the pty of a virtual Roomba (in this process) whose
wall is solid. A probe drives the robot into the wall at 0.15 m/s, over and over: each time,
the latency is from when the robot streamed the first frame with the bumper bits to when the
Drive Direct stop reached it (both on the virtual Roomba's clock), and it counts as late when
the robot had streamed another frame before the stop reached it; then the robot backs off and
drives again. Between bumps the probe counts `odom` messages; the node's CPU time comes from
/proc. Prints a table, writes results/bench/driver.json.
"""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import statistics
import sys
import tempfile
import time

from geometry_msgs.msg import Twist, Vector3
from nav_msgs.msg import Odometry

from benchlib import table, write
from dock_sim.bringup import exit_on_signals, graph_env, next_domain_id, NodeSpec, start_nodes
from dock_sim.bringup import stop_all
from dock_sim.ros_probe import Probe
from dock_sim.virtual_roomba import SAFE, VirtualRoomba

IDLE_S = 10.0
"""How long odom is counted and CPU measured, the robot streaming and standing still."""


def cpu_seconds(pid: int) -> float:
    """User plus system CPU time of a process, seconds."""
    fields = pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main() -> int:
    """Run the bumps; return 1 if the driver never stopped for one."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bumps', type=int, default=20)
    args = parser.parse_args()
    exit_on_signals()
    domain = next_domain_id()
    logs = pathlib.Path(tempfile.mkdtemp(prefix='bench_driver_'))
    with VirtualRoomba(logs / 'rfcomm0', wall_x_m=0.0) as robot:
        robot.set_pose(0.3, 0.0, math.pi)
        processes = start_nodes([NodeSpec('roomba_driver', 'driver_node', {
            'port': robot.port, 'cmd_timeout_s': 0.3})], graph_env(domain), logs)
        probe = Probe(domain, 'driver_bench_probe')
        odom: list[float] = []
        subscription = probe.node.create_subscription(
            Odometry, 'odom', lambda m: odom.append(time.monotonic()), 10)
        pub = probe.node.create_publisher(Twist, 'cmd_vel', 10)
        latencies: list[float] = []
        frames_late = 0
        try:
            if not probe.spin_until(lambda: robot.mode == SAFE and odom, 30.0):
                print('driver_node did not start:\n' + processes[0].log(), file=sys.stderr)
                return 1
            cpu_start, wall_start, odom_start = cpu_seconds(processes[0].pid), \
                time.monotonic(), len(odom)
            probe.spin_for(IDLE_S)
            elapsed = time.monotonic() - wall_start
            cpu = cpu_seconds(processes[0].pid) - cpu_start
            odom_hz = (len(odom) - odom_start) / elapsed
            # The probe's odom callbacks would compete with the virtual Roomba's thread for
            # this process's interpreter, delaying its clock; the bumps run without them.
            probe.node.destroy_subscription(subscription)
            for _ in range(args.bumps):
                deadline = time.monotonic() + 10.0
                while not (robot.touching_wall and robot.wheels == (0, 0)):
                    if time.monotonic() > deadline:
                        print('no stop at the wall:\n' + processes[0].log(), file=sys.stderr)
                        return 1
                    pub.publish(Twist(linear=Vector3(x=0.15)))
                    probe.spin_for(0.05)
                stop, bump = robot.wheels_changed, robot.bump_reported
                latencies.append(stop.time_s - bump.time_s)
                frames_late += stop.frames > bump.frames
                deadline = time.monotonic() + 1.0
                while time.monotonic() < deadline:
                    pub.publish(Twist(linear=Vector3(x=-0.15)))
                    probe.spin_for(0.05)
        finally:
            stop_all(processes)
            probe.close()
    ms = sorted(1000.0 * v for v in latencies)
    print(table(f'driver_node against the virtual Roomba ({args.bumps} bumps)',
                ['what', 'value'], [
                    ['bump frame to wheels stopped, median ms', f'{statistics.median(ms):.1f}'],
                    ['... max ms', f'{ms[-1]:.1f}'],
                    ['stops after the next frame was sent', f'{frames_late} of {len(ms)}'],
                    ['odom rate Hz', f'{odom_hz:.1f}'],
                    ['CPU, % of one core', f'{100.0 * cpu / elapsed:.1f}'],
                ]))
    write('driver', {'bumps': args.bumps, 'bump_to_stop_ms': ms,
                     'stops_after_the_next_frame': frames_late, 'odom_hz': odom_hz,
                     'cpu_percent_of_one_core': 100.0 * cpu / elapsed,
                     'load_average_1min': os.getloadavg()[0]})
    return 0


if __name__ == '__main__':
    sys.exit(main())
