"""learner_node in-process: every parameter declared with its limits, every bad value refused."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import sys
import time
import types
from typing import Any, Iterator, NamedTuple

import pytest
import rclpy
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation, Transition as TransitionMsg, \
    TrialEvent as TrialEventMsg
from dock_ros.params import ParamError
from dock_ros.qos import LATCHED_QOS, TRIAL_QOS
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time import Time as RosTime
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Bool

from dock_learning.learner_node import _signals_held, LearnerNode, NODE_PARAMS, TRIAL_PARAMS
from dock_learning.online import Outcome, TrialConfig


@pytest.fixture
def context() -> Iterator[Context]:
    """A context of the test's own."""
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


def learner(context: Context, **params: Any) -> LearnerNode:
    """A LearnerNode with parameter overrides."""
    overrides = [Parameter(name, value=value) for name, value in params.items()]
    return LearnerNode(context=context, parameter_overrides=overrides)


def test_every_trial_setting_is_a_described_parameter_with_limits(context: Context) -> None:
    """Each TrialConfig field (Table IV's included) is a read-only parameter with a range."""
    assert set(TRIAL_PARAMS) == {f.name for f in dataclasses.fields(TrialConfig)}
    node = learner(context)
    try:
        for field in dataclasses.fields(TrialConfig):
            descriptor = node.describe_parameter(field.name)
            assert descriptor.description and descriptor.read_only, field.name
            assert 'allowed:' in descriptor.additional_constraints, field.name
            assert node.get_parameter(field.name).value == field.default
        assert node.describe_parameter('algorithm').additional_constraints.startswith(
            "allowed: one of 'lspi_plus'")
        assert set(NODE_PARAMS) <= {name for name in node._parameters}
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, value, says', [
    ('cmd_rate_hz', 0.0, 'allowed: a finite number >= 1 <= 100'),
    ('control_period_s', 0.0, 'allowed: a finite number >= 0.01 <= 10'),
    ('control_period_s', -1.0, 'value: -1.0'),
    ('restart_delay_s', -0.5, 'allowed: a finite number >= 0 <= 600'),
    ('seed', -1, 'allowed: an integer >= 0'),
    ('seed', 1.5, 'got 1.5; allowed: an integer'),
    ('algorithm', 'bogus',
     "got 'bogus'; allowed: one of 'lspi_plus', 'lspi_plus_known_task', 'lspi'"),
    ('algorithm', '', "got ''; allowed: one of 'lspi_plus'"),
    ('obs_timeout_s', 1e9, 'allowed: a finite number > 0 <= 2'),
    ('obs_timeout_s', float('nan'), 'value: nan'),
    ('forward_speed_m_s', 5.0, 'allowed: a finite number > 0 <= 0.5'),
    ('forward_speed_m_s', 5, 'got 5.0; allowed: a finite number > 0 <= 0.5'),
    ('max_steps', 0, 'allowed: an integer >= 1'),
    ('stamped', 1, 'got 1; allowed: true or false'),
    ('reset', 'teleport', "got 'teleport'; allowed: one of 'wait', 'drive'"),
    ('goal_distance_m', 3.5, 'goal_distance_m 3.5 must be below distance_limit_m 3.0')])
def test_a_bad_value_is_refused_naming_parameter_value_and_range(context: Context, name: str,
                                                                 value: Any, says: str) -> None:
    """Each bad value raises ParamError with the parameter's name and what is allowed."""
    with pytest.raises(ParamError, match=name) as refused:
        learner(context, **{name: value})
    assert says in str(refused.value)


def test_the_drive_resets_starts_follow_its_parameters(context: Context) -> None:
    """reset_position_deg and reset_view_alpha_deg bound the starts the reset drives to.

    By default the position angles stay within 10 deg of the wall's normal (the wide preset's
    are 40), where the round body can reach the goal.
    """
    for params, position_deg, alpha_deg in (
            ({}, 10.0, 30.0),
            ({'reset_position_deg': 4.0, 'reset_view_alpha_deg': 12.0}, 4.0, 12.0)):
        node = learner(context, reset='drive', **params)
        try:
            targets = [node.trials.reset._draw_target() for _ in range(400)]
        finally:
            node.destroy_node()
        positions = [abs(math.degrees(p)) for _, p in targets]
        alphas = [abs(math.degrees(a)) for (_, a), _ in targets]
        assert position_deg * 0.9 < max(positions) <= position_deg, params
        assert alpha_deg * 0.9 < max(alphas) <= alpha_deg, params
    with pytest.raises(ParamError, match='reset_view_alpha_deg'):
        learner(context, reset='drive', reset_view_alpha_deg=0.0)


