"""Trials that reset themselves, in the whole simulated graph: sim, perception, learner over DDS.

sim_node with `reset:=drive` never moves the robot between trials and makes the wall solid;
learner_node with `reset:=drive` drives it to each new start (dock_learning.reset.DriveReset).
One session from sim.launch.xml with `reset:=drive` (which sets both) runs three trials; its
record is checked for no teleport, starts of the start distribution and a journal that holds
the trials' samples only, then a person pauses it during a reset and resumes it. Another graph,
run first so that the two never share the machine, covers the square (a relay between
perception and the learner turns every observation into "not seen") once the first trial has
ended: the reset searches a full turn, gives up and stops. A third, serial_sim.launch.xml with
`reset:=drive`, resets through driver_node and the virtual Roomba, a wheel turning backwards,
and meets a bump on the way (a serial relay in the link presses the bumper).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time
from typing import Callable, Iterator

import numpy as np
import pytest
from builtin_interfaces.msg import Time as TimeMsg
from dock_interfaces.msg import DockObservation, Transition, TrialEvent
from dock_learning.reset import ResetConfig
from dock_ros.qos import TRIAL_QOS
from dock_sim.bringup import launch_file
from dock_sim.launch_xml import find_package_share, load_launch
from dock_sim.ros_conversions import observation_msg
from dock_sim.serial_relay import SerialRelay
from dock_task.starts import START_PRESETS
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.time import Time
from roomba_driver.kinematics import WHEELBASE_M
from roomba_driver.oi import STREAM_PERIOD_S
from std_srvs.srv import Trigger

from graph_harness import Graph, launched_parameters

REAL_TIME_FACTOR = 3.0
CONTROL_PERIOD_S = 1.0
"""learner_node's control period (sim.yaml keeps TrialConfig's), in simulated seconds."""
STARTS = START_PRESETS['wide']
"""learner_node's default start_preset: where its drive reset places the robot."""
ENDS = {TrialEvent.OUTCOME_DOCKED, TrialEvent.OUTCOME_LEFT_STATE_SPACE,
        TrialEvent.OUTCOME_TIMED_OUT, TrialEvent.OUTCOME_INTERRUPTED, TrialEvent.OUTCOME_MISSED}
"""The outcomes that end a trial (a RESET_FAILED event ends a reset)."""


def stamp_s(msg) -> float:
    """A message's header stamp in seconds (sim time here)."""
    return Time.from_msg(msg.header.stamp).nanoseconds * 1e-9


@dataclasses.dataclass
class Record:
    """What the probe heard of one graph.

    Each command comes with the wall time it arrived. Commands carry no stamp, and a loaded
    probe takes them in behind the ground truth, so no test dates a command by the sim time
    the probe knows when it arrives; what the robot did in sim time is read from the truth.
    """

    graph: Graph
    checkpoint: pathlib.Path | None = None
    """The learner's checkpoint folder, if it has one."""
    trials: list[TrialEvent] = dataclasses.field(default_factory=list)
    commands: list[tuple[float, Twist]] = dataclasses.field(default_factory=list)
    truth: list[DockObservation] = dataclasses.field(default_factory=list)
    transitions: list[Transition] = dataclasses.field(default_factory=list)
    subscriptions: list = dataclasses.field(default_factory=list)

    def listen(self) -> None:
        """Subscribe to everything the tests read (before the graph starts)."""
        node = self.graph.node
        self.subscriptions = [
            node.create_subscription(TrialEvent, 'dock/trial', self.trials.append, TRIAL_QOS),
            node.create_subscription(Twist, 'cmd_vel', self._on_command, 1000),
            node.create_subscription(DockObservation, 'sim/ground_truth', self.truth.append,
                                     1000),
            node.create_subscription(Transition, 'dock/transition', self.transitions.append,
                                     1000)]

    def matched(self, *topics: str) -> bool:
        """Each of these subscriptions of the probe has matched a publisher."""
        return all(s.get_publisher_count() > 0 for s in self.subscriptions
                   if s.topic_name.lstrip('/') in topics)

    def _on_command(self, msg: Twist) -> None:
        self.commands.append((time.monotonic(), msg))

    def ended(self, outcomes: set[int] = ENDS) -> list[TrialEvent]:
        """The trial events with one of outcomes, in order."""
        return [t for t in self.trials if t.outcome in outcomes]

    def started(self, trial: int) -> TrialEvent | None:
        """The STARTED event of a trial, or None."""
        return next((t for t in self.trials if t.trial == trial
                     and t.outcome == TrialEvent.OUTCOME_STARTED), None)

    def truth_after(self, t: float) -> list[tuple[float, float]]:
        """The true (alpha, distance) of every ground truth stamped after sim time t."""
        return [(m.alpha, m.distance) for m in self.truth if stamp_s(m) > t]

    def sim_now(self) -> float:
        """The newest ground truth's stamp: the sim time as the probe knows it."""
        return stamp_s(self.truth[-1])

    def truth_at(self, t: float) -> DockObservation:
        """The ground truth nearest sim time t."""
        return min(self.truth, key=lambda m: abs(stamp_s(m) - t))

    def log(self, name: str) -> str:
        """Everything one process of the graph printed so far."""
        return next(p for p in self.graph.processes if p.name == name).log()


