"""make soak: a learning session under a storm of faults, against the same session undisturbed.

Two sessions run side by side, each in a ROS domain of its own, on the serial-sim graph (the
launch file serial_sim.launch.xml: sim_node with a virtual Roomba on a pseudo-terminal,
driver_node speaking the Open Interface to it, perception_node, learner_node with a
checkpoint), with the same seed. Between driver_node and the virtual Roomba sits a serial
relay (dock_sim.serial_relay): the link driver_node opens is the relay's, so the soak can drop
and restore it and inject garbage bytes as a failing Bluetooth link would. In the disturbed
session, a schedule drawn from the seed kills and restarts every node (SIGKILL and SIGTERM),
drops and restores the link, injects garbage, publishes corrupt and oversized images, and
bursts of observations stamped 8 s in the future.

Measured and printed (and written to results/soak/soak.json; `--table` puts its table in
docs/reliability.md, which says what each figure means):
- samples lost: learning transitions the learner acted on (dock/transition) that are not in
  its journal (must be 0), beside both counts and the samples of the agent the journal
  resumes;
- the longest time the simulated robot moved (sim/ground_truth) with no cmd_vel since (must
  stay under the 0.5 s watchdog plus one 0.1 s tick; an upper bound at the truth's 0.1 s
  period), and, for information, with only stop commands since;
- restarts survived: every restarted node was running again when next looked at;
- the final greedy success of each session's agent in dock_sim (500 trials), the disturbed
  one against the undisturbed one's 95% interval over its trials: the 2.5th to 97.5th
  percentile of the success of agents taught bootstrap resamples of the undisturbed session's
  trials (`--resamples`), the spread of a session like it; the evaluation's own Wilson
  interval, which holds its sampling error only, is printed beside it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time
from typing import Any

import numpy as np
import yaml
from dock_interfaces.msg import DockObservation, Transition, TrialEvent
from dock_learning.algorithms import label
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist
from rclpy.event_handler import SubscriptionEventCallbacks
from sensor_msgs.msg import Image

from dock_sim.bringup import (exit_on_signals, graph_env, launch_file, next_domain_id, Process,
                              start_launch, stop_all)
from dock_sim.launch_xml import find_package_share
from dock_sim.ros_probe import Probe
from dock_sim.serial_relay import SerialRelay

ROOT = pathlib.Path(__file__).resolve().parents[1]
FAULTS = ('kill_learner', 'kill_perception', 'kill_driver', 'kill_sim', 'link_drop',
          'garbage', 'bad_images', 'future_observations')


TELEPORT_S = 1.0
"""After a trial end, the simulator puts the robot at a new start: no motion is judged so long."""

SIM_START_S = 3.0
"""After a simulator restart, its first pose and the resets it makes for the trial ends it
finds on dock/trial (transient-local) are teleports, not motion: judged again after this."""


def _received_s(info: dict) -> float:
    """When the middleware received a message (system clock).

    The probe's own delays, spinning the other session, do not stretch what it measures.
    """
    return info['received_timestamp'] * 1e-9


@dataclasses.dataclass
class Watch:
    """What the soak's probe measures on one session's topics (receive times, system clock)."""

    start_s: float = dataclasses.field(default_factory=time.time)
    last_cmd_s: float = -math.inf
    last_moving_cmd_s: float = -math.inf
    last_truth: tuple[float, float, float] | None = None
    truth_stamp_ns: int = 0
    judge_from_s: float = -math.inf
    sim_restarted_s: float | None = None
    """When the simulator was restarted: a pose received later is the new one's first."""
    longest_uncommanded_s: float = 0.0
    longest_uncommanded_at_s: float | None = None
    longest_after_stop_s: float = 0.0
    longest_after_stop_at_s: float | None = None
    outages: list[tuple[float, float]] = dataclasses.field(default_factory=list)
    """Serial-link outages made by the soak, (from, to) on the system clock."""
    longest_outside_outage_s: float = 0.0
    """As longest_uncommanded_s, with motion during an outage not judged and motion after one
    counted from the link's return at the earliest: while the link is down no driver can reach
    the robot, which runs its last wheel command (the Open Interface has no watchdog)."""
    longest_outside_outage_at_s: float | None = None
    cmd_matches: int = 0
    """cmd_vel publishers this probe has matched so far (the subscription's total count)."""
    cmd_matches_wanted: int = 1
    """cmd_matches once the newest learner is matched (the first at the start; one more after
    each restart). Until then its commands reach the driver but not this probe, so no pose is
    judged."""
    cmd_since_match: bool = False
    """A command has arrived since the newest learner was matched. Until one does, the robot
    may still run on that learner's commands from before the match, unseen here: no pose is
    judged (the learner sends a command every 0.1 s, so this is one command period)."""
    longest_cmd_gap_s: float = 0.0
    longest_truth_gap_s: float = 0.0
    learning_transitions: set = dataclasses.field(default_factory=set)
    ended_learning_trials: set = dataclasses.field(default_factory=set)

    def on_cmd(self, msg: Twist, info: dict) -> None:
        now = _received_s(info)
        if self.last_cmd_s > -math.inf:
            self.longest_cmd_gap_s = max(self.longest_cmd_gap_s, now - self.last_cmd_s)
        self.last_cmd_s = now
        self.cmd_since_match = True
        if msg.linear.x != 0.0 or msg.angular.z != 0.0:
            self.last_moving_cmd_s = self.last_cmd_s

    def on_truth(self, msg: DockObservation, info: dict) -> None:
        now = _received_s(info)
        self.truth_stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self.sim_restarted_s is not None and now > self.sim_restarted_s:
            # Poses of the killed simulator still queued came before; this is a new start.
            self.sim_restarted_s, self.last_truth = None, None
            self.judge_from_s = max(self.judge_from_s, now + SIM_START_S)
        if self.last_truth is not None:
            self.longest_truth_gap_s = max(self.longest_truth_gap_s, now - self.last_truth[0])
        if (self.last_truth is not None and now >= self.judge_from_s
                and self.cmd_matches >= self.cmd_matches_wanted and self.cmd_since_match):
            t0, alpha0, distance0 = self.last_truth
            if abs(msg.distance - distance0) > 2e-4 or abs(msg.alpha - alpha0) > 2e-4:
                # Moved since t0 with no command at all since then: measured from the newest,
                # and apart, outside outages from the newest of it and the link's return.
                if self.last_cmd_s < t0:
                    if now - self.last_cmd_s > self.longest_uncommanded_s:
                        self.longest_uncommanded_s = now - self.last_cmd_s
                        self.longest_uncommanded_at_s = now - self.start_s
                    if not any(a <= now <= b for a, b in self.outages):
                        since = max([self.last_cmd_s] + [b for _, b in self.outages if b < now])
                        if now - since > self.longest_outside_outage_s:
                            self.longest_outside_outage_s = now - since
                            self.longest_outside_outage_at_s = now - self.start_s
                # Moved since t0 though every command since then said stop.
                if (self.last_moving_cmd_s < t0
                        and now - self.last_moving_cmd_s > self.longest_after_stop_s):
                    self.longest_after_stop_s = now - self.last_moving_cmd_s
                    self.longest_after_stop_at_s = now - self.start_s
        self.last_truth = (now, msg.alpha, msg.distance)

    def link_outage(self, start_s: float, end_s: float) -> None:
        self.outages.append((start_s, end_s))

    def on_cmd_matched(self, status: Any) -> None:
        if self.cmd_matches < self.cmd_matches_wanted <= status.total_count:
            self.cmd_since_match = False
        self.cmd_matches = status.total_count

    def learner_restarted(self) -> None:
        """A new learner starts: its commands are unseen here until it is matched."""
        self.cmd_matches_wanted = self.cmd_matches + 1

    def on_transition(self, msg: Transition) -> None:
        if msg.learning:
            self.learning_transitions.add((msg.trial, msg.step))

    def on_trial(self, msg: TrialEvent, info: dict) -> None:
        if msg.outcome != TrialEvent.OUTCOME_STARTED:
            self.judge_from_s = max(self.judge_from_s, _received_s(info) + TELEPORT_S)
            if msg.learning:
                self.ended_learning_trials.add(msg.trial)


