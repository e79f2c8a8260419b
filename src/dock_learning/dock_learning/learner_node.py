"""learner_node: learn to dock online from dock/observation, and drive with cmd_vel.

Every control period (on the ROS clock, so use_sim_time and bag replay work) it makes one
decision, turn left or right while driving forward, with the configured learner: on the first
observation after the period begins, so the command follows the freshest image at once (a
stamped command carries that image's stamp). It sends the current command at `cmd_rate_hz` so
a driver's watchdog never starves, and stops within `obs_timeout_s` when observations stop
arriving. Trial starts and ends go out on dock/trial.
With a `checkpoint_dir`, every sample, the agent and the trial log are saved as they happen and
a restart on the same folder resumes (see dock_learning.online).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import time

import numpy as np
import rclpy
from dock_interfaces.msg import DockObservation, TrialEvent as TrialEventMsg
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist, TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.time import Time

from dock_learning.algorithms import ALGORITHMS, make_agent
from dock_learning.online import Checkpoint, OnlineTrials, TrialConfig, TrialEvent

_NODE_PARAMS = {
    'algorithm': ('lspi_plus', f'Learner: one of {", ".join(ALGORITHMS)}.'),
    'seed': (0, "Seed of the learner's exploration."),
    'checkpoint_dir': ('', 'Folder for the agent, trial log and sample journal; a restart on '
                           'the same folder resumes. Empty: keep nothing.'),
    'cmd_rate_hz': (10.0, 'How often the current command is sent (ROS clock).'),
    'stamped': (False, 'Publish cmd_vel as geometry_msgs/TwistStamped instead of Twist.'),
    'base_frame_id': ('base_link', 'frame_id of stamped commands and trial events.'),
    'max_decision_age_s': (0.05, 'Decide only on an observation published at most this long ago '
                                '(wall clock): after a long policy update, queued ones are '
                                'skipped.'),
}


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


class LearnerNode(Node):
    """Wire OnlineTrials to dock/observation, cmd_vel and dock/trial."""

    def __init__(self, **kwargs) -> None:
        super().__init__('learner', **kwargs)
        for name, (default, description) in _NODE_PARAMS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=description))
        fields = {f.name: f for f in dataclasses.fields(TrialConfig)}
        for name, field in fields.items():
            self.declare_parameter(name, field.default, ParameterDescriptor(
                description=_field_doc(TrialConfig, name)))
        p = LearnerParams(**{n: self.get_parameter(n).value for n in _NODE_PARAMS})
        config = TrialConfig(**{n: type(fields[n].default)(self.get_parameter(n).value)
                                for n in fields})
        if p.algorithm not in ALGORITHMS:
            raise ValueError(f'unknown algorithm {p.algorithm!r}; use one of '
                             f'{", ".join(ALGORITHMS)}')
        self.params = p
        low = np.array([-math.radians(config.alpha_limit_deg), 0.0])
        high = np.array([math.radians(config.alpha_limit_deg), config.distance_limit_m])
        agent = make_agent(p.algorithm, low, high, 2, np.random.default_rng(p.seed),
                           config.reward_model)
        if p.checkpoint_dir:
            self.trials = OnlineTrials.resume(Checkpoint(p.checkpoint_dir), agent, config)
        else:
            self.trials = OnlineTrials(agent, config)
        self._cmd_pub = self.create_publisher(TwistStamped if p.stamped else Twist, 'cmd_vel',
                                              10)
        self._trial_pub = self.create_publisher(TrialEventMsg, 'dock/trial', TRIAL_QOS)
        self.create_subscription(DockObservation, 'dock/observation', self._on_observation, 10)
        self._decision_due = False
        self._decision_stamp = None
        self.create_timer(config.control_period_s, self._on_decision)
        self.create_timer(1.0 / p.cmd_rate_hz, self._on_command)
        self.get_logger().info(
            f'learning with {p.algorithm}, resuming after trial {self.trials.trial} '
            f'({self.trials.agent.steps} samples)' if self.trials.trial else
            f'learning with {p.algorithm} from scratch')

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_observation(self, msg: DockObservation, info: dict) -> None:
        t = Time.from_msg(msg.header.stamp).nanoseconds * 1e-9
        events = self.trials.observe(t, msg.visible, msg.alpha, msg.distance)
        published_ago_s = (time.time_ns() - info['source_timestamp']) * 1e-9
        if self._decision_due and published_ago_s <= self.params.max_decision_age_s:
            self._decision_due = False
            self._decision_stamp = msg.header.stamp
            events += self.trials.decide(t)
            self._publish(events)
            self._on_command()
        else:
            self._publish(events)
            if events:
                self._on_command()
        self.trials.update()

    def _on_decision(self) -> None:
        self._decision_due = True

    def _on_command(self) -> None:
        (speed, turn_rate), events = self.trials.command(self._now_s())
        self._publish(events)
        self._send(speed, turn_rate)
        self.trials.update()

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

    def _publish(self, events: list[TrialEvent]) -> None:
        for event in events:
            msg = TrialEventMsg(trial=event.trial, outcome=int(event.outcome),
                                steps=event.steps, total_reward=float(event.total_reward),
                                learning=event.learning)
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self.params.base_frame_id
            self._trial_pub.publish(msg)
            if event.outcome != TrialEventMsg.OUTCOME_STARTED:
                kind = 'learning' if event.learning else 'evaluation'
                self.get_logger().info(
                    f'trial {event.trial} ({kind}): {event.outcome.name.lower()} after '
                    f'{event.steps} steps, return {event.total_reward:.1f}')

    def shut_down(self) -> None:
        """Stop the robot (while the context still allows it), checkpoint, close the journal."""
        if rclpy.ok(context=self.context):
            self._send(0.0, 0.0)
        self.trials.update()
        if self.trials.checkpoint is not None:
            self.trials.checkpoint.close()


def _field_doc(cls: type, name: str) -> str:
    """The one-line docstring written under a dataclass field, for the parameter description."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body
    for node, after in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and getattr(node.target, 'id', None) == name and (
                isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)):
            return str(after.value.value)
    return name


def main(args=None) -> None:
    rclpy.init(args=args)
    node = LearnerNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.shut_down()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
