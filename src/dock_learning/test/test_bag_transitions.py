"""Learning offline from a bag: transitions recovered exactly, and LSPI learns from them."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from dock_interfaces.msg import DockObservation, TrialEvent
from dock_learning.bag_transitions import learn_from_bag, transitions_from_bag
from dock_learning.online import TrialConfig
from dock_sim import make_env
from dock_sim.bags import BagWriter
from geometry_msgs.msg import Twist

CONFIG = TrialConfig()


def record_runs(path: pathlib.Path, trials: int, seed: int = 0) -> list[tuple]:
    """Write a bag of a run in dock_sim; return its true transitions.

    The messages are those learner_node would see and send while an epsilon-greedy
    turn-toward-the-square policy drives.
    """
    env = make_env(seed=seed)
    rng = np.random.default_rng(seed)
    truth = []
    t = 10.0
    with BagWriter(path) as bag:
        for topic, kind in (('/dock/observation', 'dock_interfaces/msg/DockObservation'),
                            ('/cmd_vel', 'geometry_msgs/msg/Twist'),
                            ('/dock/trial', 'dock_interfaces/msg/TrialEvent')):
            bag.add_topic(topic, kind)

        def write(topic: str, when: float, msg) -> None:
            bag.write(topic, round(when * 1e9), serialize_message(msg))

        def observe(when: float, state: np.ndarray) -> None:
            msg = DockObservation(visible=True, alpha=float(state[0]),
                                  distance=float(state[1]))
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(when), round(
                (when % 1) * 1e9)
            write('/dock/observation', when, msg)

        for trial in range(1, trials + 1):
            obs, info = env.reset()
            write('/dock/trial', t - 0.05, TrialEvent(trial=trial, learning=True,
                                                    outcome=TrialEvent.OUTCOME_STARTED))
            state = info['state']
            while True:
                observe(t, state)
                action = int(rng.integers(2)) if rng.random() < 0.3 else int(state[0] <= 0)
                twist = Twist()
                twist.linear.x, twist.angular.z = 0.1, math.radians(5) * (1 - 2 * action)
                write('/cmd_vel', t + 0.01, twist)
                _, reward, terminated, truncated, info = env.step(action)
                truth.append((state, action, reward, info['state'], terminated, truncated))
                t += CONFIG.control_period_s
                state = info['state']
                if terminated or truncated:
                    observe(t - 0.5, state)
                    outcome = {'docked': 1, 'missed': 5, 'left_state_space': 2,
                               'timed_out': 3}[info['outcome']]
                    write('/dock/trial', t - 0.45, TrialEvent(trial=trial, outcome=outcome,
                                                            learning=True))
                    break
            t += 2.0
    return truth


def test_transitions_are_recovered_exactly(tmp_path: pathlib.Path) -> None:
    """Every decision of the bag comes back with its state, action, reward and ending."""
    truth = record_runs(tmp_path / 'bag', trials=8)
    found = transitions_from_bag(tmp_path / 'bag', CONFIG)
    assert len(found) == len(truth)
    for got, (obs, action, reward, next_obs, terminated, truncated) in zip(found, truth):
        np.testing.assert_allclose(got.obs, obs, atol=1e-6)
        np.testing.assert_allclose(got.next_obs, next_obs, atol=1e-6)
        assert (got.action, got.reward, got.terminated, got.truncated) == (
            action, reward, terminated, truncated)


@pytest.mark.parametrize('algorithm, margin', [('lspi_plus_known_task', 0.8), ('lspi', 0.15)])
def test_learning_offline_from_a_bag_docks_in_dock_sim(tmp_path: pathlib.Path, algorithm: str,
                                                       margin: float) -> None:
    """A learner taught only a bag's transitions docks far more often than random turning.

    LSPI+ knowing the task plans on a model of the recorded dynamics (0.94 measured); model-free
    LSPI learns much less from the same 40 trials.
    """
    record_runs(tmp_path / 'bag', trials=40, seed=1)
    agent, count = learn_from_bag(tmp_path / 'bag', algorithm, seed=0)
    assert count > 400
    env = make_env(seed=3).batch(500, seed=4)
    obs, _ = env.reset()
    while not env.done.all():
        obs, *_ = env.step(agent.greedy_batch(obs))
    learned = np.mean(env.outcome == 1)
    obs, _ = env.reset()
    rng = np.random.default_rng(5)
    while not env.done.all():
        obs, *_ = env.step(rng.integers(0, 2, size=500))
    random = np.mean(env.outcome == 1)
    assert learned > random + margin, (learned, random)


def test_a_bag_without_trials_is_refused(tmp_path: pathlib.Path) -> None:
    """A bag with no learning trial says what it needs."""
    with BagWriter(tmp_path / 'empty') as bag:
        bag.add_topic('/cmd_vel', 'geometry_msgs/msg/Twist')
        bag.write('/cmd_vel', 1, serialize_message(Twist()))
    with pytest.raises(ValueError, match='dock/trial'):
        learn_from_bag(tmp_path / 'empty')