class Session:
    """One serial-sim graph with a relay in the link, watched by a probe."""

    def __init__(self, name: str, out: pathlib.Path, args: argparse.Namespace,
                 params_file: pathlib.Path) -> None:
        self.name, self.out = name, out
        # Each soak learns from scratch: a checkpoint left by an earlier one would be resumed.
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir(parents=True)
        self.domain = next_domain_id()
        self.env = graph_env(self.domain)
        self.robot_link = out / 'virtual_roomba'
        self.driver_link = out / 'relay'
        self.checkpoint = out / 'checkpoint'
        self.relay = SerialRelay(self.robot_link, self.driver_link,
                                 np.random.default_rng(args.seed + 1))
        self.launch_args = {'serial_link': str(self.robot_link),
                            'driver_port': str(self.driver_link), 'seed': args.seed,
                            'algorithm': args.algorithm, 'checkpoint_dir': str(self.checkpoint),
                            'params_file': str(params_file)}
        self.processes: dict[str, Process] = {}
        self.restarts = 0
        self.survived = 0
        self.exits: list[dict[str, object]] = []
        """How each killed node ended: name, signal, exit code."""
        self._restarted: set[str] = set()
        self.probe = Probe(self.domain, f'soak_{name}')
        self.watch = Watch()
        node = self.probe.node
        node.create_subscription(Twist, 'cmd_vel', self.watch.on_cmd, 100,
                                 event_callbacks=SubscriptionEventCallbacks(
                                     matched=self.watch.on_cmd_matched))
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
            code = old.wait(10.0)
        except subprocess.TimeoutExpired:
            code = None
        old.stop()
        self.exits.append({'node': name, 'signal': signal.Signals(sig).name, 'exit': code})
        if name == 'sim':
            self.robot_link.unlink(missing_ok=True)
            self.watch.sim_restarted_s = time.time()
        if name == 'learner':
            self.watch.learner_restarted()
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
        now = time.time()  # the clock of the probe's receive stamps
        session.watch.link_outage(now, now + seconds)
        return f'serial link dropped for {seconds:.1f} s'
    if fault == 'garbage':
        n = int(rng.integers(50, 2000))
        session.relay.garbage(n)
        return f'{n} garbage bytes to the driver'
    if fault == 'bad_images':
        # 2000x1500 bgr8 (9 MB) still fits the graph's shared-memory segment, so it reaches
        # perception_node, which must refuse it against its 640x480 camera_info.
        for width, height, encoding, size in ((640, 480, 'bgr8', 1000),
                                              (640, 480, 'bgra8', 640 * 480 * 4),
                                              (2000, 1500, 'bgr8', 2000 * 1500 * 3)):
            msg = Image(width=width, height=height, encoding=encoding, step=width * 3,
                        data=rng.integers(0, 256, size, dtype=np.uint8).tobytes())
            msg.header.frame_id = 'camera_optical_frame'
            session.image_pub.publish(msg)
        return 'a short, a bgra8 and a 2000x1500 image'
    if fault == 'future_observations':
        # 8 s ahead of the graph's clock (sim time, from sim/ground_truth's stamps).
        stamp = session.watch.truth_stamp_ns + 8_000_000_000
        for _ in range(20):
            msg = DockObservation(visible=True, alpha=0.05, distance=1.0)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            session.observation_pub.publish(msg)
        return '20 observations stamped 8 s in the future'
    raise ValueError(fault)


