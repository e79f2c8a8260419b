"""learner_node: learn to dock online from dock/observation, and drive with cmd_vel.

Every control period (on the ROS clock, so use_sim_time and bag replay work) it makes one
decision, turn left or right while driving forward, with the configured learner: on the first
observation after the period begins, so the command follows the freshest image at once (a
stamped command carries that image's stamp). It sends the current command at `cmd_rate_hz` so
a driver's watchdog never starves, and stops within `obs_timeout_s` when observations stop
arriving: an observation's age is measured from its arrival (the steady clock; the ROS clock
with use_sim_time), never from its stamp, and one stamped from the future is refused. On
Ctrl-C, SIGTERM, an error or a shutdown request it sends a zero cmd_vel and waits for it to be
delivered before exiting (dock_ros.run).

Trial starts and ends go out on dock/trial, every transition acted on on dock/transition (in a
learning trial exactly the samples journaled and learned from). With `reset:=drive` the robot
drives itself to a new start after each trial (dock_learning.reset.DriveReset, fed with the
observations, `odom` and the `hazard/*` topics); if the reset gives up the robot stops and a
RESET_FAILED event says why. A hazard (`hazard/bumper`, `hazard/cliff`, `hazard/wheel_drop`)
ends a running trial at once, the robot stopped: a bump as docked if, dead-reckoned from the
newest sight, it came at the goal (the bumper can report before a camera frame shows the goal),
else as missed (a failure); the others as interrupted. A person stays in charge with
`~/pause`, `~/resume` and `~/end_session` (std_srvs/Trigger).
With a `checkpoint_dir`, every sample, the agent and the trial log are saved as they happen and
a restart on the same folder resumes (see dock_learning.online).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import signal
import threading
import time
from typing import Any, Callable, Iterator

import numpy as np
import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from dock_interfaces.msg import DockObservation, Transition as TransitionMsg, \
    TrialEvent as TrialEventMsg
from dock_ros.geometry import yaw_from_quaternion
from dock_ros.params import declare_params, Param, ParamError
from dock_ros.qos import LATCHED_QOS, SENSOR_SUB_QOS, TRIAL_QOS
from dock_ros.run import run_node
from dock_task.starts import START_PRESETS
from dock_task.task import STEP_REWARD_READINGS
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType, JumpThreshold, TimeJump
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.time import Time
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from dock_learning.algorithms import ALGORITHMS, make_agent
from dock_learning.online import (Checkpoint, CheckpointError, OnlineTrials, Outcome,
                                  Transition, TrialConfig, TrialEvent)

NODE_PARAMS: dict[str, Param] = {
    'algorithm': Param('lspi_plus', 'The learner (docs/algorithms.md).',
                       choices=tuple(ALGORITHMS)),
    'seed': Param(0, "Seed of the learner's exploration and of the drive reset's starts.",
                  low=0, high=2**31 - 1),
    'checkpoint_dir': Param('', 'Folder for the agent, trial log and sample journal; a restart '
                                'on the same folder resumes. Empty: keep nothing.'),
    'cmd_rate_hz': Param(10.0, 'How often the current command is sent (ROS clock).',
                         low=1.0, high=100.0),
    'stamped': Param(False, 'Publish cmd_vel as geometry_msgs/TwistStamped instead of Twist.'),
    'base_frame_id': Param('base_link', 'frame_id of stamped commands and of transitions.'),
    'max_decision_age_s': Param(0.05, 'Decide only on an observation that waited at most this '
                                      'long in the queue: after a long policy update, queued '
                                      'ones are skipped.', low=0.0, high=1.0, low_open=True),
    'reset': Param('wait', 'Between trials: wait (someone, or the simulator, puts the robot '
                           'at a start; restart_delay_s) or drive (the robot drives itself to '
                           'a start).', choices=('wait', 'drive')),
    'start_preset': Param('wide', 'With reset:=drive, the start distribution the robot drives '
                                  'to (dock_task.starts.START_PRESETS).',
                          choices=tuple(START_PRESETS)),
    'reset_position_deg': Param(10.0, "With reset:=drive, position angles (from the wall's "
                                      'normal through the square) the robot drives to, uniform '
                                      'within +-this; start_preset gives distances and bearings. '
                                      'The round body reaches the 0.18 m goal only within about '
                                      '19 deg of the normal (docs/unattended.md).',
                                low=0.0, high=89.0),
    'reset_view_alpha_deg': Param(80.0, 'With reset:=drive, bearings of the starts are drawn '
                                        "within this (and start_preset's): the camera must see "
                                        'the square there (a ~65 deg webcam: 25).',
                                  low=0.0, low_open=True, high=80.0),
}
"""learner_node's own parameters."""