EXACT = 5e-6
"""What a rigid motion keeps of a ground truth's float32 (alpha, distance): a few float32 steps
of d sin(alpha) or of d at 3 m."""


def first_moves(truth: list[DockObservation]) -> tuple[str, float]:
    """How the robot first moved in a run of ground truths, and how far it went so.

    The square sits at (d cos alpha, d sin alpha) in the robot's frame. A turn in place about
    the robot's centre keeps d; driving straight by s moves the square to
    (d cos alpha - s, d sin alpha), which changes d and keeps d sin alpha. So each step is a
    'turn', a 'reverse' or 'forward' (s = d cos alpha - d' cos alpha'), or another motion
    ('arc'); the answer is the first moving step's kind and the metres (or radians, for a
    turn) of the run of steps of that kind it begins. ('still', 0) if the robot never moved.
    Driving forward at the start is left out: it is the trial's last command, in effect until
    the reset's first arrives (a reset never starts by driving forward).

    A step that keeps d sin alpha exactly is straight even where it barely changes d: with the
    square abeam (alpha near 90 deg) driving straight changes d only to second order, and a
    step across the abeam line not at all, so d alone would call it a turn. A step from
    90 - x to 90 + x deg keeping d is either motion (the two give the same alpha and d): it
    goes on the run it is in, and before any run it is passed over.
    """
    kind, amount = 'still', 0.0
    for before, after in zip(truth, truth[1:]):
        lateral = after.distance * math.sin(after.alpha) - before.distance * math.sin(before.alpha)
        forward = (before.distance * math.cos(before.alpha)
                   - after.distance * math.cos(after.alpha))
        turned = abs(math.remainder(after.alpha - before.alpha, math.tau))
        radial = abs(after.distance - before.distance)
        straight = ('forward', forward) if forward > 0 else ('reverse', -forward)
        if abs(lateral) <= EXACT and abs(forward) > EXACT:
            if radial <= EXACT:  # either motion: the run it is in
                if kind == 'still':
                    continue
                step, size = ('turn', turned) if kind == 'turn' else straight
            else:
                step, size = straight
        elif radial <= 1e-4:
            step, size = ('turn', turned) if turned > 1e-4 else ('still', 0.0)
        elif abs(lateral) < 0.002:
            step, size = straight
        else:
            step, size = 'arc', radial
        if step == 'still' or (kind == 'still' and step in ('forward', 'arc')):
            continue
        if kind not in ('still', step):
            break
        kind, amount = step, amount + size
    return kind, amount