def soak_params(out: pathlib.Path) -> pathlib.Path:
    """The simulated graphs' parameter file with the learner's evaluation trials off.

    The sessions only learn: their agents are evaluated afterwards in dock_sim, many more
    trials than the graph could run, the same starts for both.
    """
    params = yaml.safe_load((find_package_share('dock_bringup') / 'config' / 'sim.yaml')
                            .read_text(encoding='utf-8'))
    params['/**/learner']['ros__parameters']['eval_every'] = 0
    path = out / 'params.yaml'
    path.write_text(yaml.safe_dump(params), encoding='utf-8')
    return path


def journal_keys(checkpoint: pathlib.Path) -> set[tuple[int, int]]:
    """(trial, step) of every journaled sample, steps counted per trial as the learner does."""
    keys, steps = set(), {}
    path = checkpoint / 'samples.jsonl'
    if not path.exists():
        return keys
    for line in path.read_text(encoding='utf-8', errors='replace').splitlines():
        try:
            sample = json.loads(line)
        except json.JSONDecodeError:
            continue
        if not isinstance(sample, dict) or not isinstance(sample.get('trial'), int):
            continue
        trial = sample['trial']
        steps[trial] = steps.get(trial, 0) + 1
        keys.add((trial, steps[trial]))
    return keys