def test_an_integer_is_accepted_for_a_float_parameter(context: Context) -> None:
    """control_period_s:=1 (an integer) is taken as 1.0, the one typing policy."""
    node = learner(context, control_period_s=1, obs_timeout_s=1)
    try:
        assert node.config.control_period_s == 1.0 and node.config.obs_timeout_s == 1.0
        assert isinstance(node.config.control_period_s, float)
    finally:
        node.destroy_node()


class Status(NamedTuple):
    """What the drive reset double returns (dock_learning.reset.ResetStatus's fields)."""

    command: tuple[float, float]
    done: bool
    failed: str | None


class BackOffThenGiveUp:
    """A stand-in for DriveReset (no robot to reset here): reverses 40 ticks, then gives up.

    Its second attempt begins at the 20th tick, as after a bump.
    """

    made: list[BackOffThenGiveUp] = []

    def __init__(self, config, task, starts, rng) -> None:
        self.begun: list = []
        self.steps: list = []
        self.attempts, self.retried = 0, None
        self.config = types.SimpleNamespace(max_attempts=3)
        BackOffThenGiveUp.made.append(self)

    def begin(self, t: float, outcome) -> None:
        self.begun.append(outcome)
        self.attempts = 1

    def step(self, t, obs, odom, hazard) -> Status:
        self.steps.append((obs, odom, hazard))
        if len(self.steps) == 20:
            self.attempts, self.retried = 2, 'bumped into something'
        if len(self.steps) < 40:
            return Status((-0.1, 0.0), False, None)
        return Status((0.0, 0.0), False, 'no start found')


def drive_reset_learner(context: Context, monkeypatch) -> LearnerNode:
    """A learner with reset:=drive, its reset the BackOffThenGiveUp stand-in."""
    fake = types.ModuleType('dock_learning.reset')
    fake.DriveReset, fake.ResetConfig = BackOffThenGiveUp, lambda **limits: None
    monkeypatch.setitem(sys.modules, 'dock_learning.reset', fake)
    return learner(context, reset='drive', algorithm='q_learning', eval_every=0,
                   control_period_s=0.2, cmd_rate_hz=20.0, max_decision_age_s=0.5)