def truth_along(points: list[tuple[float, float]]) -> list[DockObservation]:
    """Ground truths of the square at these (x, y) in the robot's frame, as sim_node makes them."""
    return [observation_msg(math.atan2(y, x), math.hypot(x, y), True, TimeMsg())
            for x, y in points]


@pytest.mark.parametrize('x0', [-0.047, -0.005, 0.3])
def test_first_moves_reads_a_straight_reverse_with_the_square_abeam(x0: float) -> None:
    """Backing off 0.3 m from a square behind, beside or ahead of the robot reads as 0.3 m.

    From x0 = -0.047 (alpha 98.7 deg at 0.31 m, where a trial had ended) the reverse crosses
    the abeam line, and from -0.005 one 0.01 m step straddles it, d the same before and
    after: both were once read as a turn, ending the reverse after 0.04 m.
    """
    y = 0.306
    ahead = truth_along([(x0 - 0.01 * k, y) for k in range(3)])  # the trial's last command
    back = truth_along([(x0 - 0.02 + 0.01 * k, y) for k in range(31)])
    assert first_moves(ahead + back) == ('reverse', pytest.approx(0.3, abs=1e-5))


@pytest.mark.parametrize('step_deg, first_deg, turned_deg', [
    (2.0, 80.0, 20.0),   # steps on either side of the abeam line
    (10.0, 75.0, 30.0),  # the search's 10 deg steps, one from 85 to 95 deg
    (10.0, 85.0, 20.0),  # the same turn begun on that step, which is passed over
])
def test_first_moves_reads_a_turn_in_place_by_the_square_abeam(
        step_deg: float, first_deg: float, turned_deg: float) -> None:
    """A search turn past alpha = 90 deg reads as a turn, never as a drive."""
    d = 0.8
    angles = [math.radians(first_deg + step_deg * k) for k in range(4 if step_deg > 5 else 11)]
    kind, amount = first_moves(truth_along([(d * math.cos(a), d * math.sin(a))
                                            for a in angles]))
    assert kind == 'turn'
    assert amount == pytest.approx(math.radians(turned_deg), abs=1e-5)


def trigger(graph: Graph, service: str) -> Callable[[], Trigger.Response]:
    """A std_srvs/Trigger service of the graph, once it answers: call() returns its reply."""
    client = graph.node.create_client(Trigger, service)
    graph.spin_until(client.service_is_ready, 30.0, f'the service {service}')

    def call() -> Trigger.Response:
        future = client.call_async(Trigger.Request())
        graph.spin_until(future.done, 10.0, f'the reply of {service}')
        return future.result()
    return call