_POSITIVE = {'low': 0.0, 'low_open': True}
_REWARD = {'low': -1e6, 'high': 1e6}
TRIAL_PARAMS: dict[str, tuple[str, dict[str, Any]]] = {
    'alpha_limit_deg': ('State space: |alpha| <= this (Table IV).', {**_POSITIVE, 'high': 180.0}),
    'distance_limit_m': ('State space: distance <= this (Table IV).',
                         {**_POSITIVE, 'high': 20.0}),
    'goal_alpha_deg': ('Goal: |alpha| <= this when the robot arrives (Table IV).',
                       {**_POSITIVE, 'high': 90.0}),
    'goal_distance_m': ('Goal: the robot arrives when its distance falls to this (Table IV).',
                        {**_POSITIVE, 'high': 5.0}),
    'goal_reward': ('Reward on docking (Table IV).', _REWARD),
    'fail_reward': ('Reward on leaving the state space or arriving off the goal bearing.',
                    _REWARD),
    'step_reward': ('Reward of every other decision.', _REWARD),
    'step_reward_reading': ("Table IV's step reward: 'constant' (step_reward each decision) or "
                            "'steps_to_go' (times the share of the distance still to go).",
                            {'choices': STEP_REWARD_READINGS}),
    'forward_speed_m_s': ('Constant forward speed while docking (a Roomba drives at most '
                          '0.5 m/s).', {**_POSITIVE, 'high': 0.5}),
    'turn_rate_deg_s': ("Rotational velocity of either action (Table IV's Vr).",
                        {**_POSITIVE, 'high': 90.0}),
    'control_period_s': ('Time between decisions (ROS clock).', {'low': 0.01, 'high': 10.0}),
    'search_step_deg': ('Search: turn by this much, then look again (Section V.B).',
                        {**_POSITIVE, 'high': 90.0}),
    'search_turn_rate_deg_s': ('Search: turn rate of a step, in place.',
                               {**_POSITIVE, 'high': 90.0}),
    'obs_timeout_s': ('Stop, and interrupt the trial, when the newest observation arrived '
                      'longer ago than this.', {**_POSITIVE, 'high': 2.0}),
    'future_stamp_tolerance_s': ('Refuse an observation stamped more than this ahead of this '
                                 "node's clock.", {'low': 0.0, 'high': 5.0}),
    'restart_delay_s': ('After a trial ends, wait this long (for the robot to be put back) '
                        'before the next starts.', {'low': 0.0, 'high': 600.0}),
    'lost_limit': ('Decisions in a row without the square that end a trial as having left '
                   'the state space.', {'low': 1, 'high': 1000}),
    'max_steps': ('Decisions before a trial is cut off (truncated).', {'low': 1, 'high': 100000}),
    'eval_every': ('After this many learning trials, run evaluation trials (0: never).',
                   {'low': 0, 'high': 100000}),
    'eval_trials': ('Greedy trials per evaluation.', {'low': 0, 'high': 100000}),
    'eval_first': ('Evaluate the untrained agent before the first learning trial (the '
                   '0-trial point of a learning curve).', {'choices': (False, True)}),
}
"""TrialConfig's fields as parameters: description and allowed range (defaults: TrialConfig's)."""

