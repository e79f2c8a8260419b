"""make demo: the whole simulated graph learning to dock online (LSPI+ unless told otherwise).

The simulator stands in for camera and Roomba. The script starts sim_node, perception_node and
learner_node as separate processes over DDS (with dock_sim.bringup, as `ros2 run` would),
faster than real time, and follows dock/trial: one line per trial, and after each evaluation
(greedy trials, no learning; the first one before any learning) its success rate. It stops
when an evaluation reaches the target or the trial budget runs out, then writes a new folder
OUT/<UTC time>-<algorithm>-seed<seed>/ (OUT/latest points at the newest): the learning curve
(curve.csv, curve.png), summary.json, the learner's checkpoint, a bag of the run's
observations, commands and trials (run/, for bag_learn), docking.gif (a docked evaluation trial
at the camera's 640x480 with the state, action, step and outcome written on it and the path
from above in an inset) and each node's log. Exit code 0 when the target was reached.

The graph runs in ROS domain $ROS_DOMAIN_ID when it is set, else in one chosen for this run;
the domain is printed either way, so other tools (foxglove_node, an rclpy probe) can join.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import sys
import time
from typing import Any

# Only the standard library above: `--help` works in any shell. The rest needs the built
# workspace (`source scripts/env.sh`, which scripts/run_demo.sh does) and is imported in main().

ROOT = pathlib.Path(__file__).resolve().parents[1]
FRAME_PERIOD_S = 0.5
"""Simulated seconds between two frames kept for the GIF."""
GIF_FRAMES = 40
"""Frames of the GIF at most (the last one, the outcome, held for 2 s)."""
GIF_MAX_BYTES = 1_900_000
"""The GIF's size limit: fewer frames until it fits."""
CHECK_TRIALS = 500
"""dock_sim trials of the offline check (online agent against bag_learn on the run's bag)."""


def launch_arguments(args: argparse.Namespace, out: pathlib.Path) -> dict[str, object]:
    """The launch file's arguments for these options, the run's files in out."""
    launch_args = {'algorithm': args.algorithm, 'seed': args.seed, 'reset': args.reset,
                   'checkpoint_dir': str(out / 'checkpoint'),
                   'params_file': str(out / 'params.yaml')}
    launch_args.update({'serial_link': str(out / 'virtual_roomba')} if args.robot == 'serial'
                       else {'real_time_factor': args.real_time_factor})
    return launch_args


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The demo's options, each with its default in --help."""
    parser = argparse.ArgumentParser(
        description=__doc__.split('\n\n')[0],
        epilog='From a fresh shell: scripts/run_demo.sh [options] (or make demo ARGS="..."), '
        'which sources scripts/env.sh first.',
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--algorithm', default='lspi_plus_known_task',
                        help='learner_node algorithm (dock_learning.algorithms.ALGORITHMS); the '
                        "default is LSPI+ knowing the task (planning with Table IV's reward "
                        'function); lspi_plus learns the rewards too, as the paper does, and is '
                        'slower to learn (docs/results.md)')
    parser.add_argument('--seed', type=int, default=0,
                        help="seed of the simulator's starts and noise and of the learner")
    parser.add_argument('--real-time-factor', type=float, default=3.0,
                        help='simulated seconds per wall second (kinematic robot only)')
    parser.add_argument('--budget', type=int, default=60, help='learning trials at most')
    parser.add_argument('--target', type=float, default=0.8,
                        help='stop when an evaluation reaches this greedy success (the '
                        "paper's Fig. 5 threshold)")
    parser.add_argument('--eval-every', type=int, default=5,
                        help='learning trials between two evaluations')
    parser.add_argument('--eval-trials', type=int, default=10,
                        help='greedy trials per evaluation')
    parser.add_argument('--robot', choices=('kinematic', 'serial'), default='kinematic',
                        help='serial: driver_node drives a virtual Roomba on a pty over the '
                        'Open Interface (real time)')
    parser.add_argument('--reset', choices=('teleport', 'drive'), default='teleport',
                        help='between trials: the simulator puts the robot at a new start '
                        '(teleport), or learner_node drives it there itself as on a robot '
                        '(drive; each reset takes some 30 simulated seconds, '
                        'docs/unattended.md)')
    parser.add_argument('--foxglove', type=int, metavar='PORT', default=None,
                        help='also run foxglove_node, serving the graph on ws://localhost:PORT '
                        'for the Foxglove app (off by default)')
    parser.add_argument('--max-wall-s', type=float, default=argparse.SUPPRESS,
                        help='stop after this many wall-clock seconds whatever happened '
                        '(default: 600, 1800 with --reset drive, whose resets take time: '
                        'one run reached 80%% after 10 learning trials in 662 s)')
    parser.add_argument('--out', type=pathlib.Path, default=pathlib.Path('results/demo'),
                        help='parent folder: each run writes a new folder in it, and '
                        'OUT/latest points at the newest')
    args = parser.parse_args(argv)
    if 'max_wall_s' not in args:
        args.max_wall_s = 1800.0 if args.reset == 'drive' else 600.0
    return args


