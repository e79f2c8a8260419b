"""Record the small bags in bags/ from the simulated graph (see bags/README.md).

Runs sim_node (noise-free images, so zstd shrinks them 30-fold), perception_node and bag_record
as processes, with a controller in this process that publishes cmd_vel and dock/trial:
- docking_trial: one trial driven by turning toward the square until it docks;
- square_lost: the robot turns away until the square leaves the picture, then back to it.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import shutil
import sys

from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist
from rclpy.node import Node

from dock_sim.bringup import (exit_on_signals, graph_env, next_domain_id, NodeSpec, start_nodes,
                              stop_all)
from dock_sim.ros_probe import Probe

TOPICS = ['camera/image_raw', 'camera/camera_info', 'sim/ground_truth', 'dock/observation',
          'cmd_vel', 'dock/trial', '/clock']
TURN = math.radians(5.0)


class Controller:
    """Drive one scenario from the observations; `done` when it is over."""

    def __init__(self, node: Node, scenario: str) -> None:
        self.node = node
        self.scenario = scenario
        self.cmd = node.create_publisher(Twist, 'cmd_vel', 10)
        self.trial = node.create_publisher(TrialEvent, 'dock/trial', TRIAL_QOS)
        self.obs: DockObservation | None = None
        self.started = None
        self.lost_at = None
        self.active = False
        self.done = False
        node.create_subscription(DockObservation, 'dock/observation', self._on_obs, 10)
        node.create_timer(0.1, self._on_timer)

    def _now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _event(self, outcome: int, steps: int = 0) -> None:
        msg = TrialEvent(trial=1, outcome=outcome, steps=steps, learning=False)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.trial.publish(msg)

    def _on_obs(self, msg: DockObservation) -> None:
        self.obs = msg

    def _on_timer(self) -> None:
        if self.done or not self.active or self.obs is None:
            return
        now = self._now()
        if self.started is None:
            self.started = now
            self._event(TrialEvent.OUTCOME_STARTED)
        twist = Twist()
        if self.scenario == 'docking_trial':
            twist.linear.x = 0.1
            twist.angular.z = TURN if self.obs.alpha > 0 else -TURN
            if self.obs.visible and self.obs.distance <= 0.18:
                self._event(TrialEvent.OUTCOME_DOCKED, steps=round(now - self.started))
                twist = Twist()
                self.done = True
        else:
            elapsed = now - self.started
            if self.lost_at is None and not self.obs.visible and elapsed > 1.0:
                self.lost_at = now
            if self.lost_at is None:
                twist.angular.z = 0.6
            elif now - self.lost_at < 2.0:
                twist.angular.z = 0.0
            elif not self.obs.visible or now - self.lost_at < 6.0:
                twist.angular.z = -0.6
            else:
                self._event(TrialEvent.OUTCOME_INTERRUPTED)
                self.done = True
        self.cmd.publish(twist)


def record(scenario: str, out: pathlib.Path, seed: int, log_dir: pathlib.Path) -> None:
    domain = next_domain_id()
    env = graph_env(domain)
    bag = out / scenario
    shutil.rmtree(bag, ignore_errors=True)
    sim_time = {'use_sim_time': True}
    specs = [
        NodeSpec('dock_sim', 'sim_node', {'seed': seed, 'noise_std': 0.0,
                                          'camera_rate_hz': 5.0}),
        NodeSpec('dock_perception', 'perception_node', sim_time),
        NodeSpec('dock_sim', 'bag_record', {**sim_time, 'output': str(bag),
                                            'compression': 'zstd', 'topics': str(TOPICS)}),
    ]
    processes = start_nodes(specs, env, log_dir, prefix=f'{scenario}-')
    probe = Probe(domain, 'bag_scenario', use_sim_time=True)
    try:
        controller = Controller(probe.node, scenario)
        probe.spin_until(lambda: all(f'recording {t}' in processes[2].log() for t in (
            '/dock/observation', '/dock/trial', '/cmd_vel')), 15.0)
        controller.active = True
        probe.spin_until(lambda: controller.done, 60.0)
        probe.spin_for(1.0)
        if not controller.done:
            raise RuntimeError(f'{scenario} did not finish in 60 s; see {log_dir}')
    finally:
        stop_all(processes)
        probe.close()
    size = sum(f.stat().st_size for f in bag.rglob('*') if f.is_file())
    print(f'{bag}: {size / 1e6:.1f} MB')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=pathlib.Path, default=pathlib.Path('bags'))
    parser.add_argument('--logs', type=pathlib.Path, default=pathlib.Path('results/bags'))
    args = parser.parse_args()
    exit_on_signals()
    args.logs.mkdir(parents=True, exist_ok=True)
    record('docking_trial', args.out, seed=5, log_dir=args.logs)
    record('square_lost', args.out, seed=6, log_dir=args.logs)
    return 0


if __name__ == '__main__':
    sys.exit(main())