def fresh_agent(algorithm: str, seed: int) -> Any:
    """The learner's agent before it has learned anything, as learner_node makes it."""
    from dock_learning.algorithms import make_agent
    from dock_learning.online import TrialConfig
    config = TrialConfig()
    return make_agent(algorithm, config.observation_low, config.observation_high, 2,
                      np.random.default_rng(seed), config.reward_model)


def final_agent(checkpoint: pathlib.Path, algorithm: str, seed: int) -> tuple[Any, dict]:
    """The session's agent as a learner restarted on its checkpoint would resume it.

    The journal is the truth: the samples of a trial cut short at the end, which agent.npz
    never saw, are replayed. Returns the agent and what the checkpoint held.
    """
    from dock_learning.online import Checkpoint, OnlineTrials, TrialConfig
    reports: list[str] = []
    store = Checkpoint(checkpoint, lambda kind, message: reports.append(message))
    trials = OnlineTrials.resume(store, fresh_agent(algorithm, seed), TrialConfig())
    held = {'journal_lines_unusable': len(store.skipped_lines),
            'samples_learned': trials.agent.steps, 'checkpoint_reports': reports}
    store.close()
    return trials.agent, held


def greedy_success(agent: Any, trials: int, seed: int) -> float:
    """An agent's greedy success in dock_sim's world (the sim_node's configuration)."""
    from dock_learning.experiment import evaluate
    from dock_sim import make_env
    env = make_env(seed=seed)
    return float(evaluate(env, agent, trials, seed, env.config.max_steps)[0])


def resampled_success(checkpoint: pathlib.Path, algorithm: str, seed: int, eval_trials: int,
                      resamples: int, jobs: int = 2) -> list[float]:
    """Greedy success of agents taught bootstrap resamples of a session's trials.

    Each resample draws as many of the session's ended trials as it has, with repetition, and
    teaches a fresh agent their journaled samples, trial by trial as the learner did; each agent
    is judged as the session's own is (the same starts). The spread is that of the success of a
    session like this one: which trials it happened to see, and the evaluation's sampling.
    """
    from dock_learning.online import Checkpoint
    store = Checkpoint(checkpoint, lambda kind, message: None)
    ended = {t['trial'] for t in store.trials()}
    by_trial: dict[int, list[dict]] = {}
    for sample in store.samples():
        if sample['trial'] in ended:
            by_trial.setdefault(sample['trial'], []).append(sample)
    store.close()
    trials = [by_trial[t] for t in sorted(by_trial)]
    rng = np.random.default_rng([seed, 2])
    draws = [rng.integers(0, len(trials), len(trials)) for _ in range(resamples)]
    tasks = [([dict(s, trial=k) for k, i in enumerate(draw) for s in trials[i]], algorithm,
              seed, eval_trials) for draw in draws]
    if jobs <= 1:
        return [_resample_success(*task) for task in tasks]
    # Forked: a worker finds this module's function where the parent has it (a spawned one
    # would import it anew, and the soak is a script, not a module on the path). The workers
    # run numpy alone, none of the rclpy and DDS the parent has run.
    with multiprocessing.get_context('fork').Pool(jobs) as pool:
        return pool.starmap(_resample_success, tasks)


def _resample_success(samples: list[dict], algorithm: str, seed: int, eval_trials: int) -> float:
    from dock_learning.online import teach
    agent = fresh_agent(algorithm, seed)
    teach(agent, samples, {s['trial'] for s in samples})
    return greedy_success(agent, eval_trials, seed + 100)


def wilson(p: float, n: int) -> tuple[float, float]:
    """The 95% Wilson interval of a success fraction p over n trials."""
    z = 1.96
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


