"""Benchmark unattended learning in the ROS graph: sim.launch.xml at real time, drive resets.

Each session is the shipped simulated graph (sim_node, perception_node, learner_node over DDS,
from dock_bringup's sim.launch.xml with its sim.yaml) at `--real-time-factor` (1: real time),
or with `--robot serial` serial_sim.launch.xml (driver_node drives sim_node's virtual Roomba
with Open Interface bytes over a pseudo-terminal, in real time: the virtual Roomba runs on the
wall clock),
with `reset:=drive` (the robot drives itself to every start; the wall solid) or
`reset:=teleport` (sim_node puts it at a new start), and 20 greedy evaluation trials after every
5 learning trials. A session ends at the first evaluation of 90% or after `--trials` learning
trials. `--preset` names the start distribution of sim_node's first start and teleports and of
the drive reset's targets (`start_preset` of both; `wide` as in sim.yaml, or `vicinity`, the
Fig. 5 world). A probe in the session's ROS domain follows dock/trial and sim/ground_truth;
sim_node's log says whether it ever moved the robot itself.

Measured per session, in robot (simulated) time: the minutes until an evaluation first reaches
90%, all of them and those of learning (each learning trial and the reset after it, what a
session without evaluations would take: the paper's measure, 29 minutes for its 28 trials);
each reset's time (a trial's end to the next start); the reached starts (true distance and
bearing at each start, against the start distribution); RESET_FAILED events (each would need a
person) and teleports. Prints a Markdown table, writes results/bench/reset_graph.json
(reset_graph_serial.json) and, with --docs, the table into docs/unattended.md between its
`bench_reset graph` (`bench_reset graph serial`) markers.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import pathlib
import time
from typing import Any

import numpy as np
import yaml
from scipy import stats

from bench_reset import write_docs
from benchlib import OUT, ROOT, table, write
from dock_interfaces.msg import TrialEvent
from dock_learning.algorithms import label
from dock_task.starts import START_PRESETS

ALGORITHMS = ('lspi_plus_known_task', 'lspi_plus')
"""LSPI+ knowing the task (learner_node's default) and the paper's LSPI+ (learning the rewards)."""
EVAL_EVERY, EVAL_TRIALS = 5, 20
TARGET = 0.9
STARTED, DOCKED = TrialEvent.OUTCOME_STARTED, TrialEvent.OUTCOME_DOCKED
RESET_FAILED, INTERRUPTED = TrialEvent.OUTCOME_RESET_FAILED, TrialEvent.OUTCOME_INTERRUPTED
LAUNCH = {'sim': 'sim.launch.xml', 'serial': 'serial_sim.launch.xml'}
"""The graph of each --robot: the simulated robot, or the virtual Roomba through driver_node."""
NAME = {'sim': 'graph', 'serial': 'graph serial'}
"""A run's default name per --robot: its docs markers, and (as reset_<name>) its JSON and
folder."""


def run_file(name: str) -> str:
    """results/bench/<this>.json and the sessions' folder results/bench/<this>/ of a run."""
    return f"reset_{name.replace(' ', '_')}"


def trial_ends(events: list[dict[str, Any]], interrupted: bool = True) -> list[dict[str, Any]]:
    """The events that end a trial, in order; an interrupted trial's too unless not asked."""
    skip = (STARTED, RESET_FAILED) + (() if interrupted else (INTERRUPTED,))
    return [e for e in events if e['outcome'] not in skip]


@dataclasses.dataclass
class Session:
    """One graph's record: trial events and ground truth, in sim time."""

    events: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    truth: list[tuple[float, float, float]] = dataclasses.field(default_factory=list)
    """(stamp, alpha, distance) of sim/ground_truth, thinned to one per simulated second."""
    evaluations: list[dict[str, Any]] = dataclasses.field(default_factory=list)

    def on_trial(self, msg) -> None:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.events.append({'trial': msg.trial, 'outcome': msg.outcome, 'stamp': stamp,
                            'learning': msg.learning, 'steps': msg.steps,
                            'reason': msg.reason})
        # An evaluation block ends with every EVAL_TRIALS-th evaluation trial run to its end.
        block = [e for e in trial_ends(self.events, interrupted=False) if not e['learning']]
        if block and block[-1] is self.events[-1] and len(block) % EVAL_TRIALS == 0:
            last = block[-EVAL_TRIALS:]
            self.evaluations.append({
                'learning_trials': self.learning_trials(),
                'success': sum(e['outcome'] == DOCKED for e in last) / EVAL_TRIALS,
                'robot_s': stamp, 'learning_robot_s': self.learning_s(stamp)})

    def on_truth(self, msg) -> None:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if not self.truth or stamp - self.truth[-1][0] >= 0.1:
            self.truth.append((stamp, msg.alpha, msg.distance))

    def learning_s(self, now: float) -> float:
        """Robot time of the learning trials and the resets after them, until now."""
        starts = [e for e in self.events if e['outcome'] == STARTED]
        total = starts[0]['stamp'] if starts else now
        for start, following in zip(starts, starts[1:] + [None]):
            if start['learning']:
                total += (following['stamp'] if following else now) - start['stamp']
        return total

    def learning_trials(self) -> int:
        return sum(e['learning'] for e in trial_ends(self.events))


def run_session(algorithm: str, reset: str, seed: int, trials: int, rtf: float, robot: str,
                preset: str, domain: int, out: pathlib.Path, max_wall_s: float
                ) -> dict[str, Any]:
    """One graph until 90% or `trials` learning trials; what it measured."""
    from dock_interfaces.msg import DockObservation
    from dock_ros.qos import TRIAL_QOS
    from dock_sim.bringup import exit_on_signals, graph_env, launch_file, start_launch, stop_all
    from dock_sim.ros_probe import Probe

    # On Ctrl-C the pool terminates its workers with SIGTERM, which would kill this one before
    # the `finally` below stops the session's nodes (in process groups of their own): orphans.
    exit_on_signals()

    out.mkdir(parents=True, exist_ok=True)
    launch = launch_file(LAUNCH[robot])
    params = yaml.safe_load((launch.parents[1] / 'config' / 'sim.yaml').read_text())
    params['/**/learner']['ros__parameters'].update(eval_every=EVAL_EVERY,
                                                    eval_trials=EVAL_TRIALS,
                                                    start_preset=preset)
    # The sim's teleports and first start, and the drive reset's targets, from one preset.
    params['/**/sim']['ros__parameters']['start_preset'] = preset
    (out / 'params.yaml').write_text(yaml.safe_dump(params))
    record = Session()
    probe = Probe(domain, 'bench_reset_graph', use_sim_time=True)
    probe.node.create_subscription(TrialEvent, 'dock/trial', record.on_trial, TRIAL_QOS)
    probe.node.create_subscription(DockObservation, 'sim/ground_truth', record.on_truth, 100)
    args = {'algorithm': algorithm, 'seed': seed, 'reset': reset,
            'checkpoint_dir': str(out / 'checkpoint'), 'params_file': str(out / 'params.yaml')}
    if robot == 'serial':
        (out / 'virtual_roomba').unlink(missing_ok=True)
        args['serial_link'] = str(out / 'virtual_roomba')
    else:
        args['real_time_factor'] = rtf
    processes, _ = start_launch(launch, args, graph_env(domain), out)
    start = time.monotonic()
    why = 'the wall-clock limit'
    try:
        while time.monotonic() - start < max_wall_s:
            probe.spin_for(0.5)
            if record.evaluations and record.evaluations[-1]['success'] >= TARGET:
                why = f'an evaluation of {TARGET:.0%}'
                break
            if record.learning_trials() >= trials and record.evaluations and (
                    record.evaluations[-1]['learning_trials'] >= trials):
                why = f'{trials} learning trials'
                break
            dead = [p.name for p in processes if p.poll() is not None]
            if dead:
                why = f'{dead} exited'
                break
    finally:
        stop_all(processes)
        probe.close()
    sim_log = (out / 'sim.log').read_text() if (out / 'sim.log').exists() else ''
    reached = next((e for e in record.evaluations if e['success'] >= TARGET), None)
    ends = trial_ends(record.events)
    starts = {e['trial']: e for e in record.events if e['outcome'] == STARTED}
    resets = [starts[e['trial'] + 1]['stamp'] - e['stamp'] for e in ends
              if e['trial'] + 1 in starts]
    truth = np.array(record.truth) if record.truth else np.zeros((0, 3))
    at_start = [truth[np.argmin(np.abs(truth[:, 0] - s['stamp']))] for s in starts.values()
                if truth.size]
    return {'algorithm': algorithm, 'reset': reset, 'seed': seed, 'robot': robot,
            'real_time_factor': rtf, 'preset': preset,
            'stopped_at': why, 'wall_s': time.monotonic() - start,
            'robot_s': record.truth[-1][0] if record.truth else 0.0,
            'to_90_robot_s': reached and reached['robot_s'],
            'to_90_learning_robot_s': reached and reached['learning_robot_s'],
            'learning_trials': record.learning_trials(), 'evaluations': record.evaluations,
            'reset_s': resets,
            'reached_starts': [{'alpha': float(a), 'distance': float(d)}
                               for _, a, d in at_start],
            'reset_failed': [e['reason'] for e in record.events
                             if e['outcome'] == RESET_FAILED],
            'teleports': sim_log.count('new start at'), 'events': record.events}


def row(s: dict[str, Any]) -> list[Any]:
    """A session's row of the table."""
    starts = START_PRESETS[preset_of(s)]
    low, high = starts.start_distance_m
    resets = np.array(s['reset_s'])
    reached = s['reached_starts'][1:]  # the first start is the sim's, not a reset's
    alpha = np.array([r['alpha'] for r in reached])
    distance = np.array([r['distance'] for r in reached])
    bound = math.radians(starts.start_alpha_deg)
    minutes = ['-' if s[k] is None else f'{s[k] / 60:.1f}'
               for k in ('to_90_robot_s', 'to_90_learning_robot_s')]
    drive = s['reset'] == 'drive' and resets.size
    ends = trial_ends(s['events'])
    # learner_node's reason for a trial a bump ended (dock_learning.online: docked or missed).
    bumps = [e['outcome'] == DOCKED for e in ends if '(bumper)' in e['reason']]
    return [
        label(s['algorithm']), s['reset'], s['seed'], *minutes, s['learning_trials'],
        ' '.join(f"{e['success']:.2f}" for e in s['evaluations']),
        f'{len(bumps)} of {len(ends)} ({sum(bumps)} / {len(bumps) - sum(bumps)})',
        f'{np.median(resets):.1f} / {np.percentile(resets, 95):.1f}' if drive else '-',
        (f'{distance.min():.2f}-{distance.max():.2f} m, {np.degrees(alpha.min()):.0f} to '
         f'{np.degrees(alpha.max()):.0f} deg (KS p '
         f'{stats.kstest(distance, stats.uniform(low, high - low).cdf).pvalue:.2f}, '
         f'{stats.kstest(alpha, stats.uniform(-bound, 2 * bound).cdf).pvalue:.2f})')
        if drive and alpha.size > 1 else 'the distribution itself',
        len(s['reset_failed']), s['teleports'], f"{s['robot_s'] / 60:.0f}",
        f"{s['wall_s'] / 60:.0f}"]


HEADER = ['learner', 'reset', 'seed', 'robot min to 90%', 'learning robot min to 90%',
          'learning trials', 'evaluations (20 greedy trials each)',
          'trials ended by a bump (docked / missed)', 'reset s (median / p95)',
          'reached starts (distance, alpha)', 'RESET_FAILED', 'teleports by the sim',
          'robot min', 'wall min']


def preset_of(s: dict[str, Any]) -> str:
    """A session's start preset (sessions measured before --preset used wide)."""
    return s.get('preset', 'wide')


def render(results: dict[str, Any]) -> str:
    robot = results.get('robot', 'sim')
    resets = ' and '.join(dict.fromkeys(s['reset'] for s in results['sessions']))
    presets = ' and '.join(dict.fromkeys(preset_of(s) for s in results['sessions']))
    return table(f"{LAUNCH[robot]} at real_time_factor {results['real_time_factor']:g}, "
                 f"{resets} resets, start preset {presets}, until {TARGET:.0%} or "
                 f"{results['trials']} learning trials", HEADER,
                 [row(s) for s in results['sessions']])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--algorithms', default=','.join(ALGORITHMS),
                        help='comma-separated learners (dock_learning.algorithms)')
    parser.add_argument('--resets', default='drive,teleport', help='comma-separated of drive, '
                        'teleport')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--trials', type=int, default=30, help='learning trials at most')
    parser.add_argument('--real-time-factor', type=float, default=1.0,
                        help='with --robot sim (the virtual Roomba runs in real time)')
    parser.add_argument('--robot', choices=sorted(LAUNCH), default='sim',
                        help='sim: sim.launch.xml; serial: serial_sim.launch.xml, the virtual '
                        'Roomba through driver_node')
    parser.add_argument('--preset', choices=sorted(START_PRESETS), default='wide',
                        help="the starts of sim_node's teleports and first start and of the "
                        'drive reset (start_preset); vicinity: the Fig. 5 world')
    parser.add_argument('--jobs', type=int, default=2, help='sessions run at once')
    parser.add_argument('--max-wall-s', type=float, default=7200.0,
                        help='a session stops after this long whatever happened')
    parser.add_argument('--table', metavar='JSON', help='only print (and with --docs write) '
                        "the table of an earlier run's JSON")
    parser.add_argument('--docs', action='store_true', help='write the table into '
                        'docs/unattended.md')
    parser.add_argument('--name', help="the run's name: its JSON results/bench/reset_<name>"
                        ".json, its sessions' folder and its docs markers (default: graph, "
                        'with --robot serial graph serial; spaces become _ in file names)')
    args = parser.parse_args()
    if args.table:
        results = json.loads(pathlib.Path(args.table).read_text())['results']
    else:
        from dock_sim.bringup import exit_on_signals, next_domain_id
        exit_on_signals()
        rtf = 1.0 if args.robot == 'serial' else args.real_time_factor
        name = args.name or NAME[args.robot]
        out = OUT / run_file(name)
        tasks = [(algorithm, reset, args.seed, args.trials, rtf, args.robot, args.preset,
                  next_domain_id(), out / f'{algorithm}-{reset}', args.max_wall_s)
                 for reset in args.resets.split(',') for algorithm in args.algorithms.split(',')]
        # Sessions in processes of their own (forked before any rclpy), each in its own domain.
        with multiprocessing.get_context('fork').Pool(args.jobs) as pool:
            sessions = pool.starmap(run_session, tasks)
        results = {'robot': args.robot, 'name': name, 'real_time_factor': rtf,
                   'trials': args.trials, 'sessions': sessions}
    text = render(results)
    print(text)
    # A JSON written before runs had names is named by its robot.
    name = results.get('name', NAME[results.get('robot', 'sim')])
    if not args.table:
        print(f'wrote {write(run_file(name), results).relative_to(ROOT)}')
    if args.docs:
        write_docs(name, text)


if __name__ == '__main__':
    main()