def journal(checkpoint: pathlib.Path) -> list[dict]:
    """The learner's sample journal, line by line."""
    path = checkpoint / 'samples.jsonl'
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def test_a_reset_that_cannot_find_the_square_gives_up_stops_and_says_why(
        graph: Graph) -> None:
    """The square covered after trial 1: a full search turn, RESET_FAILED with a reason, stop.

    The learner hears perception through a relay in the probe (its dock/observation remapped),
    which passes every observation on until the first trial ends and then reports the square
    as not seen: what perception says of a covered square.
    """
    share = find_package_share('dock_bringup')
    config = share / 'config'
    graph.env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(config / 'fastdds.xml')
    record = Record(graph)
    record.listen()
    relayed = graph.node.create_publisher(DockObservation, 'dock/observation_relayed', 10)

    def relay(msg: DockObservation) -> None:
        if record.ended():
            msg.visible = False
        relayed.publish(msg)

    graph.node.create_subscription(DockObservation, 'dock/observation', relay, 10)
    sim_time = {'use_sim_time': True}
    graph.start('dock_sim', 'sim_node', '--ros-args', '--params-file', str(config / 'sim.yaml'),
                params={'reset': 'drive', 'real_time_factor': REAL_TIME_FACTOR, 'seed': 1},
                label='sim')
    graph.start('dock_perception', 'perception_node', '--ros-args', '--params-file',
                str(config / 'sim.yaml'), params=sim_time, label='perception')
    graph.start('dock_learning', 'learner_node', '--ros-args', '--params-file',
                str(config / 'sim.yaml'), '--params-file', str(config / 'reset_drive.yaml'),
                '-r', 'dock/observation:=dock/observation_relayed',
                params={**sim_time, 'max_steps': 3}, label='learner')
    # A trial of 3 decisions, then 3 s of backing off and 37 search steps of 1.5 s each.
    graph.spin_until(lambda: record.ended({TrialEvent.OUTCOME_RESET_FAILED}), 200.0,
                     'the reset giving up')
    failed = record.ended({TrialEvent.OUTCOME_RESET_FAILED})[0]
    assert failed.trial == 1 and 'not seen in a full turn' in failed.reason, failed.reason
    gave_up = time.monotonic()
    ended = record.ended()[0]
    # Every learning action drives forward, so a turn in place is the reset's search.
    searched = [m for _, m in record.commands if m.angular.z and not m.linear.x]
    assert len(searched) > 30, 'the reset turned in place, searching'
    graph.spin_until(lambda: len(record.truth_after(stamp_s(failed) + CONTROL_PERIOD_S)) > 20,
                     60.0, '3 simulated seconds after it gave up')
    after = [m for at, m in record.commands if at > gave_up + 0.1]
    assert len(after) > 5 and all(not (m.linear.x or m.angular.z) for m in after), \
        'stopped once it gave up, and staying stopped'
    log = record.log('learner')
    assert f'the reset after trial {ended.trial} gave up: the square was not seen' in log, log
    assert len(set(record.truth_after(stamp_s(failed) + CONTROL_PERIOD_S))) == 1, \
        'the robot stood still'
    assert record.started(2) is None
    assert 'new start at' not in record.log('sim')