HAZARDS = ('bumper', 'cliff', 'wheel_drop')
"""The hazard/* topics that end a trial and that a drive reset stops for."""


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM until the block is done, then act on them.

    run_node's handlers raise KeyboardInterrupt wherever the main thread is: inside a callback
    that would cut a sample between the journal and the agent, or an agent's save between its
    rename and its clean-up. Only Python handlers (run_node's) are held; any other is left be.
    """
    held = (signal.SIGINT, signal.SIGTERM)
    if threading.current_thread() is not threading.main_thread() or not all(
            callable(signal.getsignal(s)) for s in held):
        yield
        return
    caught: list[tuple[int, Any]] = []
    previous = {s: signal.signal(s, lambda signum, frame: caught.append((signum, frame)))
                for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if caught:
            previous[caught[0][0]](*caught[0])


def _whole(callback: Callable) -> Callable:
    """Run a callback with signals held (see _signals_held)."""
    @functools.wraps(callback)
    def run(*args: Any) -> Any:
        with _signals_held():
            return callback(*args)
    return run


def trial_params() -> dict[str, Param]:
    """A Param for every TrialConfig field, its default the dataclass's."""
    return {f.name: Param(f.default, *TRIAL_PARAMS[f.name][:1], **TRIAL_PARAMS[f.name][1])
            for f in dataclasses.fields(TrialConfig)}


@dataclasses.dataclass(frozen=True)
class LearnerParams:
    """learner_node's own parameters, read once at start."""

    algorithm: str
    seed: int
    checkpoint_dir: str
    cmd_rate_hz: float
    stamped: bool
    base_frame_id: str
    max_decision_age_s: float
    reset: str
    start_preset: str
    reset_position_deg: float
    reset_view_alpha_deg: float


class LearnerNode(Node):
    """Wire OnlineTrials to dock/observation, cmd_vel, dock/trial and dock/transition."""

    def __init__(self, **kwargs) -> None:
        super().__init__('learner', **kwargs)
        self._warned: set[str] = set()
        values = declare_params(self, {**NODE_PARAMS, **trial_params()})
        p = LearnerParams(**{n: values[n] for n in NODE_PARAMS})
        try:
            config = TrialConfig(**{f.name: values[f.name]
                                    for f in dataclasses.fields(TrialConfig)})
        except ValueError as exc:
            raise ParamError(f'task parameters: {exc}') from None
        self.params, self.config = p, config
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        agent = make_agent(p.algorithm, config.observation_low, config.observation_high, 2,
                           np.random.default_rng(p.seed), config.reward_model)
        reset = self._drive_reset(config, p) if p.reset == 'drive' else None
        self._reset = reset
        """The drive reset (dock_learning.reset.DriveReset), or None with reset:=wait."""
        if p.checkpoint_dir:
            self.trials = OnlineTrials.resume(Checkpoint(p.checkpoint_dir, self._report),
                                              agent, config, reset, self._report)
        else:
            self.trials = OnlineTrials(agent, config, reset=reset, report=self._report)
        self._cmd_pub = self.create_publisher(TwistStamped if p.stamped else Twist, 'cmd_vel',
                                              10)
        self._trial_pub = self.create_publisher(TrialEventMsg, 'dock/trial', TRIAL_QOS)
        self._transition_pub = self.create_publisher(TransitionMsg, 'dock/transition',
                                                     QoSProfile(depth=100))
        self.create_subscription(DockObservation, 'dock/observation', self._on_observation, 10)
        self._odom: tuple[float, tuple[float, float, float]] | None = None
        self._hazards = dict.fromkeys(HAZARDS, False)
        if reset is not None:
            self.create_subscription(Odometry, 'odom', self._on_odom, SENSOR_SUB_QOS)
        # A hazard ends a trial in either reset mode, and a drive reset acts on it too.
        for name in HAZARDS:
            self.create_subscription(Bool, f'hazard/{name}',
                                     lambda msg, name=name: self._on_hazard(name, msg),
                                     LATCHED_QOS)
        self.create_service(Trigger, '~/pause', self._on_pause)
        self.create_service(Trigger, '~/resume', self._on_resume)
        self.create_service(Trigger, '~/end_session', self._on_end_session)
        self._decision_due = False
        self._decision_stamp = None
        self._ended = False
        self.create_timer(config.control_period_s, self._on_decision)
        self.create_timer(1.0 / p.cmd_rate_hz, self._on_command)
        self._clock_jump = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-1),
                          on_clock_change=False), post_callback=self._on_clock_jump)
        self.get_logger().info(
            f'learning with {p.algorithm}, resuming after trial {self.trials.trial} '
            f'({self.trials.agent.steps} samples)' if self.trials.trial else
            f'learning with {p.algorithm} from scratch')

    def _drive_reset(self, config: TrialConfig, p: LearnerParams) -> Any:
        try:
            # Imported only when asked for: the drive reset is an option of the robot's side.
            from dock_learning.reset import DriveReset, ResetConfig
        except ImportError as exc:
            raise ParamError(f'parameter reset: got {p.reset!r}, but the drive reset cannot be '
                             f'loaded ({exc}); allowed here: wait') from None
        return DriveReset(ResetConfig(position_deg=p.reset_position_deg,
                                      view_alpha_deg=p.reset_view_alpha_deg),
                          config, START_PRESETS[p.start_preset],
                          np.random.default_rng([p.seed, 1]))

    def _report(self, kind: str, message: str) -> None:
        """Log what was refused or repaired, once per kind (observations arrive at 10-30 Hz)."""
        if kind in self._warned:
            return
        self._warned.add(kind)
        self.get_logger().warning(f'{message} (said once)')

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _clock_s(self) -> float:
        """The clock an observation's age is measured on: steady, or the ROS clock on sim time.

        (Sim time can run faster than the wall: the simulated robot drives in it.)
        """
        clock = self.get_clock() if self._sim_time else self._steady
        return clock.now().nanoseconds * 1e-9

    @_whole
    def _on_observation(self, msg: DockObservation, info: dict) -> None:
        t = Time.from_msg(msg.header.stamp).nanoseconds * 1e-9
        events = self.trials.observe(t, msg.visible, msg.alpha, msg.distance,
                                     arrived=self._clock_s(), now=self._now_s())
        queued_s = (time.time_ns() - info['received_timestamp']) * 1e-9
        if self._decision_due and self.trials.observation_t == t and (
                queued_s <= self.params.max_decision_age_s):
            self._decision_due = False
            self._decision_stamp = msg.header.stamp
            self._update()
            events += self.trials.decide(t, clock=self._clock_s())
            self._publish(events, msg.header.stamp)
            self._on_command()
        else:
            self._publish(events, msg.header.stamp)
            if events:
                self._on_command()
        self._update()

    def _on_odom(self, msg: Odometry) -> None:
        q = msg.pose.pose.orientation
        yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
        self._odom = (self._clock_s(), (msg.pose.pose.position.x, msg.pose.pose.position.y,
                                        yaw))

    def _on_hazard(self, name: str, msg: Bool) -> None:
        pressed = bool(msg.data) and not self._hazards[name]
        self._hazards[name] = bool(msg.data)
        if pressed:
            # At once, not at the next command tick: the wheels stop within the sensor frame,
            # and a bump's place is dead-reckoned from the sight to this moment.
            self._on_command()

    @_whole
    def _on_clock_jump(self, jump: TimeJump) -> None:
        """The ROS clock went back (a restarted simulator, a replayed bag): start again on it."""
        running = self.trials.trial if self.trials.in_trial else None
        events = self.trials.clock_reset(self._now_s())
        self._publish(events)
        if events:
            self._on_command()
        self.get_logger().warning(
            f'the clock went back {-jump.delta.nanoseconds * 1e-9:.3f} s'
            + (f': trial {running} interrupted' if running else '')
            + '; trials go on on the new clock')

    def _on_decision(self) -> None:
        self._decision_due = True

    @_whole
    def _on_command(self) -> None:
        if self._ended:
            return
        self._update()
        clock = self._clock_s()
        odom = self._odom[1] if self._odom is not None and (
            clock - self._odom[0] <= self.config.obs_timeout_s) else None
        hazard = next((h for h in HAZARDS if self._hazards[h]), None)
        reset = self._reset
        attempts = reset.attempts if reset is not None else 0
        (speed, turn_rate), events = self.trials.command(self._now_s(), clock=clock, odom=odom,
                                                         hazard=hazard)
        if reset is not None and reset.attempts > attempts > 0:
            self.get_logger().warning(
                f'the reset after trial {self.trials.trial}: {reset.retried}; attempt '
                f'{reset.attempts} of {reset.config.max_attempts}')
        self._publish(events)
        if self.trials.update_due:
            # This tick ended a trial: its update first; the next tick's command is fresh.
            self._update()
            return
        self._send(speed, turn_rate)

    @_whole
    def _on_pause(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        if self._ended or self.trials.paused:
            response.success, response.message = False, 'not running: nothing to pause'
            return response
        running = self.trials.trial if self.trials.in_trial else None
        self._publish(self.trials.pause(self._now_s()))
        self._stop()
        self.trials.update()
        response.success = True
        response.message = 'paused: robot stopped' + (
            f', trial {running} interrupted' if running else '') + '; ~/resume goes on'
        self.get_logger().info(response.message)
        return response

    @_whole
    def _on_resume(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        response.success = not self._ended and self.trials.unpause(self._now_s())
        response.message = 'resumed: the next trial follows' if response.success else \
            'not paused or stopped: nothing to resume'
        self.get_logger().info(response.message)
        return response

    @_whole
    def _on_end_session(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        if not self._ended:
            self._publish(self.trials.pause(self._now_s(), reason='session ended'))
            self._stop()
            self._ended = True
            self.trials.update()
            if self.trials.checkpoint is not None:
                self.trials.checkpoint.close()
            # Exit once the reply has had time to go out; run_node's spin then ends cleanly.
            self.create_timer(0.5, lambda: rclpy.try_shutdown(context=self.context),
                              clock=self._steady)
        response.success = True
        response.message = (f'session ended after trial {self.trials.trial} '
                            f'({self.trials.agent.steps} samples), everything saved')
        self.get_logger().info(response.message)
        return response

    def _update(self) -> None:
        """Make a waiting policy update with the robot stopped first.

        The update holds this executor for up to seconds; the command sent before it (a drive
        reset's, say) would stand that long otherwise.
        """
        if self.trials.update_due:
            self._stop()
            self.trials.update()

    def _stop(self) -> None:
        """Send a zero command and wait (up to 1 s) until every subscriber has it."""
        self._send(0.0, 0.0)
        self._cmd_pub.wait_for_all_acked(Duration(seconds=1.0))

    def _send(self, speed: float, turn_rate: float) -> None:
        twist = Twist()
        twist.linear.x, twist.angular.z = speed, turn_rate
        if self.params.stamped:
            msg = TwistStamped(twist=twist)
            msg.header.stamp = self._decision_stamp or self.get_clock().now().to_msg()
            msg.header.frame_id = self.params.base_frame_id
            self._cmd_pub.publish(msg)
        else:
            self._cmd_pub.publish(twist)

    def _publish(self, events: list[TrialEvent | Transition],
                 stamp: TimeMsg | None = None) -> None:
        """Publish events; trial events stamped with stamp (else this node's clock now).

        Events an observation brought carry its stamp, the clock of the transitions' stamps: a
        loaded learner takes observations in late, and its own clock then runs ahead of them.
        """
        for event in events:
            if isinstance(event, Transition):
                self._publish_transition(event)
                continue
            msg = TrialEventMsg(trial=event.trial, outcome=int(event.outcome),
                                steps=event.steps, total_reward=float(event.total_reward),
                                learning=event.learning, reason=event.reason)
            msg.header.stamp = stamp or self.get_clock().now().to_msg()
            self._trial_pub.publish(msg)
            kind = 'learning' if event.learning else 'evaluation'
            because = f': {event.reason}' if event.reason else ''
            if event.outcome == Outcome.RESET_FAILED:
                self.get_logger().error(
                    f'the reset after trial {event.trial} gave up{because}; the robot stays '
                    'stopped (~/resume tries again, ~/end_session ends)')
            elif event.outcome != Outcome.STARTED:
                self.get_logger().info(
                    f'trial {event.trial} ({kind}): {event.outcome.name.lower()} after '
                    f'{event.steps} steps, return {event.total_reward:.1f}{because}')

    def _publish_transition(self, tr: Transition) -> None:
        msg = TransitionMsg(trial=tr.trial, step=tr.step, learning=tr.learning,
                            alpha=tr.obs[0], distance=tr.obs[1], action=tr.action,
                            reward=tr.reward, next_alpha=tr.next_obs[0],
                            next_distance=tr.next_obs[1], terminated=tr.terminated,
                            truncated=tr.truncated)
        msg.header.stamp = Time(nanoseconds=round(tr.t * 1e9)).to_msg()
        msg.header.frame_id = self.params.base_frame_id
        self._transition_pub.publish(msg)

    def on_exit(self) -> None:
        """Stop the robot (flushed, while the context allows it), checkpoint, close the journal."""
        if rclpy.ok(context=self.context) and not self._ended:
            self._stop()
        self.trials.update()
        if self.trials.checkpoint is not None:
            self.trials.checkpoint.close()


def main(args=None) -> None:
    run_node(LearnerNode, args, name='learner', refusals=(CheckpointError,))


if __name__ == '__main__':
    main()