def domain_id(environ: dict[str, str], chosen: int) -> tuple[int, str]:
    """The ROS domain of the graph: ROS_DOMAIN_ID when set (and valid), else `chosen`."""
    text = environ.get('ROS_DOMAIN_ID', '').strip()
    if not text:
        return chosen, 'chosen for this run; set ROS_DOMAIN_ID to choose it'
    if not text.isdigit() or int(text) > 232:
        raise SystemExit(f'make demo: ROS_DOMAIN_ID={text!r} is not a domain id (0 to 232)')
    return int(text), 'from ROS_DOMAIN_ID'


def new_run_folder(parent: pathlib.Path, algorithm: str, seed: int) -> pathlib.Path:
    """Create parent/<UTC time>-<algorithm>-seed<seed>/ and point parent/latest at it."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%d-%H%M%S')
    parent.mkdir(parents=True, exist_ok=True)
    run = parent / f'{stamp}-{algorithm}-seed{seed}'
    suffix = 1
    while run.exists():
        suffix += 1
        run = parent / f'{stamp}-{algorithm}-seed{seed}-{suffix}'
    run.mkdir()
    link = parent / 'latest'
    tmp = parent / f'.latest-{os.getpid()}'
    tmp.unlink(missing_ok=True)
    tmp.symlink_to(run.name)
    os.replace(tmp, link)
    return run


class Monitor:
    """Follow the trials: the learning curve, and the annotated frames of the current trial."""

    def __init__(self, eval_trials: int, control_period_s: float) -> None:
        from dock_task.task import Outcome, TaskConfig
        from dock_viz.topdown import PathTracker

        self._outcome = Outcome
        self._goal_m = TaskConfig().goal_distance_m
        self.eval_trials = eval_trials
        self.control_period_s = control_period_s
        self.learning_done = 0
        self.learning_outcomes: list[bool] = []
        self.recent: list[bool] = []
        self.evaluation: list[bool] = []
        self.curve: list[tuple[int, float]] = []
        self.frames: list = []
        self.best_gif: list = []
        self.path = PathTracker()
        self._trial = 0
        self._in_trial = False
        self._t0 = 0.0
        self._last_frame_t = -1e9
        self._turn = 0.0
        self._observations: dict[tuple[int, int], tuple[float, float]] = {}
        self._pending: dict[tuple[int, int], tuple[Any, float]] = {}
        """Debug images whose observation has not arrived yet, by stamp (a few, the newest)."""
        self._last: tuple | None = None

    def outcome_name(self, outcome: int) -> str:
        """The outcome in words, as the learner logs it."""
        if outcome == 0:
            return 'started'
        try:
            return self._outcome(outcome).name.lower().replace('_', ' ')
        except ValueError:
            return f'outcome {outcome}'

    def on_trial(self, msg, now_s: float) -> None:
        if msg.outcome == 0:
            self.frames, self._last, self._pending = [], None, {}
            self._trial, self._in_trial, self._t0 = msg.trial, True, now_s
            self._last_frame_t = -1e9
            self.path.start_trial()
            return
        self._in_trial = False
        docked = msg.outcome == int(self._outcome.DOCKED)
        kind = 'learning' if msg.learning else 'evaluation'
        if msg.learning:
            self.learning_done += 1
            self.learning_outcomes.append(docked)
            self.recent = (self.recent + [docked])[-10:]
        elif msg.outcome != int(self._outcome.INTERRUPTED):
            self.evaluation.append(docked)
            if docked and self._last is not None:
                self.best_gif = self.frames + [self._render(self.outcome_name(msg.outcome))]
        rolling = f'{sum(self.recent) / len(self.recent):.2f}' if self.recent else '   -'
        print(f'trial {msg.trial:4d}  {kind:10s} {self.outcome_name(msg.outcome):17s}'
              f' steps {msg.steps:3d}  return {msg.total_reward:7.1f}  '
              f'learning success (last {len(self.recent)}) {rolling}', flush=True)
        if len(self.evaluation) == self.eval_trials:
            success = sum(self.evaluation) / self.eval_trials
            self.curve.append((self.learning_done, success))
            print(f'== evaluation after {self.learning_done} learning trials: greedy success '
                  f'{success:.2f} ({sum(self.evaluation)}/{self.eval_trials})', flush=True)
            self.evaluation = []

    def on_observation(self, msg) -> None:
        if msg.visible:
            stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            self._observations[stamp] = (msg.alpha, msg.distance)
            if len(self._observations) > 50:
                self._observations.pop(next(iter(self._observations)))
            if stamp in self._pending:
                self._keep_frame(stamp, *self._pending.pop(stamp))

    def on_ground_truth(self, msg, now_s: float) -> None:
        if self._in_trial:
            self.path.on_observation(now_s, msg.alpha, msg.distance)

    def on_cmd_vel(self, msg, now_s: float) -> None:
        self._turn = msg.angular.z
        self.path.on_turn_rate(now_s, msg.angular.z)

    def on_debug_image(self, msg, now_s: float) -> None:
        if (not self._in_trial or msg.encoding != 'bgr8' or now_s - self._last_frame_t
                < FRAME_PERIOD_S or len(self.frames) >= 4 * GIF_FRAMES):
            return
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if not self.path.path:
            return
        if stamp not in self._observations:
            # Its observation is still queued behind it (a probe that lags takes the newest
            # of its few queued images, but its observations in order): kept until it comes.
            self._pending[stamp] = (msg, now_s)
            if len(self._pending) > 5:
                self._pending.pop(next(iter(self._pending)))
            return
        self._keep_frame(stamp, msg, now_s)

    def _keep_frame(self, stamp: tuple[int, int], msg: Any, now_s: float) -> None:
        """Annotate a debug image with its observation and keep it for the GIF."""
        import cv2
        import numpy as np

        if not self._in_trial or now_s - self._last_frame_t < FRAME_PERIOD_S:
            return
        self._last_frame_t = now_s
        frame = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
        # The simulated sensor noise, smoothed: a GIF of raw noise would not fit in 2 MB.
        frame = cv2.medianBlur(frame, 3)
        step = int((now_s - self._t0) / self.control_period_s)
        action = 'left' if self._turn > 0 else ('right' if self._turn < 0 else 'none')
        self._last = (frame, self._trial, step, *self._observations[stamp], action,
                      list(self.path.path))
        self.frames.append(self._render(''))

    def _render(self, outcome: str):
        from dock_viz.overlay import annotate, FrameInfo

        frame, trial, step, alpha, distance, action, path = self._last
        return annotate(frame, FrameInfo(trial, step, alpha, distance, action, outcome,
                                         self._goal_m), path,
                        inset_title='from above (simulator truth)')


def write_gif(path: pathlib.Path, frames: list) -> int:
    """Write the frames as a palette GIF under GIF_MAX_BYTES; return how many it holds."""
    import io

    from PIL import Image as PilImage

    if len(frames) < 3:
        frames = frames + frames[-1:] * (3 - len(frames))
    count = min(GIF_FRAMES, len(frames))
    while True:
        last = len(frames) - 1
        picks = sorted({round(i * (last - 1) / max(count - 2, 1)) for i in range(count - 1)})
        chosen = [frames[i] for i in picks if i < last] + [frames[-1]]
        images = [PilImage.fromarray(f[:, :, ::-1]).quantize(
            colors=48, method=PilImage.Quantize.FASTOCTREE, dither=PilImage.Dither.NONE)
            for f in chosen]
        buffer = io.BytesIO()
        images[0].save(buffer, format='GIF', save_all=True, append_images=images[1:],
                       duration=[300] * (len(images) - 1) + [2000], loop=0)
        if buffer.tell() <= GIF_MAX_BYTES or count <= 8:
            path.write_bytes(buffer.getvalue())
            return len(images)
        count = int(count * 0.8)


def write_curve(out: pathlib.Path, monitor: Monitor, args: argparse.Namespace) -> None:
    """curve.csv and curve.png: every evaluation from 0 learning trials on."""
    import csv

    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from dock_learning.algorithms import label

    with open(out / 'curve.csv', 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(['learning_trials', 'greedy_success'])
        writer.writerows(monitor.curve)
    fig, ax = plt.subplots(figsize=(7, 4.8))
    outcomes = monitor.learning_outcomes
    if outcomes:
        window = 5
        rolling = [100 * sum(outcomes[max(0, i - window + 1):i + 1]) /
                   len(outcomes[max(0, i - window + 1):i + 1]) for i in range(len(outcomes))]
        ax.plot(range(1, len(outcomes) + 1), rolling, color='0.6', linewidth=1,
                label=f'learning trials (exploring): success over the last {window}')
    if monitor.curve:
        x, y = zip(*monitor.curve)
        ax.plot(x, [100 * v for v in y], 'o-', color='C0', linewidth=2,
                label=f'{label(args.algorithm)}: greedy evaluation ({args.eval_trials} trials)')
        for xi, yi in monitor.curve:
            ax.annotate(f'{100 * yi:.0f}%', (xi, 100 * yi), textcoords='offset points',
                        xytext=(0, 7), ha='center', fontsize=8)
    ax.axhline(100 * args.target, color='grey', linestyle='--', linewidth=1, label='target')
    right = max([monitor.learning_done, args.eval_every] + [n for n, _ in monitor.curve])
    ax.set_xlim(-0.5, right + 0.5)
    ax.set_xticks(range(0, right + 1, max(1, args.eval_every)))
    ax.set_ylim(-3, 112)
    ax.set_xlabel('learning trials')
    ax.set_ylabel('successful docking (%)')
    ax.set_title(f'make demo: {label(args.algorithm)} learning online over DDS '
                 f'(seed {args.seed})', fontsize=10)
    # Below the axes, so that it never covers a curve.
    ax.legend(loc='upper center', bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=8,
              frameon=False)
    fig.tight_layout()
    fig.savefig(out / 'curve.png', dpi=110)
    plt.close(fig)


def offline_check(out: pathlib.Path, args: argparse.Namespace) -> dict:
    """The online agent beside the same learner taught this run's bag, both in dock_sim.

    bag_learn's route (dock_learning.bag_transitions.learn_from_bag) on the run's bag, with the
    same algorithm and seed, against the learner's own checkpoint: both greedy on the same
    CHECK_TRIALS starts of sim_node's world. Also counts the bag's learning trials against the
    learner's.
    """
    from dock_learning.algorithms import load_agent
    from dock_learning.bag_transitions import learn_from_bag
    from dock_learning.experiment import evaluate
    from dock_sim import make_env
    from dock_task.task import TaskConfig

    online = load_agent(out / 'checkpoint' / 'agent.npz', TaskConfig().reward_model)
    offline, contents = learn_from_bag(out / 'run', args.algorithm, args.seed)
    env = make_env(seed=args.seed)
    online_s, offline_s = (float(evaluate(env, agent, CHECK_TRIALS, args.seed + 1,
                                          env.config.max_steps)[0])
                           for agent in (online, offline))
    return {'online_greedy_success': online_s, 'bag_learn_greedy_success': offline_s,
            'ratio': offline_s / online_s if online_s else None, 'trials': CHECK_TRIALS,
            'bag_learning_trials': sum(contents.outcomes['learning'].values()),
            'bag_transitions': len(contents.transitions)}


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from dock_interfaces.msg import DockObservation, TrialEvent
    from dock_ros.qos import SENSOR_SUB_QOS, TRIAL_QOS
    import yaml
    from dock_sim.bringup import (exit_on_signals, graph_env, launch_file, next_domain_id,
                                  NodeSpec, start_launch, start_nodes, stop_all)
    from dock_sim.ros_probe import Probe
    from dock_task.task import Control
    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import Image

    exit_on_signals()
    domain, why = domain_id(dict(os.environ), next_domain_id())
    out = new_run_folder(args.out, args.algorithm, args.seed)
    env = graph_env(domain)
    sim_time = {'use_sim_time': True}
    serial = args.robot == 'serial'
    # The graph is dock_bringup's launch file; the demo's own settings go in a parameter file of
    # its run: the shipped one with the learner's evaluation schedule set.
    launch = launch_file('serial_sim.launch.xml' if serial else 'sim.launch.xml')
    params = yaml.safe_load((launch.parents[1] / 'config' / 'sim.yaml').read_text())
    params['/**/learner']['ros__parameters'].update(
        eval_every=args.eval_every, eval_trials=args.eval_trials, eval_first=True)
    (out / 'params.yaml').write_text(yaml.safe_dump(params))
    launch_args = launch_arguments(args, out)
    topics = ['dock/observation', 'cmd_vel', 'dock/trial', 'dock/transition', 'sim/ground_truth']
    nodes = [NodeSpec('dock_sim', 'bag_record',
                      {**sim_time, 'output': str(out / 'run'), 'topics': str(topics)})]
    if args.foxglove is not None:
        nodes.append(NodeSpec('dock_viz', 'foxglove_node', {**sim_time, 'port': args.foxglove}))
    pace = 'real time, through driver_node and a virtual Roomba' if serial else \
        f'{args.real_time_factor}x real time'
    pace += ', the learner driving its resets' if args.reset == 'drive' else ''
    print(f'make demo: {args.algorithm} (seed {args.seed}) at {pace}; ROS domain {domain} '
          f'({why}); results and logs in {out}/', flush=True)
    if args.foxglove is not None:
        print(f'make demo: Foxglove: open ws://localhost:{args.foxglove} and import '
              'src/dock_viz/config/dock.foxglove-layout.json', flush=True)
    processes, _ = start_launch(launch, launch_args, env, out)
    processes += start_nodes(nodes, env, out)
    probe = Probe(domain, 'demo_monitor', use_sim_time=True)
    monitor = Monitor(args.eval_trials, Control().control_period_s)

    def now_s() -> float:
        return probe.node.get_clock().now().nanoseconds * 1e-9

    node = probe.node
    node.create_subscription(TrialEvent, 'dock/trial', lambda m: monitor.on_trial(m, now_s()),
                             TRIAL_QOS)
    node.create_subscription(Image, 'dock/debug_image',
                             lambda m: monitor.on_debug_image(m, now_s()), SENSOR_SUB_QOS)
    node.create_subscription(DockObservation, 'dock/observation', monitor.on_observation, 50)
    node.create_subscription(DockObservation, 'sim/ground_truth',
                             lambda m: monitor.on_ground_truth(m, now_s()), 50)
    node.create_subscription(Twist, 'cmd_vel', lambda m: monitor.on_cmd_vel(m, now_s()), 50)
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
    write_curve(out, monitor, args)
    gif_frames = write_gif(out / 'docking.gif', monitor.best_gif) if monitor.best_gif else 0
    check = offline_check(out, args) if monitor.learning_done else None
    if check:
        print(f"make demo: in dock_sim ({CHECK_TRIALS} greedy trials) the online agent docks "
              f"{check['online_greedy_success']:.3f}; bag_learn on this run's bag "
              f"({check['bag_learning_trials']} of {monitor.learning_done} learning trials, "
              f"{check['bag_transitions']} transitions) docks "
              f"{check['bag_learn_greedy_success']:.3f}", flush=True)
    summary = {'algorithm': args.algorithm, 'seed': args.seed, 'target': args.target,
               'reached': reached, 'learning_trials': monitor.learning_done,
               'wall_time_s': round(wall, 1), 'real_time_factor': args.real_time_factor,
               'robot': args.robot, 'reset': args.reset, 'ros_domain_id': domain,
               'gif_frames': gif_frames,
               'offline_check': check,
               'curve': [{'learning_trials': n, 'greedy_success': s}
                         for n, s in monitor.curve]}
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))
    verdict = 'reached' if reached else 'did not reach'
    print(f'make demo: {verdict} {args.target:.0%} greedy success after '
          f'{monitor.learning_done} learning trials in {wall:.0f} s; results in {out}/ '
          f'({args.out}/latest)')
    return 0 if reached else 1


if __name__ == '__main__':
    sys.exit(main())