def test_resets_through_the_driver_turn_the_wheels_backwards_and_stop_for_a_bump(
        graph: Graph, tmp_path: pathlib.Path) -> None:
    """serial_sim.launch.xml reset:=drive: the reset after trial 1 drives the virtual Roomba.

    driver_node is the only writer of the virtual Roomba's port, so the robot moves only by the
    Open Interface bytes it sends; its odometry (the virtual Roomba's encoders) shows a wheel
    turning backwards, which no learning action makes (each drives forward at 0.1 m/s, turning
    at 5 deg/s: both wheels forward), and trial 2 starts where the reset brought the robot.

    A serial relay sits in the link (driver_port), and the first time the reset drives forward
    it presses the bumper in the frames the driver gets, as something in the robot's way would,
    until the robot backs away: driver_node stops the wheels by the next frame, the reset backs
    off and tries again (the learner's log says why), and trial 2 still starts.
    """
    record = Record(graph)
    record.listen()
    odometry: list[tuple[float, Odometry]] = []
    graph.node.create_subscription(Odometry, 'odom',
                                   lambda m: odometry.append((time.monotonic(), m)), 1000)
    relay = SerialRelay(tmp_path / 'roomba', tmp_path / 'relay', np.random.default_rng(1))
    relay.start()
    try:
        graph.launch('serial_sim.launch.xml', reset='drive', seed=1,
                     serial_link=str(tmp_path / 'roomba'), driver_port=str(tmp_path / 'relay'))
        # A trial lasts at most 60 decisions of 1 s and a reset about 40 s, in real time.
        graph.spin_until(lambda: record.ended(), 120.0, 'trial 1 ending')
        ended_at = time.monotonic()
        bump = {'pressed': None, 'released': None}

        def bump_the_reset() -> bool:
            """Press once the reset drives forward after backing off; release once it reverses."""
            drives = [d for d in relay.drives if d.time_s > ended_at]
            reversed_at = next((d.time_s for d in drives if max(d[2:]) < 0), None)
            if bump['pressed'] is None and reversed_at is not None and any(
                    d.time_s > reversed_at and min(d[2:]) > 0 for d in drives):
                relay.press_bumper(True)
                bump['pressed'] = time.monotonic()
            if bump['pressed'] is not None and bump['released'] is None and any(
                    d.time_s > bump['pressed'] and max(d[2:]) < 0 for d in drives):
                relay.press_bumper(False)
                bump['released'] = time.monotonic()
            return bump['released'] is not None

        graph.spin_until(bump_the_reset, 120.0, 'the reset driving forward, then backing off '
                         'from the bump')
        graph.spin_until(lambda: record.started(2) or record.ended(
            {TrialEvent.OUTCOME_RESET_FAILED}), 180.0, 'the reset bringing trial 2')
        first_bumped, drives = relay.first_bumped, relay.drives
    finally:
        relay.close()
    assert not record.ended({TrialEvent.OUTCOME_RESET_FAILED}), graph.logs()
    pressed = [d for d in drives if first_bumped.time_s < d.time_s < bump['released']]
    stop = next((i for i, d in enumerate(pressed) if d[2:] == (0, 0)), None)
    assert stop is not None, f'driver_node stopped the wheels on the bump: {pressed}'
    # While the bumper stays pressed nothing drives forward again: turns and reversing only.
    assert all(d.left_mm_s + d.right_mm_s <= 0 for d in pressed[stop:]), pressed
    # How soon: driver_node sends the stop in the poll that reads the bumped frame
    # (test_driver_on_virtual_roomba.py), before the next frame on a quiet machine
    # (test_driver_graph.py holds it to that); a loaded machine starves it longer, so here it
    # is only reported.
    late_s = pressed[stop].time_s - first_bumped.time_s
    print(f'the stop reached the robot {1e3 * late_s:.1f} ms after the first bumped frame '
          f'reached driver_node ({pressed[stop].frames - first_bumped.frames} frames passed on '
          f'between; {STREAM_PERIOD_S * 1e3:.0f} ms a frame)')
    log = record.log('learner')
    assert 'the reset after trial 1: bumped into something; attempt 2 of 3' in log, log
    during = [m.twist.twist for at, m in odometry if at > ended_at]
    half = WHEELBASE_M / 2.0
    slowest = min(min(t.linear.x - half * t.angular.z, t.linear.x + half * t.angular.z)
                  for t in during)
    assert slowest < -0.05, f'a wheel turned backwards during the reset ({slowest:.3f} m/s)'
    assert graph.publisher_nodes('odom') == {'driver'}
    assert 'new start at' not in record.log('sim')
    ended, started = record.ended()[0], record.started(2)
    assert stamp_s(started) - stamp_s(ended) > 5 * CONTROL_PERIOD_S
    at_start = record.truth_at(stamp_s(started))
    low, high = STARTS.start_distance_m
    assert low - 0.15 <= at_start.distance <= high + 0.15, at_start


@pytest.fixture(scope='module')
def session(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Record]:
    """sim.launch.xml with reset:=drive, followed until its third trial has ended."""
    folder = tmp_path_factory.mktemp('drive_reset_session')
    record = Record(Graph(folder), folder / 'checkpoint')
    try:
        record.listen()
        args = {'reset': 'drive', 'real_time_factor': REAL_TIME_FACTOR, 'seed': 1,
                'checkpoint_dir': str(record.checkpoint)}
        # The learner first, matched with the probe before the world starts: a transition
        # published before discovery would be lost to the probe, not to the journal.
        record.graph.launch('sim.launch.xml', only=['learner'], **args)
        record.graph.spin_until(
            lambda: record.matched('dock/transition', 'cmd_vel', 'dock/trial'), 30.0,
            'the probe matched with the learner')
        record.graph.launch('sim.launch.xml', only=['sim', 'perception'], **args)
        # A trial lasts at most 60 decisions and a reset about 30 s: 3 of each are under
        # 300 simulated seconds, 100 s of wall time at 3x on a quiet machine.
        record.graph.spin_until(lambda: {t.trial for t in record.ended()} >= {1, 2, 3}
                                or record.ended({TrialEvent.OUTCOME_RESET_FAILED}), 300.0,
                                'three trials ended')
        yield record
    finally:
        record.graph.close()


