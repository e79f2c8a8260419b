"""Benchmark unattended learning: drive resets against teleport resets, in robot time.

A session is the robot's side of the graph in a closed loop over dock_sim's world, in pure
Python at learner_node's cadence: `OnlineTrials` (observations at 10 Hz, a decision every
control period, the command every 0.1 s), `DriveReset` between trials (reset:=drive: the
robot is never moved by the world, the wall is solid, a bump during a trial ends it as
learner_node does on hazard/bumper: docked if dead-reckoned at the goal, else missed with the
fail reward) or a teleport to a new start (reset:=teleport). Observations are the true state,
visible when the camera preset sees the whole square, `--latency-s` after it (stamped with its
time, as perception's observations are with their frame's). Time is simulated robot time.

Per session of `--trials` learning trials (20 greedy evaluation trials after every 5):
reset time per trial, the reached starts against the start distribution, interventions (a
reset that failed, the robot then carried to a start), and the robot minutes until an
evaluation first reaches 90%: all of them (evaluations included), and those of learning (each
learning trial and the reset after it, what a session without evaluations would take: the
paper's measure, 29 minutes for its 28 trials). Prints a Markdown table, writes
results/bench/reset.json and, with --docs, the table into docs/unattended.md between its
markers.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import math
import multiprocessing
import os
import pathlib
import re
import time
from typing import Any

import numpy as np
from scipy import stats

from benchlib import ROOT, table, write
from dock_learning.algorithms import ALGORITHMS, label, make_agent
from dock_learning.online import OnlineTrials, TrialConfig, TrialEvent
from dock_learning.reset import DriveReset, ResetConfig
from dock_sim.camera import CAMERA_PRESETS
from dock_sim.render import Renderer, Scene
from dock_sim.robot import SimRobot
from dock_sim.world import WorldConfig
from dock_task.starts import START_PRESETS
from dock_task.task import Outcome, TaskConfig

TICK_S = 0.1
MODES = {'drive': None, 'drive_front': 10.0, 'teleport': None}
"""Reset modes: drive to starts of the distribution (position angles too), drive to its
distances and bearings within 10 deg of the wall's normal (where a round body can reach the
goal distance), or teleport (the wall scenery)."""
MAX_ROBOT_S = 4 * 3600.0
DOCS = ROOT / 'docs' / 'unattended.md'


ALGORITHMS_MEASURED = ('lspi_plus_known_task', 'lspi_plus')
"""LSPI+ knowing the task (learner_node's default) and the paper's LSPI+, which learns the
rewards it observes."""


def session(mode: str, seed: int, preset: str, camera: str, learning_trials: int,
            algorithm: str, goal_distance_m: float, latency_s: float = 0.0) -> dict[str, Any]:
    """One learning session; returns its trial log, resets and evaluations.

    latency_s: each observation reaches the learner and the reset this long after the state it
    shows (a multiple of the 0.1 s tick), stamped with that state's time, as perception's do.
    """
    rng = np.random.default_rng(seed)
    starts = START_PRESETS[preset]
    world = WorldConfig(**dataclasses.asdict(starts), goal_distance_m=goal_distance_m)
    model, field_deg = CAMERA_PRESETS[camera]
    renderer = Renderer(model, Scene(noise_std=0.0, max_field_deg=field_deg), rng)
    robot = SimRobot(world, rng, wall=mode != 'teleport')
    # A person puts the robot in front of the square for the session's first trial: its
    # first sighting with odometry is what DriveReset takes for the wall's normal.
    first = robot.reset()
    distance = math.hypot(first[0], first[1])
    robot.reset(np.array([distance, 0.0, math.pi + first[2] - math.atan2(-first[1],
                                                                          -first[0])]))
    task = TrialConfig(eval_every=5, eval_trials=20, goal_distance_m=goal_distance_m)
    agent = make_agent(algorithm, task.observation_low, task.observation_high, 2,
                       np.random.default_rng(seed + 1), reward_model=task.reward_model)
    trials = OnlineTrials(agent, task)
    view_deg = 80.0 if camera == 'fisheye' else 25.0
    reset = DriveReset(ResetConfig(view_alpha_deg=view_deg, position_deg=MODES[mode]), task,
                       starts, np.random.default_rng(seed + 2))
    t, tick = 0.0, 0
    learning_s = 0.0
    """Robot time of the learning trials and the resets after them (trials.learning holds
    from a trial's start until the next start)."""
    resetting, reset_t = False, 0.0
    resets, evaluations, log = [], [], []
    block: list[bool] = []
    to_90_s = to_90_learning_s = None
    interventions = 0
    bumped_trials: set[int] = set()
    pending: collections.deque = collections.deque()
    wall_start = time.perf_counter()

    def trial_events(events: list) -> None:
        nonlocal resetting, reset_t, to_90_s, to_90_learning_s
        for event in events:
            # Transitions (what learner_node publishes on dock/transition) and starts pass.
            if not isinstance(event, TrialEvent) or event.outcome == Outcome.STARTED:
                continue
            log.append({'trial': event.trial, 'outcome': event.outcome.name.lower(),
                        'learning': event.learning, 'steps': event.steps, 'end_s': t})
            if not event.learning:
                block.append(event.outcome == Outcome.DOCKED)
                if len(block) == task.eval_trials:
                    success = sum(block) / len(block)
                    evaluations.append({'learning_trials': trials.learning_trials,
                                        'success': success, 'robot_s': t,
                                        'learning_robot_s': learning_s})
                    if success >= 0.9 and to_90_s is None:
                        to_90_s, to_90_learning_s = t, learning_s
                    block.clear()
            if mode != 'teleport':
                reset.begin(t, event.outcome)
                resetting, reset_t = True, t
            else:
                robot.reset()

    while len(evaluations) < learning_trials // task.eval_every and t < MAX_ROBOT_S:
        pending.append((t, renderer.square_in_view(robot.pose), *robot.state()))
        seen_t, visible, alpha, distance = pending[0]
        if t - seen_t >= latency_s - 1e-9:
            pending.popleft()
        command = (0.0, 0.0)
        if resetting:
            status = reset.step(t, (visible, alpha, distance), tuple(robot.pose),
                                'bumper' if robot.bumper else None)
            command = status.command
            if status.done or status.failed:
                resetting = False
                x, y, _ = robot.pose
                resets.append({'duration_s': t - reset_t, 'failed': status.failed,
                               'attempts': reset.attempts, 'alpha': alpha,
                               'distance': distance,
                               'position_deg': math.degrees(math.atan2(y, x)),
                               'target': reset.target})
                if status.failed:
                    interventions += 1
                    robot.reset()
        else:
            hazard = 'bumper' if robot.bumper else None
            if hazard and trials.in_trial:
                bumped_trials.add(trials.trial)
            trial_events(trials.observe(seen_t, visible, alpha, distance, arrived=t, now=t))
            if not resetting and tick % round(task.control_period_s / TICK_S) == 0:
                trial_events(trials.decide(t))
            if trials.in_trial and visible and mode != 'teleport':
                # As OnlineTrials does for learner_node's reset: the normal from the first start.
                reset.locate(alpha, distance, tuple(robot.pose))
            if not resetting:
                # As learner_node: a bump in a trial ends it (dock_learning.online.command).
                command, events = trials.command(t, hazard=hazard)
                trial_events(events)
        robot.drive(*command, TICK_S)
        t += TICK_S
        if trials.learning:
            learning_s += TICK_S
        tick += 1
    return {'mode': mode, 'seed': seed, 'preset': preset, 'camera': camera,
            'algorithm': algorithm, 'goal_distance_m': goal_distance_m,
            'latency_s': latency_s, 'robot_s': t,
            'to_90_robot_s': to_90_s, 'to_90_learning_robot_s': to_90_learning_s,
            'evaluations': evaluations, 'resets': resets, 'interventions': interventions,
            'bumps_in_trials': len(bumped_trials), 'trials': log,
            'wall_s': time.perf_counter() - wall_start}


def summarise(sessions: list[dict[str, Any]], preset: str) -> dict[str, Any]:
    """Reset times, coverage of the start distribution, robot minutes to 90%."""
    starts = START_PRESETS[preset]
    low, high = starts.start_distance_m
    resets = [r for s in sessions for r in s['resets'] if not r['failed']]
    durations = np.array([r['duration_s'] for r in resets]) if resets else np.zeros(0)

    def minutes(key: str) -> list[float | None]:
        return [s[key] / 60 if s[key] is not None else None for s in sessions]

    def median(values: list[float | None]) -> float | None:
        """The median session's; None unless more than half the sessions reached 90%."""
        reached = [m for m in values if m is not None]
        return float(np.median(reached)) if len(reached) * 2 > len(values) else None

    total, learning = minutes('to_90_robot_s'), minutes('to_90_learning_robot_s')
    out = {'sessions': len(sessions), 'minutes_to_90': total,
           'minutes_to_90_median': median(total),
           'learning_minutes_to_90': learning,
           'learning_minutes_to_90_median': median(learning),
           'reached_90': sum(m is not None for m in total),
           'interventions': sum(s['interventions'] for s in sessions),
           'bumps_in_trials': sum(s['bumps_in_trials'] for s in sessions),
           'session_robot_minutes': float(np.median([s['robot_s'] for s in sessions]) / 60),
           'wall_s': float(sum(s['wall_s'] for s in sessions))}
    if durations.size:
        alpha = np.array([r['alpha'] for r in resets])
        distance = np.array([r['distance'] for r in resets])
        bound = math.radians(starts.start_alpha_deg)
        out.update({
            'resets': int(durations.size),
            'reset_s_median': float(np.median(durations)),
            'reset_s_p95': float(np.percentile(durations, 95)),
            'distance_range_m': [float(distance.min()), float(distance.max())],
            'alpha_range_deg': [float(np.degrees(alpha.min())),
                                float(np.degrees(alpha.max()))],
            'distance_ks_p': float(stats.kstest(distance, stats.uniform(
                low, high - low).cdf).pvalue),
            'alpha_ks_p': float(stats.kstest(alpha, stats.uniform(-bound, 2 * bound).cdf)
                                .pvalue),
            'position_range_deg': [float(min(r['position_deg'] for r in resets)),
                                   float(max(r['position_deg'] for r in resets))],
        })
    return out


def rows(summary: dict[str, Any]) -> list[list[Any]]:
    """The table's rows, one per (learner, camera, reset mode)."""
    out = []
    for key, s in summary.items():
        algorithm, camera, mode = key.split('/')
        out.append([
            label(algorithm), camera, mode, f"{s['reached_90']}/{s['sessions']}",
            *('-' if s[key] is None else f'{s[key]:.1f}'
              for key in ('minutes_to_90_median', 'learning_minutes_to_90_median')),
            f"{s['reset_s_median']:.1f} / {s['reset_s_p95']:.1f}" if 'resets' in s else '0',
            (f"{s['distance_range_m'][0]:.2f}-{s['distance_range_m'][1]:.2f} m, "
             f"{s['alpha_range_deg'][0]:.0f} to {s['alpha_range_deg'][1]:.0f} deg "
             f"(KS p {s['distance_ks_p']:.2f}, {s['alpha_ks_p']:.2f})") if 'resets' in s
            else 'the distribution itself',
            (f"{s['position_range_deg'][0]:.0f} to {s['position_range_deg'][1]:.0f} deg"
             if 'resets' in s else '-'),
            s['interventions'], s['bumps_in_trials'], f"{s['session_robot_minutes']:.0f}",
        ])
    return out


HEADER = ['learner', 'camera', 'reset', 'sessions reaching 90%', 'robot min to 90% (median)',
          'learning robot min to 90% (median)',
          'reset s (median / p95)', 'reached starts (distance, alpha)',
          'position angle of reached starts', 'interventions', 'bumps in trials',
          'session robot min']


def visibility(camera: str) -> dict[str, Any]:
    """Where the camera sees the whole square: the share of the state space, per distance.

    The state space on a 1 deg x 0.02 m grid (alpha -80..80 deg, distance 0.18..3 m), seen
    from the wall's normal (position angle 0).
    """
    model, field_deg = CAMERA_PRESETS[camera]
    renderer = Renderer(model, Scene(noise_std=0.0, max_field_deg=field_deg),
                        np.random.default_rng(0))
    alphas = np.radians(np.arange(-80, 81))
    distances = np.round(np.arange(0.18, 3.0001, 0.02), 2)
    seen = np.array([[renderer.square_in_view(np.array([d, 0.0, math.pi - a]))
                      for a in alphas] for d in distances])
    widest = {f'{d:g}': float(np.degrees(np.abs(alphas[seen[i]]).max()))
              if seen[i].any() else None
              for i, d in enumerate(distances) if d in (0.18, 0.3, 0.6, 1.0, 2.0, 3.0)}
    return {'fraction': float(seen.mean()), 'widest_alpha_deg_at_distance': widest}


def write_docs(name: str, text: str) -> None:
    """Put the table between the markers of docs/unattended.md that carry the run's name."""
    begin, end = f'<!-- bench_reset {name}: begin -->', f'<!-- bench_reset {name}: end -->'
    doc = DOCS.read_text()
    pattern = re.compile(re.escape(begin) + '.*?' + re.escape(end), re.S)
    if not pattern.search(doc):
        raise SystemExit(f'{DOCS} has no {begin} ... {end} section')
    DOCS.write_text(pattern.sub(lambda _: f'{begin}\n{text}{end}', doc))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seeds', type=int, default=5, help='sessions per configuration')
    parser.add_argument('--trials', type=int, default=30, help='learning trials per session')
    parser.add_argument('--preset', default='vicinity', choices=sorted(START_PRESETS))
    parser.add_argument('--cameras', default='fisheye', help='comma-separated camera presets')
    parser.add_argument('--modes', default=','.join(MODES), help='comma-separated of '
                        f'{", ".join(MODES)}')
    parser.add_argument('--algorithms', default=','.join(ALGORITHMS_MEASURED),
                        help='comma-separated learners (dock_learning.algorithms)')
    parser.add_argument('--goal-distance', type=float, default=TaskConfig.goal_distance_m,
                        help="the goal's distance, m (Table IV's by default; a camera that "
                        'cannot see the square there needs a farther one)')
    parser.add_argument('--latency-s', type=float, default=0.0,
                        help='observations reach the learner this long after their frame (a '
                        'multiple of 0.1 s; perception in a loaded graph: about 0.1)')
    parser.add_argument('--name', default='reset', help='results/bench/NAME.json')
    parser.add_argument('--table', metavar='JSON', help='only print (and with --docs write) '
                        "the tables of an earlier run's results/bench/NAME.json")
    parser.add_argument('--jobs', type=int, default=None,
                        help='sessions run at once (default: all cores)')
    parser.add_argument('--docs', action='store_true', help='write the table into '
                        'docs/unattended.md, between the markers named by --name')
    parser.add_argument('--visibility', action='store_true', help='only measure where each '
                        'camera preset sees the square; writes results/bench/camera_view.json')
    args = parser.parse_args()
    if not 0 <= args.latency_s <= 1 or abs(args.latency_s / TICK_S - round(
            args.latency_s / TICK_S)) > 1e-9:
        parser.error(f'--latency-s must be a multiple of {TICK_S} s in [0, 1], got '
                     f'{args.latency_s}')
    if args.visibility:
        views = {camera: visibility(camera) for camera in CAMERA_PRESETS}
        print(table('share of the state space with the whole square in view (position 0)',
                    ['camera', 'share', 'widest |alpha| at 0.18 / 0.3 / 0.6 / 1 / 2 / 3 m'],
                    [[camera, f"{v['fraction']:.3f}", ' / '.join(
                        '-' if w is None else f'{w:.0f}'
                        for w in v['widest_alpha_deg_at_distance'].values())]
                     for camera, v in views.items()]))
        write('camera_view', views)
        return
    if args.table:
        results = json.loads(pathlib.Path(args.table).read_text())['results']
    else:
        algorithms = args.algorithms.split(',')
        unknown = sorted(set(algorithms) - set(ALGORITHMS))
        if unknown:
            parser.error(f'unknown learner(s) {unknown}; known: {", ".join(ALGORITHMS)}')
        results = measure(args, algorithms)
    text = render(results)
    print(text)
    if not args.table:
        print(f'wrote {write(args.name, results).relative_to(ROOT)}')
    if args.docs:
        write_docs(args.name, text)
        print(f'wrote {pathlib.Path(DOCS).relative_to(ROOT)}')


def measure(args: argparse.Namespace, algorithms: list[str]) -> dict[str, Any]:
    """Every configuration's sessions and their summaries, as results/bench/NAME.json holds."""
    configs = [(algorithm, camera, mode) for algorithm in algorithms
               for camera in args.cameras.split(',') for mode in args.modes.split(',')]
    tasks = [(mode, seed, args.preset, camera, args.trials, algorithm, args.goal_distance,
              args.latency_s)
             for algorithm, camera, mode in configs for seed in range(args.seeds)]
    # Sessions are independent: one per core, each single-threaded (dock_learning sets BLAS).
    with multiprocessing.Pool(args.jobs or os.cpu_count()) as pool:
        sessions = pool.starmap(session, tasks)
    summary = {}
    for algorithm, camera, mode in configs:
        runs = [s for s in sessions if (s['algorithm'], s['camera'], s['mode']) == (
            algorithm, camera, mode)]
        summary[f'{algorithm}/{camera}/{mode}'] = summarise(runs, args.preset)
    return {'algorithms': algorithms, 'preset': args.preset,
            'goal_distance_m': args.goal_distance, 'latency_s': args.latency_s,
            'learning_trials': args.trials,
            'seeds': args.seeds, 'summary': summary, 'sessions': sessions}


def render(results: dict[str, Any]) -> str:
    """The run's two tables: per configuration, and each session's evaluations."""
    title = (f"{results['learning_trials']} learning trials per session, {results['seeds']} "
             f"seeds, preset {results['preset']}, goal within {results['goal_distance_m']:g} m")
    if results.get('latency_s'):
        title += f", observations {results['latency_s']:g} s after their frame"
    return table(title, HEADER, rows(results['summary'])) + '\n' + table(
        'greedy success of each evaluation (20 trials) after 5, 10, ... learning trials',
        ['learner', 'camera', 'reset', 'seed', 'evaluations', 'learning trials ended'],
        [[label(s['algorithm']), s['camera'], s['mode'], s['seed'],
          ' '.join(f"{e['success']:.2f}" for e in s['evaluations']),
          ', '.join(f'{n} {outcome}' for outcome, n in sorted(collections.Counter(
              t['outcome'] for t in s['trials'] if t['learning']).items()))]
         for s in results['sessions']])


if __name__ == '__main__':
    main()