class Rig:
    """The node under test and a probe on one executor in the test's context."""

    def __init__(self, context: Context, node: Node) -> None:
        self.probe = Node('probe', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.node = node
        for n in (self.probe, node):
            self.executor.add_node(n)

    def spin_until(self, condition, timeout_s: float = 10.0, every=None) -> bool:
        deadline = time.monotonic() + timeout_s
        while not condition() and time.monotonic() < deadline:
            if every is not None:
                every()
            self.executor.spin_once(timeout_sec=0.05)
        return condition()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()


class ObservationFeed:
    """A Rig's `every=` callback: the square straight ahead at `distance`, now and then.

    A visible observation stamped with the node's clock (less lag_s: a sender behind) at most
    every 0.05 s, and the pose given, if any, on `odom` with each.
    """

    def __init__(self, rig: Rig, pose: Odometry | None = None, distance: float = 1.0,
                 lag_s: float = 0.0) -> None:
        self.node, self.pose, self.distance, self._last = rig.node, pose, distance, 0.0
        self.lag_ns, self.stamps = round(lag_s * 1e9), []
        self.publishers = [rig.probe.create_publisher(DockObservation, 'dock/observation', 10)]
        if pose is not None:
            self.publishers.append(rig.probe.create_publisher(Odometry, 'odom', 10))

    def __call__(self) -> None:
        if time.monotonic() - self._last < 0.05:
            return
        self._last = time.monotonic()
        msg = DockObservation(visible=True, alpha=0.0, distance=self.distance)
        stamp = self.node.get_clock().now().nanoseconds - self.lag_ns
        msg.header.stamp = RosTime(nanoseconds=stamp).to_msg()
        self.stamps.append(stamp)
        self.publishers[0].publish(msg)
        if self.pose is not None:
            self.publishers[1].publish(self.pose)


def test_reset_drive_sends_the_reset_commands_with_odometry_and_hazards(
        context: Context, monkeypatch, capfd) -> None:
    """reset:=drive: the reset's commands go out between trials, fed with odom and hazards.

    The bumper, pressed from the start, ends the trial as missed. A new attempt of the reset is
    logged with why. When the reset gives up, the robot stops and a RESET_FAILED event says why.
    """
    node = drive_reset_learner(context, monkeypatch)
    rig = Rig(context, node)
    try:
        trials, commands, transitions = [], [], []
        rig.probe.create_subscription(TrialEventMsg, 'dock/trial', trials.append, TRIAL_QOS)
        rig.probe.create_subscription(Twist, 'cmd_vel', commands.append, 100)
        rig.probe.create_subscription(TransitionMsg, 'dock/transition', transitions.append, 100)
        bumper = rig.probe.create_publisher(Bool, 'hazard/bumper', LATCHED_QOS)
        bumper.publish(Bool(data=True))
        pose = Odometry()
        pose.pose.pose.position.x, pose.pose.pose.position.y = 1.0, 2.0
        pose.pose.pose.orientation.z, pose.pose.pose.orientation.w = math.sin(0.25), math.cos(
            0.25)
        publish = ObservationFeed(rig, pose)
        assert rig.spin_until(lambda: min(p.get_subscription_count()
                                          for p in (*publish.publishers, bumper)) > 0)
        rig.spin_until(lambda: False, 0.3)
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_STARTED
                                          for t in trials), every=publish)
        # The bumper is pressed: the trial ends at once as missed, and the reset begins.
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_MISSED
                                          for t in trials), every=publish)
        assert 'bump' in trials[-1].reason
        publish.distance = 0.5
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_RESET_FAILED
                                          for t in trials), every=publish)
        reset = BackOffThenGiveUp.made[-1]
        assert reset.begun == [Outcome.MISSED]
        assert all(hazard == 'bumper' for _, _, hazard in reset.steps)
        assert all(where == pytest.approx((1.0, 2.0, 0.5)) for _, where, _ in reset.steps)
        assert any(seen is not None and seen[:2] == (True, 0.0) and seen[2] == pytest.approx(0.5)
                   for seen, _, _ in reset.steps), 'the newest observation reaches the reset'
        assert any(c.linear.x == -0.1 for c in commands), 'the reset drove'
        failed = next(t for t in trials if t.outcome == TrialEventMsg.OUTCOME_RESET_FAILED)
        assert failed.reason == 'no start found' and failed.trial == 1
        assert rig.spin_until(lambda: len(commands) > 10 and all(
            c.linear.x == 0.0 and c.angular.z == 0.0 for c in commands[-10:]), every=publish), \
            'stopped after the reset gave up'
        assert len(transitions) == node.trials.agent.steps > 0, 'none while resetting'
        assert 'the reset after trial 1: bumped into something; attempt 2 of 3' in \
            capfd.readouterr().err
    finally:
        rig.close()


def test_a_bump_stops_the_robot_at_once_and_at_the_goal_is_docked(context: Context) -> None:
    """The bumper pressed 0.15 s after a sight 0.188 m out, square ahead: docked, stopped now.

    Commands go out once a second (cmd_rate_hz 1), so only the node acting on the bumper itself,
    not on its next command tick, stops the robot within 0.5 s. Dead-reckoned from the sight,
    the robot is at the goal: the bump is the arrival (the bumper outran the camera).
    """
    node = learner(context, cmd_rate_hz=1.0)
    rig = Rig(context, node)
    try:
        trials, commands = [], []
        rig.probe.create_subscription(TrialEventMsg, 'dock/trial', trials.append, TRIAL_QOS)
        rig.probe.create_subscription(Twist, 'cmd_vel',
                                      lambda m: commands.append((time.monotonic(), m)), 100)
        bumper = rig.probe.create_publisher(Bool, 'hazard/bumper', LATCHED_QOS)
        publish = ObservationFeed(rig, distance=0.5)
        assert rig.spin_until(lambda: min(p.get_subscription_count()
                                          for p in (*publish.publishers, bumper)) > 0)
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_STARTED
                                          for t in trials), every=publish)
        assert rig.spin_until(lambda: any(m.linear.x > 0 for _, m in commands), every=publish)
        publish.distance = 0.188
        rig.spin_until(lambda: False, 0.2, every=publish)
        rig.spin_until(lambda: False, 0.15)
        pressed = time.monotonic()
        bumper.publish(Bool(data=True))
        assert rig.spin_until(lambda: any(t.outcome != TrialEventMsg.OUTCOME_STARTED
                                          for t in trials))
        ended = trials[-1]
        assert ended.outcome == TrialEventMsg.OUTCOME_DOCKED, ended.reason
        assert '(bumper)' in ended.reason and 'dead-reckoned' in ended.reason
        def stops() -> list[float]:
            return [at - pressed for at, m in commands if at > pressed and m.linear.x == 0.0]

        assert rig.spin_until(lambda: bool(stops()), 3.0), 'a stop after the press'
        assert stops()[0] < 0.5, f'the stop came {stops()[0]:.2f} s after the press'
    finally:
        rig.close()