@pytest.mark.parametrize('name', ['sim.launch.xml', 'serial_sim.launch.xml'])
@pytest.mark.parametrize('reset, learner_reset', [('drive', 'drive'), ('teleport', 'wait')])
def test_the_launch_files_reset_argument_sets_the_learners_too(name: str, reset: str,
                                                                learner_reset: str) -> None:
    """reset:=drive makes the learner drive its resets; teleport leaves it waiting."""
    learner = next(n for n in load_launch(launch_file(name), {'reset': reset}).nodes
                   if n.executable == 'learner_node')
    assert launched_parameters(learner).get('reset') == learner_reset


def test_a_session_of_three_trials_resets_itself_with_no_teleport(session: Record) -> None:
    """Three trials, each new start reached by driving: the sim never moved the robot."""
    assert not session.ended({TrialEvent.OUTCOME_RESET_FAILED}), session.graph.logs()
    ends = {t.trial: t for t in session.ended()}
    assert {1, 2, 3} <= set(ends)
    session.graph.spin_until(
        lambda: session.log('sim').count('reset:=drive: the robot stays there') >= 3, 10.0,
        'sim_node saying it left the robot where each trial ended')
    sim_log = session.log('sim')
    assert 'new start at' not in sim_log, sim_log
    for trial in (2, 3):
        ended, started = ends[trial - 1], session.started(trial)
        assert started is not None
        between = sorted((m for m in session.truth
                          if stamp_s(ended) < stamp_s(m) < stamp_s(started)), key=stamp_s)
        # The reset first backs off reverse_m straight away (here the default), where it knows
        # the square is ahead and near enough; with the square lost it searches first.
        kind, amount = first_moves(between)
        assert kind in ('reverse', 'turn'), (kind, amount)
        if kind == 'reverse':
            assert amount >= 0.7 * ResetConfig().reverse_m, 'the robot backed off by itself'
        else:
            assert amount >= math.radians(5.0), 'the robot turned in place, searching'
        # The reset took its time (many control periods) and the robot arrived at a start of
        # the distribution it drives to, as the simulator's ground truth has it.
        assert stamp_s(started) - stamp_s(ended) > 5 * CONTROL_PERIOD_S
        at_start = session.truth_at(stamp_s(started))
        low, high = STARTS.start_distance_m
        assert low - 0.15 <= at_start.distance <= high + 0.15, at_start
        assert abs(math.degrees(at_start.alpha)) <= STARTS.start_alpha_deg + 5.0, at_start
    # No jump in the robot's true state: it only ever drove (a teleport moves it metres).
    truth = sorted(session.truth, key=stamp_s)
    assert len(truth) > 100
    for before, after in zip(truth, truth[1:]):
        dt = stamp_s(after) - stamp_s(before)
        assert abs(after.distance - before.distance) <= 0.3 * dt + 0.02, (before, after)


def test_no_sample_of_a_reset_is_journaled(session: Record) -> None:
    """The journal holds exactly the learning trials' transitions; none stamped in a reset."""
    ends = {t.trial: t for t in session.ended()}
    done = {trial for trial, t in ends.items() if t.learning}
    assert {1, 2, 3} <= done, 'the first trials learn (sim.yaml: evaluations after 5)'
    # A trial's end on dock/trial may reach the probe before its last transition (two topics,
    # no order between them): wait until every ended trial's steps have been heard.
    session.graph.spin_until(lambda: all(
        sum(t.trial == trial for t in session.transitions) >= ends[trial].steps
        for trial in done), 10.0, "the ended trials' transitions")
    samples = [s for s in journal(session.checkpoint) if s['trial'] in done]
    learned = [t for t in session.transitions if t.trial in done and t.learning]

    def key(s: dict) -> tuple:
        return (s['trial'], s['action'], s['terminated'], s['truncated'],
                *(round(v, 9) for v in (*s['obs'], s['reward'], *s['next_obs'])))

    assert [key(s) for s in samples] == [key({
        'trial': t.trial, 'action': t.action, 'terminated': t.terminated,
        'truncated': t.truncated, 'obs': (t.alpha, t.distance), 'reward': t.reward,
        'next_obs': (t.next_alpha, t.next_distance)}) for t in learned]
    for trial in done:
        assert sum(s['trial'] == trial for s in samples) == ends[trial].steps, trial
    # Every transition lies inside its trial; between a trial's end and the next start the
    # robot drove (test above) and nothing was learned.
    for trial in done:
        started = session.started(trial)
        inside = [stamp_s(t) for t in session.transitions if t.trial == trial]
        assert inside and stamp_s(started) - 0.5 <= min(inside) and (
            max(inside) <= stamp_s(ends[trial]) + 0.5), trial