ROWS = (
    ('learning_trials', 'learning trials ended (dock/trial)'),
    ('transitions_acted_on', 'learning transitions acted on (dock/transition)'),
    ('samples_journaled', 'samples journaled (samples.jsonl)'),
    ('samples_lost', 'samples lost (acted on, not journaled)'),
    ('samples_learned', 'samples in the final agent (journal replayed)'),
    ('journal_lines_unusable', 'journal lines unusable'),
    ('longest_uncommanded_motion_s', 'longest motion with no cmd_vel since, s'),
    ('longest_uncommanded_outside_outages_s',
     'the same, outside serial-link outages (counted from the link back), s'),
    ('longest_motion_after_stop_s', 'longest motion with only stops since, s'),
    ('longest_cmd_vel_gap_s', 'longest gap between two cmd_vel, s'),
    ('longest_ground_truth_gap_s', 'longest gap between two poses, s'),
    ('restarts', 'nodes killed and restarted'),
    ('restarts_survived', 'restarts survived'),
    ('sigterm_exits_not_0', 'SIGTERM exits other than 0'),
    ('greedy_success', 'greedy success in dock_sim'),
    ('greedy_success_ci95', '95% interval of the evaluation (Wilson)'),
    ('greedy_success_trials_ci95', "95% interval over the session's trials (bootstrap)"),
)
"""The table's rows: a key of soak.json's sessions and what it means."""

TABLE_BEGIN = '<!-- soak table: written by scripts/soak.py --table results/soak/soak.json -->'
TABLE_END = '<!-- end of soak table -->'


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f'{value:.3f}'
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], float):
        return '[' + ', '.join(f'{v:.3f}' for v in value) + ']'
    return str(value)


def table(results: dict[str, Any]) -> str:
    """The Markdown table of a soak's results, with what was run and the verdict."""
    calm, chaos = results['calm'], results['chaos']
    lines = ['| | undisturbed | chaos |', '|---|---|---|']
    lines += [f'| {label} | {_cell(calm.get(key, "-"))} | {_cell(chaos.get(key, "-"))} |'
              for key, label in ROWS]
    verdict = ', '.join(f'{k} {"yes" if v else "NO"}' for k, v in results['verdict'].items())
    return '\n'.join(lines) + (
        f"\n\n{len(results['faults'])} faults injected; verdict: {verdict}.")


def write_table(results: dict[str, Any], doc: pathlib.Path) -> None:
    """Put the table, the command and its settings between doc's soak-table markers."""
    text = doc.read_text(encoding='utf-8')
    begin, end = text.index(TABLE_BEGIN) + len(TABLE_BEGIN), text.index(TABLE_END)
    load = results['load_average']
    block = (f"\n`{results['command']}` on {results['date']} (commit {results['commit']}), "
             f"learner {label(results['algorithm'])}, "
             f"seed {results['seed']}, {results['trials']} learning trials per session, a "
             f"fault every {results['fault_every_s']} s on average, {results['eval_trials']} "
             f"greedy trials each; {results['wall_s']:.0f} s of wall time, load average "
             f"{load['mean']:.1f} (max {load['max']:.1f}) on {os.cpu_count()} cores.\n\n"
             f'{table(results)}\n')
    doc.write_text(text[:begin] + block + text[end:], encoding='utf-8')