def test_the_policy_update_waits_with_the_robot_stopped(context: Context, monkeypatch) -> None:
    """reset:=drive, a trial docked on an observation: the update runs after a zero command.

    The update holds the node's executor; before, the reset's first (reversing) command went
    out and stood while it ran.
    """
    node = drive_reset_learner(context, monkeypatch)
    rig = Rig(context, node)
    sent: list[tuple[float, float]] = []
    at_update: list[tuple[float, float] | None] = []
    send, end_trial = node._send, node.trials.agent.end_trial
    monkeypatch.setattr(node, '_send', lambda v, w: (sent.append((v, w)), send(v, w))[1])
    monkeypatch.setattr(node.trials.agent, 'end_trial',
                        lambda: (at_update.append(sent[-1] if sent else None), end_trial())[1])
    try:
        trials = []
        rig.probe.create_subscription(TrialEventMsg, 'dock/trial', trials.append, TRIAL_QOS)
        publish = ObservationFeed(rig)
        assert rig.spin_until(lambda: publish.publishers[0].get_subscription_count() > 0)
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_STARTED
                                          for t in trials), every=publish)
        assert rig.spin_until(lambda: node.trials.agent.steps >= 2, every=publish)
        publish.distance = 0.1
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_DOCKED
                                          for t in trials), every=publish)
        assert rig.spin_until(lambda: (-0.1, 0.0) in sent, every=publish), 'the reset drove'
        assert at_update == [(0.0, 0.0)], at_update
    finally:
        rig.close()


def test_trial_events_carry_the_stamp_of_the_observation_that_brought_them(
        context: Context) -> None:
    """A trial's start and end carry the stamps of the observations that brought them.

    The observations are stamped 5 s behind the learner's clock (a loaded sender, or one far
    away): the events are on the observations' clock, as the transitions are.
    """
    node = learner(context, algorithm='q_learning', eval_every=0, control_period_s=0.2,
                   cmd_rate_hz=20.0, max_decision_age_s=0.5)
    rig = Rig(context, node)
    try:
        trials = []
        rig.probe.create_subscription(TrialEventMsg, 'dock/trial', trials.append, TRIAL_QOS)
        publish = ObservationFeed(rig, lag_s=5.0)
        assert rig.spin_until(lambda: publish.publishers[0].get_subscription_count() > 0)
        assert rig.spin_until(lambda: node.trials.agent.steps >= 2, every=publish)
        publish.distance = 0.1
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_DOCKED
                                          for t in trials), every=publish)
        assert [t.outcome for t in trials[:2]] == [TrialEventMsg.OUTCOME_STARTED,
                                                   TrialEventMsg.OUTCOME_DOCKED]
        stamps = [RosTime.from_msg(t.header.stamp).nanoseconds for t in trials[:2]]
        assert set(stamps) <= set(publish.stamps), (stamps, publish.stamps[:3])
        assert node.get_clock().now().nanoseconds - stamps[1] > 4.5e9
    finally:
        rig.close()