def test_pause_during_a_reset_stops_the_wheels_and_resume_goes_on(session: Record) -> None:
    """~/pause while the robot drives to a start: stopped within a control period, no trial.

    ~/resume: the reset drives again and the next trial follows.
    """
    graph = session.graph

    def resetting() -> bool:
        """The newest event ends a trial and the robot drives (a reset settles stopped)."""
        return bool(session.trials) and session.trials[-1].outcome in ENDS and any(
            at > time.monotonic() - 0.3 and (m.linear.x or m.angular.z)
            for at, m in session.commands[-5:])

    pause, resume = trigger(graph, '/learner/pause'), trigger(graph, '/learner/resume')
    graph.spin_until(resetting, 150.0, 'a reset driving')
    last = session.trials[-1].trial
    asked = time.monotonic()
    reply = pause()
    assert reply.success and 'robot stopped' in reply.message, reply.message
    events = len(session.trials)
    # Under load the probe works through a backlog of every topic it hears: the stop comes
    # after the commands queued before it, seconds of wall time later (a run waited more than
    # 5 s); its sim time is what is judged.
    graph.spin_until(lambda: any(at > asked and not (m.linear.x or m.angular.z)
                                 for at, m in session.commands), 30.0, 'a stop')
    # The wheels are judged on the simulator's truth, in sim time. The reply comes once the
    # simulator has the stop (the learner waits for its acknowledgement); the probe's own view
    # of sim time lags under load, so the reference is its view after the reply and the stop
    # have both arrived (a view taken before asking lagged over a control period in CI). From
    # one control period after it on, for 3 simulated seconds, the robot stands still.
    stopped_sim = session.sim_now()
    graph.spin_until(lambda: len(session.truth_after(stopped_sim + CONTROL_PERIOD_S)) > 30,
                     60.0, '3 simulated seconds')
    assert len(set(session.truth_after(stopped_sim + CONTROL_PERIOD_S))) == 1, \
        'the robot stood still while paused'
    # The commands are judged on what the learner sends once the backlog is heard. A stop
    # that arrives after asking is not always the pause's: a reset stops by itself too (a
    # search holds still to look, a target settles), and its stops and moves queued before
    # the pause arrive after it (a CI run took such a stop for the pause's and failed on the
    # move behind it). The probe takes the topics in turn and the truth comes as often as
    # the commands, so once it has heard 4 simulated seconds past the reply, the commands it
    # hears next were sent while paused: every one a stop.
    heard = len(session.commands)
    graph.spin_until(lambda: len(session.commands) >= heard + 20, 30.0, '20 more commands')
    assert all(not (m.linear.x or m.angular.z) for _, m in session.commands[heard:]), \
        'a moving command while paused'
    assert len(session.trials) == events, 'no trial while paused'
    assert resume().success
    resumed = time.monotonic()
    graph.spin_until(lambda: session.started(last + 1) is not None, 150.0,
                     f'trial {last + 1} after resuming')
    assert any(at > resumed and m.linear.x < 0 for at, m in session.commands), \
        'the reset began again (backing off) before the next trial'
    assert not session.ended({TrialEvent.OUTCOME_RESET_FAILED})
