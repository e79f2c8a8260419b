"""make soak: a learning session under a storm of faults, against the same session undisturbed.

Two sessions run side by side, each in a ROS domain of its own, on the serial-sim graph (the
launch file serial_sim.launch.xml: sim_node with a virtual Roomba on a pseudo-terminal,
driver_node speaking the Open Interface to it, perception_node, learner_node with a
checkpoint), with the same seed. Between driver_node and the virtual Roomba sits a serial
relay: the link driver_node opens is the relay's, so the soak can drop and restore it and
inject garbage bytes as a failing Bluetooth link would. In the disturbed session, a schedule
drawn from the seed kills and restarts every node (SIGKILL and SIGTERM), drops and restores
the link, injects garbage, publishes corrupt and oversized images, and bursts of observations
stamped 8 s in the future.

Measured and printed (and written to results/soak/soak.json, and docs/reliability.md's table):
- samples lost: learning transitions the learner acted on (dock/transition) that are not in
  its journal (must be 0), beside both counts;
- the longest time the simulated robot moved with no fresh command: the robot's true motion
  (sim/ground_truth) while the newest cmd_vel is older than the time since (must stay under
  the 0.5 s watchdog plus one 0.1 s tick; measured to the truth's 0.1 s period, so an upper
  bound);
- restarts survived: every restarted node was running again when next looked at;
- the final greedy success of each session's agent in dock_sim (500 trials), the disturbed
  one against the undisturbed one's 95% interval.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pathlib
import select
import signal
import sys
import threading
import time
import tty

import numpy as np
from dock_interfaces.msg import DockObservation, Transition, TrialEvent
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist
from sensor_msgs.msg import Image

from dock_sim.bringup import (exit_on_sigterm, graph_env, launch_file, next_domain_id, Process,
                              start_launch, stop_all)
from dock_sim.ros_probe import Probe

ROOT = pathlib.Path(__file__).resolve().parents[1]
FAULTS = ('kill_learner', 'kill_perception', 'kill_driver', 'kill_sim', 'link_drop',
          'garbage', 'bad_images', 'future_observations')


class SerialRelay:
    """Bytes both ways between the virtual Roomba's port and a pty that driver_node opens.

    `drop(s)` makes the driver's port vanish for s seconds (a Bluetooth link lost) and come
    back as a new pty at the same path; `garbage(n)` sends n random bytes to the driver.
    """

    def __init__(self, robot_path: pathlib.Path, driver_path: pathlib.Path,
                 rng: np.random.Generator) -> None:
        self.robot_path, self.driver_path, self.rng = robot_path, driver_path, rng
        self._robot_fd: int | None = None
        self._master: int | None = None
        self._down_until = 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> None:
        self._open_driver_side()
        self._thread.start()

    def drop(self, seconds: float) -> None:
        with self._lock:
            self._close_driver_side()
            self._down_until = time.monotonic() + seconds

    def garbage(self, n: int) -> None:
        with self._lock:
            if self._master is not None:
                os.write(self._master, self.rng.integers(0, 256, n, dtype=np.uint8).tobytes())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        with self._lock:
            self._close_driver_side()
            self._close_robot_side()

    def _open_driver_side(self) -> None:
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        self._master, self._slave = master, slave
        tmp = self.driver_path.with_suffix('.new')
        tmp.unlink(missing_ok=True)
        tmp.symlink_to(os.ttyname(slave))
        os.replace(tmp, self.driver_path)

    def _close_driver_side(self) -> None:
        if self._master is not None:
            self.driver_path.unlink(missing_ok=True)
            os.close(self._master)
            os.close(self._slave)
            self._master = None

    def _close_robot_side(self) -> None:
        if self._robot_fd is not None:
            os.close(self._robot_fd)
            self._robot_fd = None

    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                if self._master is None and time.monotonic() >= self._down_until:
                    self._open_driver_side()
                if self._robot_fd is None and self.robot_path.exists():
                    try:
                        self._robot_fd = os.open(self.robot_path, os.O_RDWR | os.O_NOCTTY)
                        tty.setraw(self._robot_fd)
                    except OSError:
                        self._robot_fd = None
                fds = [fd for fd in (self._robot_fd, self._master) if fd is not None]
            if not fds:
                time.sleep(0.01)
                continue
            ready, _, _ = select.select(fds, [], [], 0.01)
            with self._lock:
                for fd in ready:
                    other = self._master if fd == self._robot_fd else self._robot_fd
                    try:
                        data = os.read(fd, 4096)
                    except OSError:
                        data = b''
                    if not data:
                        # The virtual Roomba went away (sim_node restarted): open it again.
                        if fd == self._robot_fd:
                            self._close_robot_side()
                        continue
                    if other is not None and (fd == self._master or self._master is not None):
                        try:
                            os.write(other, data)
                        except OSError:
                            pass


@dataclasses.dataclass
class Watch:
    """What the soak's probe measures on one session's topics (wall clock)."""

    last_cmd_s: float = -math.inf
    last_truth: tuple[float, float, float] | None = None
    longest_uncommanded_s: float = 0.0
    learning_transitions: set = dataclasses.field(default_factory=set)
    ended_learning_trials: set = dataclasses.field(default_factory=set)

    def on_cmd(self, msg: Twist) -> None:
        self.last_cmd_s = time.monotonic()

    def on_truth(self, msg: DockObservation) -> None:
        now = time.monotonic()
        if self.last_truth is not None:
            t0, alpha0, distance0 = self.last_truth
            moved = abs(msg.distance - distance0) > 2e-4 or abs(msg.alpha - alpha0) > 2e-4
            if moved and self.last_cmd_s < t0:
                self.longest_uncommanded_s = max(self.longest_uncommanded_s,
                                                 now - self.last_cmd_s)
        self.last_truth = (now, msg.alpha, msg.distance)

    def on_transition(self, msg: Transition) -> None:
        if msg.learning:
            self.learning_transitions.add((msg.trial, msg.step))

    def on_trial(self, msg: TrialEvent) -> None:
        if msg.learning and msg.outcome != TrialEvent.OUTCOME_STARTED:
            self.ended_learning_trials.add(msg.trial)


class Session:
    """One serial-sim graph with a relay in the link, watched by a probe."""

    def __init__(self, name: str, out: pathlib.Path, args: argparse.Namespace) -> None:
        self.name, self.out = name, out
        out.mkdir(parents=True, exist_ok=True)
        self.domain = next_domain_id()
        self.env = graph_env(self.domain)
        self.robot_link = out / 'virtual_roomba'
        self.driver_link = out / 'relay'
        self.checkpoint = out / 'checkpoint'
        self.relay = SerialRelay(self.robot_link, self.driver_link,
                                 np.random.default_rng(args.seed + 1))
        self.launch_args = {'serial_link': str(self.robot_link),
                            'driver_port': str(self.driver_link), 'seed': args.seed,
                            'algorithm': args.algorithm, 'checkpoint_dir': str(self.checkpoint)}
        self.processes: dict[str, Process] = {}
        self.restarts = 0
        self.survived = 0
        self._restarted: set[str] = set()
        self.probe = Probe(self.domain, f'soak_{name}')
        self.watch = Watch()
        node = self.probe.node
        node.create_subscription(Twist, 'cmd_vel', self.watch.on_cmd, 100)
        node.create_subscription(DockObservation, 'sim/ground_truth', self.watch.on_truth, 100)
        node.create_subscription(Transition, 'dock/transition', self.watch.on_transition, 1000)
        node.create_subscription(TrialEvent, 'dock/trial', self.watch.on_trial, TRIAL_QOS)
        self.image_pub = node.create_publisher(Image, 'camera/image_raw', 5)
        self.observation_pub = node.create_publisher(DockObservation, 'dock/observation', 10)

    def start(self) -> None:
        self.relay.start()
        processes, _ = start_launch(launch_file('serial_sim.launch.xml'), self.launch_args,
                                    self.env, self.out, prefix='')
        for process in processes:
            self.processes[process.name] = process

    def restart(self, name: str, sig: int) -> None:
        old = self.processes[name]
        self._look_at(name)
        old.signal(sig)
        try:
            old.wait(10.0)
        except Exception:
            old.stop()
        if name == 'sim':
            self.robot_link.unlink(missing_ok=True)
        self.restarts += 1
        self._restarted.add(name)
        log = self.out / f'{name}-{self.restarts}.log'
        self.processes[name] = Process(name, old.argv, self.env, log)

    def _look_at(self, name: str) -> None:
        """A restarted node survived if it is still running when next looked at."""
        if name in self._restarted:
            self._restarted.discard(name)
            self.survived += self.processes[name].poll() is None

    def spin(self, seconds: float) -> None:
        self.probe.spin_for(seconds)

    def close(self) -> None:
        for name in list(self._restarted):
            self._look_at(name)
        stop_all(list(self.processes.values()))
        self.relay.close()
        self.probe.close()


def inject(session: Session, fault: str, rng: np.random.Generator) -> str:
    """Apply one fault to a session; return what was done, for the log."""
    if fault.startswith('kill_'):
        name = fault[len('kill_'):]
        sig = signal.SIGKILL if rng.random() < 0.5 else signal.SIGTERM
        session.restart(name, sig)
        return f'{name} {signal.Signals(sig).name} and restarted'
    if fault == 'link_drop':
        seconds = float(rng.uniform(0.5, 2.0))
        session.relay.drop(seconds)
        return f'serial link dropped for {seconds:.1f} s'
    if fault == 'garbage':
        n = int(rng.integers(50, 2000))
        session.relay.garbage(n)
        return f'{n} garbage bytes to the driver'
    if fault == 'bad_images':
        for width, height, encoding, size in ((640, 480, 'bgr8', 1000), (640, 480, 'bgra8',
                                                                       640 * 480 * 4),
                                              (4000, 3000, 'bgr8', 4000 * 3000 * 3)):
            msg = Image(width=width, height=height, encoding=encoding, step=width * 3,
                        data=rng.integers(0, 256, size, dtype=np.uint8).tobytes())
            msg.header.frame_id = 'camera_optical_frame'
            session.image_pub.publish(msg)
        return 'a short, a bgra8 and a 4000x3000 image'
    if fault == 'future_observations':
        stamp = session.probe.node.get_clock().now().nanoseconds + 8_000_000_000
        for _ in range(20):
            msg = DockObservation(visible=True, alpha=0.05, distance=1.0)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            session.observation_pub.publish(msg)
        return '20 observations stamped 8 s in the future'
    raise ValueError(fault)


def journal_keys(checkpoint: pathlib.Path) -> set[tuple[int, int]]:
    """(trial, step) of every journaled sample, steps counted per trial as the learner does."""
    keys, steps = set(), {}
    path = checkpoint / 'samples.jsonl'
    if not path.exists():
        return keys
    for line in path.read_text(encoding='utf-8').splitlines():
        try:
            sample = json.loads(line)
        except json.JSONDecodeError:
            continue
        trial = sample['trial']
        steps[trial] = sample.get('step', steps.get(trial, 0) + 1)
        keys.add((trial, steps[trial]))
    return keys


def greedy_success(checkpoint: pathlib.Path, trials: int, seed: int) -> float:
    """The saved agent's greedy success in dock_sim's world (the sim_node's configuration)."""
    from dock_learning.algorithms import load_agent
    from dock_learning.experiment import evaluate
    from dock_sim import make_env
    from dock_task.task import TaskConfig
    agent = load_agent(checkpoint / 'agent.npz', TaskConfig().reward_model)
    env = make_env(seed=seed)
    return float(evaluate(env, agent, trials, seed, env.config.max_steps)[0])


def wilson(p: float, n: int) -> tuple[float, float]:
    """The 95% Wilson interval of a success fraction p over n trials."""
    z = 1.96
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--trials', type=int, default=60,
                        help='learning trials per session (default: 60)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the sessions and faults')
    parser.add_argument('--fault-every-s', type=float, default=20.0,
                        help='mean seconds between faults (default: 20)')
    parser.add_argument('--algorithm', default='lspi_plus', help='learner (default: lspi_plus)')
    parser.add_argument('--max-wall-s', type=float, default=3600.0,
                        help='give up after this long (default: 3600)')
    parser.add_argument('--eval-trials', type=int, default=500,
                        help='greedy trials of the final evaluation (default: 500)')
    parser.add_argument('--out', type=pathlib.Path, default=ROOT / 'results' / 'soak')
    args = parser.parse_args()
    exit_on_sigterm()
    rng = np.random.default_rng(args.seed)
    sessions = {name: Session(name, args.out / name, args) for name in ('calm', 'chaos')}
    log = []
    start = time.monotonic()
    next_fault = start + 15.0 + rng.exponential(args.fault_every_s)
    try:
        for session in sessions.values():
            session.start()
        while time.monotonic() - start < args.max_wall_s:
            for session in sessions.values():
                session.spin(0.05)
            if all(len(s.watch.ended_learning_trials) >= args.trials
                   for s in sessions.values()):
                break
            if time.monotonic() >= next_fault:
                fault = FAULTS[int(rng.integers(len(FAULTS)))]
                what = inject(sessions['chaos'], fault, rng)
                stamp = time.monotonic() - start
                log.append({'t_s': round(stamp, 1), 'fault': fault, 'what': what})
                print(f'soak {stamp:7.1f} s: {what}', flush=True)
                next_fault = time.monotonic() + rng.exponential(args.fault_every_s)
    finally:
        alive = {name: [p.name for p in s.processes.values() if p.poll() is None]
                 for name, s in sessions.items()}
        for session in sessions.values():
            session.close()
    results = {'seed': args.seed, 'trials': args.trials, 'faults': log,
               'wall_s': round(time.monotonic() - start, 1)}
    for name, session in sessions.items():
        journaled = journal_keys(session.checkpoint)
        acted = session.watch.learning_transitions
        success = greedy_success(session.checkpoint, args.eval_trials, args.seed + 100)
        results[name] = {
            'learning_trials': len(session.watch.ended_learning_trials),
            'transitions_acted_on': len(acted), 'samples_journaled': len(journaled),
            'samples_lost': len(acted - journaled),
            'longest_uncommanded_motion_s': round(session.watch.longest_uncommanded_s, 3),
            'restarts': session.restarts, 'restarts_survived': session.survived,
            'nodes_running_at_the_end': alive[name],
            'greedy_success': success,
            'greedy_success_ci95': wilson(success, args.eval_trials)}
    calm, chaos = results['calm'], results['chaos']
    low, high = calm['greedy_success_ci95']
    results['verdict'] = {
        'samples_lost_0': chaos['samples_lost'] == 0 and calm['samples_lost'] == 0,
        'uncommanded_under_0_6_s': chaos['longest_uncommanded_motion_s'] < 0.6,
        'every_restart_survived': chaos['restarts'] == chaos['restarts_survived'],
        'success_within_calm_ci95': low <= chaos['greedy_success'] <= high}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / 'soak.json').write_text(json.dumps(results, indent=2))
    print('\n| | undisturbed | chaos |\n|---|---|---|')
    for key in ('learning_trials', 'transitions_acted_on', 'samples_journaled', 'samples_lost',
                'longest_uncommanded_motion_s', 'restarts', 'restarts_survived',
                'greedy_success'):
        print(f'| {key} | {calm[key]} | {chaos[key]} |')
    print(f"\nfaults injected: {len(log)}; verdict: {results['verdict']}")
    return 0 if all(results['verdict'].values()) else 1


if __name__ == '__main__':
    sys.exit(main())
