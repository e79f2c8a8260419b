"""make demo: the whole simulated graph learning to dock online with LSPI+.

The simulator stands in for camera and Roomba. The script starts sim_node, perception_node and
learner_node as separate processes over DDS (with dock_sim.bringup, as `ros2 run` would),
faster than real time, and follows dock/trial: one line per trial, and after each evaluation
(greedy trials, no learning) its success rate. It stops when an evaluation reaches the target
or the trial budget runs out, then writes to the output folder: the learning curve (CSV and
PNG), summary.json, the learner's checkpoint, a bag of the run's observations, commands and
trials (for bag_learn), and a GIF of a docked evaluation trial as perception saw it
(dock/debug_image). Exit code 0 when the target was reached.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import shutil
import sys
import time

import matplotlib
import numpy as np
from dock_interfaces.msg import TrialEvent
from dock_ros.qos import TRIAL_QOS
from PIL import Image as PilImage
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

from dock_sim.bringup import (exit_on_sigterm, graph_env, next_domain_id, NodeSpec, start_nodes,
                              stop_all)
from dock_sim.ros_probe import Probe

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)

OUTCOMES = {TrialEvent.OUTCOME_DOCKED: 'docked', TrialEvent.OUTCOME_LEFT_STATE_SPACE: 'left',
            TrialEvent.OUTCOME_TIMED_OUT: 'timed out', TrialEvent.OUTCOME_INTERRUPTED:
            'interrupted', 5: 'missed'}


class Monitor:
    """Follow the trials, keep the learning curve and the frames of the current trial."""

    def __init__(self, eval_trials: int) -> None:
        self.eval_trials = eval_trials
        self.learning_done = 0
        self.recent: list[bool] = []
        self.evaluation: list[bool] = []
        self.curve: list[tuple[int, float]] = []
        self.frames: list[np.ndarray] = []
        self.best_gif: list[np.ndarray] = []

    def on_trial(self, msg: TrialEvent) -> None:
        if msg.outcome == TrialEvent.OUTCOME_STARTED:
            self.frames = []
            return
        docked = msg.outcome == TrialEvent.OUTCOME_DOCKED
        kind = 'learning' if msg.learning else 'evaluation'
        if msg.learning:
            self.learning_done += 1
            self.recent = (self.recent + [docked])[-10:]
        elif msg.outcome != TrialEvent.OUTCOME_INTERRUPTED:
            self.evaluation.append(docked)
            if docked and self.frames:
                self.best_gif = self.frames
        rolling = sum(self.recent) / len(self.recent) if self.recent else 0.0
        print(f'trial {msg.trial:4d}  {kind:10s} {OUTCOMES.get(msg.outcome, msg.outcome):12s}'
              f' steps {msg.steps:3d}  return {msg.total_reward:7.1f}  '
              f'learning success (last 10) {rolling:.2f}', flush=True)
        if len(self.evaluation) == self.eval_trials:
            success = sum(self.evaluation) / self.eval_trials
            self.curve.append((self.learning_done, success))
            print(f'== evaluation after {self.learning_done} learning trials: greedy success '
                  f'{success:.2f} ({sum(self.evaluation)}/{self.eval_trials})', flush=True)
            self.evaluation = []

    def on_debug_image(self, msg: Image) -> None:
        if msg.encoding != 'bgr8' or len(self.frames) > 400:
            return
        frame = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
        self.frames.append(frame[::2, ::2, ::-1].copy())


def write_results(out: pathlib.Path, monitor: Monitor, args: argparse.Namespace,
                  reached: bool, wall_s: float) -> None:
    with open(out / 'curve.csv', 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(['learning_trials', 'greedy_success'])
        writer.writerows(monitor.curve)
    fig, ax = plt.subplots(figsize=(6, 4))
    if monitor.curve:
        x, y = zip(*monitor.curve)
        ax.plot(x, [100 * v for v in y], 'o-', label=args.algorithm)
    ax.axhline(100 * args.target, color='grey', linestyle='--', label='target')
    ax.set_xlabel('learning trials')
    ax.set_ylabel('successful docking (%)')
    ax.set_ylim(0, 105)
    ax.set_title('make demo: learning online over DDS, greedy evaluations')
    ax.legend(loc='lower right')
    fig.tight_layout()
    fig.savefig(out / 'curve.png', dpi=120)
    plt.close(fig)
    if monitor.best_gif:
        frames = [PilImage.fromarray(f) for f in monitor.best_gif[::3]]
        frames[0].save(out / 'docking.gif', save_all=True, append_images=frames[1:],
                       duration=150, loop=0)
    summary = {'algorithm': args.algorithm, 'target': args.target, 'reached': reached,
               'learning_trials': monitor.learning_done, 'wall_time_s': round(wall_s, 1),
               'real_time_factor': args.real_time_factor,
               'curve': [{'learning_trials': n, 'greedy_success': s} for n, s in monitor.curve]}
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--algorithm', default='lspi_plus')
    parser.add_argument('--real-time-factor', type=float, default=3.0)
    parser.add_argument('--budget', type=int, default=60, help='learning trials at most')
    parser.add_argument('--target', type=float, default=0.9,
                        help='stop when an evaluation reaches this greedy success')
    parser.add_argument('--eval-every', type=int, default=5)
    parser.add_argument('--eval-trials', type=int, default=10)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--robot', choices=('kinematic', 'serial'), default='kinematic',
                        help='serial: driver_node drives a virtual Roomba on a pty over the '
                        'Open Interface (real time)')
    parser.add_argument('--max-wall-s', type=float, default=600.0)
    parser.add_argument('--out', type=pathlib.Path, default=pathlib.Path('results/demo'))
    args = parser.parse_args()
    exit_on_sigterm()

    out = args.out
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    domain = next_domain_id()
    env = graph_env(domain)
    sim_time = {'use_sim_time': True}
    link = out / 'virtual_roomba'
    serial = {'robot': 'serial', 'serial_link': str(link)} if args.robot == 'serial' else {}
    nodes = [
        NodeSpec('dock_sim', 'sim_node', {'real_time_factor': args.real_time_factor,
                                          'seed': args.seed, **serial}),
        NodeSpec('dock_perception', 'perception_node', sim_time),
        NodeSpec('dock_learning', 'learner_node', {
            **sim_time, 'algorithm': args.algorithm, 'seed': args.seed,
            'checkpoint_dir': str(out / 'checkpoint'), 'obs_timeout_s': 1.0,
            'eval_every': args.eval_every, 'eval_trials': args.eval_trials}),
        NodeSpec('dock_sim', 'bag_record', {**sim_time, 'output': str(out / 'run'), 'topics': str(
            ['dock/observation', 'cmd_vel', 'dock/trial', 'sim/ground_truth'])}),
    ]
    if serial:
        nodes.append(NodeSpec('roomba_driver', 'driver_node', {'port': str(link)}))
    pace = 'real time, through driver_node and a virtual Roomba' if serial else \
        f'{args.real_time_factor}x real time'
    print(f'make demo: {args.algorithm} at {pace}, ROS domain {domain}; logs in {out}/',
          flush=True)
    processes = start_nodes(nodes, env, out)
    probe = Probe(domain, 'demo_monitor', use_sim_time=True)
    monitor = Monitor(args.eval_trials)
    probe.node.create_subscription(TrialEvent, 'dock/trial', monitor.on_trial, TRIAL_QOS)
    probe.node.create_subscription(Image, 'dock/debug_image', monitor.on_debug_image,
                                   qos_profile_sensor_data)
    start = time.monotonic()
    reached = False
    try:
        while time.monotonic() - start < args.max_wall_s:
            probe.spin_for(0.1)
            if monitor.curve and monitor.curve[-1][1] >= args.target:
                reached = True
                break
            if monitor.learning_done >= args.budget and not monitor.evaluation:
                break
            dead = [p.name for p in processes if p.poll() is not None]
            if dead:
                print(f'make demo: {dead} exited; see {out}/', file=sys.stderr)
                break
    except KeyboardInterrupt:
        pass
    finally:
        stop_all(processes)
        probe.close()
    wall = time.monotonic() - start
    write_results(out, monitor, args, reached, wall)
    verdict = 'reached' if reached else 'did not reach'
    print(f'make demo: {verdict} {args.target:.0%} greedy success after '
          f'{monitor.learning_done} learning trials in {wall:.0f} s; results in {out}/')
    return 0 if reached else 1


if __name__ == '__main__':
    sys.exit(main())