def test_a_clock_that_goes_back_interrupts_the_trial_and_trials_go_on(context: Context) -> None:
    """On sim time, /clock going from 200 s back to 0 s (a restarted sim_node) mid-trial.

    The trial is interrupted with the reason, and the next one starts on the new clock
    (before, it waited until the new clock had caught up with the old trial end).
    """
    node = learner(context, use_sim_time=True, algorithm='q_learning', eval_every=0,
                   control_period_s=0.2, cmd_rate_hz=20.0, max_decision_age_s=0.5)
    rig = Rig(context, node)
    try:
        trials = []
        rig.probe.create_subscription(TrialEventMsg, 'dock/trial', trials.append, TRIAL_QOS)
        clock = rig.probe.create_publisher(ClockMsg, '/clock', 10)
        observations = rig.probe.create_publisher(DockObservation, 'dock/observation', 10)
        sim_ns = [200_000_000_000]
        last = [0.0]

        def tick() -> None:
            if time.monotonic() - last[0] < 0.05:
                return
            last[0] = time.monotonic()
            sim_ns[0] += 50_000_000
            stamp = Time(sec=sim_ns[0] // 10**9, nanosec=sim_ns[0] % 10**9)
            clock.publish(ClockMsg(clock=stamp))
            msg = DockObservation(visible=True, alpha=0.0, distance=2.0)
            msg.header.stamp = stamp
            observations.publish(msg)

        assert rig.spin_until(lambda: clock.get_subscription_count() > 0
                              and observations.get_subscription_count() > 0)
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_STARTED
                                          for t in trials), every=tick)
        sim_ns[0] = 0
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_INTERRUPTED
                                          for t in trials), every=tick)
        interrupted = next(t for t in trials if t.outcome == TrialEventMsg.OUTCOME_INTERRUPTED)
        assert (interrupted.trial, interrupted.reason) == (1, 'the clock went back')
        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_STARTED
                                          and t.trial == 2 for t in trials), every=tick), \
            'the next trial starts on the new clock'
        assert sim_ns[0] < 10 * 10**9
    finally:
        rig.close()


def test_a_burst_of_1000_observations_loses_no_sample(context: Context, tmp_path) -> None:
    """1000 observations at once, then a normal stream to the goal: no crash, nothing lost.

    The burst's newest observation is taken; the trial then docks, and every learning
    transition acted on (dock/transition) is a line of the journal, in order, and in the agent.
    """
    node = learner(context, checkpoint_dir=str(tmp_path), algorithm='q_learning',
                   eval_every=0, control_period_s=0.2, cmd_rate_hz=20.0,
                   max_decision_age_s=0.5)
    rig = Rig(context, node)
    try:
        trials, transitions = [], []
        rig.probe.create_subscription(TrialEventMsg, 'dock/trial', trials.append, TRIAL_QOS)
        rig.probe.create_subscription(TransitionMsg, 'dock/transition', transitions.append,
                                      1000)
        observations = rig.probe.create_publisher(DockObservation, 'dock/observation', 1000)
        assert rig.spin_until(lambda: observations.get_subscription_count() > 0)

        def observation(distance: float) -> DockObservation:
            msg = DockObservation(visible=True, alpha=0.0, distance=distance)
            msg.header.stamp = node.get_clock().now().to_msg()
            return msg

        for _ in range(1000):
            last = observation(2.0)
            observations.publish(last)
        newest = (last.header.stamp.sec * 10**9 + last.header.stamp.nanosec) * 1e-9
        assert rig.spin_until(lambda: node.trials.observation_t == newest)
        distance, sent = [2.0], [0.0]

        def approach() -> None:
            if time.monotonic() - sent[0] < 0.05:
                return
            sent[0] = time.monotonic()
            distance[0] = max(0.17, distance[0] - 0.03)
            observations.publish(observation(distance[0]))

        assert rig.spin_until(lambda: any(t.outcome == TrialEventMsg.OUTCOME_DOCKED
                                          for t in trials), timeout_s=30.0, every=approach)
        rig.spin_until(lambda: False, 0.3)
        journal = [json.loads(line) for line in
                   (tmp_path / 'samples.jsonl').read_text().splitlines()]
        assert len(journal) == len(transitions) == node.trials.agent.steps > 0
        assert [(s['trial'], s['action'], s['next_obs'][1]) for s in journal] == [
            (t.trial, t.action, pytest.approx(t.next_distance)) for t in transitions]
        assert transitions[-1].terminated and transitions[-1].reward == 100.0
    finally:
        rig.close()


def test_a_signal_inside_a_callback_acts_only_after_it() -> None:
    """Ctrl-C during a callback (a sample half written) is acted on when the callback is done."""
    order: list[str] = []

    def interrupt(signum, frame) -> None:
        order.append('handler')
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with pytest.raises(KeyboardInterrupt):
            with _signals_held():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)
                order.append('callback done')
        assert order == ['callback done', 'handler']
        assert signal.getsignal(signal.SIGINT) is interrupt, 'the handler is back'
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