def _commit() -> str:
    try:
        return subprocess.run(['git', 'describe', '--always', '--dirty'], cwd=ROOT,
                              check=True, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return 'unknown'


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--trials', type=int, default=60,
                        help='learning trials per session (default: 60)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the sessions and faults')
    parser.add_argument('--fault-every-s', type=float, default=20.0,
                        help='mean seconds between faults (default: 20)')
    # The known-task learner by default: the paper's-information LSPI+ ends some sessions
    # never docking whatever the faults (docs/reliability.md), which would make the comparison
    # of the two sessions' success a draw of its exploration, not a test of the faults.
    parser.add_argument('--algorithm', default='lspi_plus_known_task',
                        help='learner (default: lspi_plus_known_task)')
    parser.add_argument('--max-wall-s', type=float, default=3600.0,
                        help='give up after this long (default: 3600)')
    parser.add_argument('--eval-trials', type=int, default=500,
                        help='greedy trials of the final evaluation (default: 500)')
    parser.add_argument('--resamples', type=int, default=100,
                        help="bootstrap resamples of the undisturbed session's trials for its "
                             'interval of success (default: 100)')
    parser.add_argument('--out', type=pathlib.Path, default=ROOT / 'results' / 'soak')
    parser.add_argument('--table', type=pathlib.Path, metavar='SOAK_JSON',
                        help='run nothing: write the table of this soak.json into '
                             'docs/reliability.md')
    args = parser.parse_args()
    if args.table is not None:
        write_table(json.loads(args.table.read_text(encoding='utf-8')),
                    ROOT / 'docs' / 'reliability.md')
        return 0
    exit_on_signals()
    # The probes publish images as the graph's nodes do: whole, in shared memory.
    os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(
        find_package_share('dock_bringup') / 'config' / 'fastdds.xml')
    rng = np.random.default_rng(args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    params_file = soak_params(args.out)
    sessions = {name: Session(name, args.out / name, args, params_file)
                for name in ('calm', 'chaos')}
    log = []
    loads = []
    date = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
    commit = _commit()  # of the code that runs, before anything is committed during the soak
    start = time.monotonic()
    for session in sessions.values():
        session.watch.start_s = time.time()
    next_fault = start + 15.0 + rng.exponential(args.fault_every_s)
    next_load = start
    try:
        for session in sessions.values():
            session.start()
        while time.monotonic() - start < args.max_wall_s:
            for session in sessions.values():
                session.spin(0.05)
            if all(len(s.watch.ended_learning_trials) >= args.trials
                   for s in sessions.values()):
                break
            if time.monotonic() >= next_load:
                loads.append(os.getloadavg()[0])
                next_load += 10.0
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
    results = {'command': 'scripts/soak.py ' + ' '.join(sys.argv[1:]), 'date': date,
               'commit': commit, 'algorithm': args.algorithm, 'seed': args.seed,
               'trials': args.trials,
               'fault_every_s': args.fault_every_s, 'eval_trials': args.eval_trials,
               'wall_s': round(time.monotonic() - start, 1),
               'load_average': {'mean': float(np.mean(loads)), 'max': float(np.max(loads))},
               'faults': log}
    for name, session in sessions.items():
        journaled = journal_keys(session.checkpoint)
        acted = session.watch.learning_transitions
        agent, held = final_agent(session.checkpoint, args.algorithm, args.seed)
        success = greedy_success(agent, args.eval_trials, args.seed + 100)
        watch = session.watch
        results[name] = {
            'learning_trials': len(watch.ended_learning_trials),
            'transitions_acted_on': len(acted), 'samples_journaled': len(journaled),
            'samples_lost': len(acted - journaled), **held,
            'longest_uncommanded_motion_s': round(watch.longest_uncommanded_s, 3),
            'longest_uncommanded_motion_at_s': watch.longest_uncommanded_at_s,
            'longest_uncommanded_outside_outages_s': round(watch.longest_outside_outage_s, 3),
            'longest_uncommanded_outside_outages_at_s': watch.longest_outside_outage_at_s,
            'longest_motion_after_stop_s': round(watch.longest_after_stop_s, 3),
            'longest_motion_after_stop_at_s': watch.longest_after_stop_at_s,
            'longest_cmd_vel_gap_s': round(watch.longest_cmd_gap_s, 3),
            'longest_ground_truth_gap_s': round(watch.longest_truth_gap_s, 3),
            'restarts': session.restarts, 'restarts_survived': session.survived,
            'exits': session.exits,
            'sigterm_exits_not_0': sum(1 for e in session.exits
                                       if e['signal'] == 'SIGTERM' and e['exit'] != 0),
            'nodes_running_at_the_end': alive[name],
            'greedy_success': success,
            'greedy_success_ci95': wilson(success, args.eval_trials)}
    calm, chaos = results['calm'], results['chaos']
    resampled = resampled_success(sessions['calm'].checkpoint, args.algorithm, args.seed,
                                  args.eval_trials, args.resamples)
    calm['greedy_success_resampled'] = resampled
    calm['greedy_success_trials_ci95'] = [float(q) for q in np.percentile(resampled, [2.5, 97.5])]
    low, high = calm['greedy_success_trials_ci95']
    results['verdict'] = {
        'samples_lost_0': chaos['samples_lost'] == 0 and calm['samples_lost'] == 0,
        'uncommanded_under_0_6_s': chaos['longest_uncommanded_motion_s'] < 0.6,
        'uncommanded_outside_link_outages_under_0_6_s':
            chaos['longest_uncommanded_outside_outages_s'] < 0.6,
        'every_restart_survived': chaos['restarts'] == chaos['restarts_survived'],
        'success_within_calm_trials_ci95': low <= chaos['greedy_success'] <= high}
    (args.out / 'soak.json').write_text(json.dumps(results, indent=2))
    print(f'\n{table(results)}')
    return 0 if all(results['verdict'].values()) else 1


if __name__ == '__main__':
    sys.exit(main())
