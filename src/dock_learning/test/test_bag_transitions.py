"""Learning offline from a bag: transitions recovered exactly, and LSPI learns from them."""

from __future__ import annotations

import math
import pathlib
import subprocess
import sys
from typing import Callable

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from dock_interfaces.msg import DockObservation, Transition, TrialEvent
from dock_learning.bag_transitions import learn_from_bag, main, read_transitions
from dock_learning.online import TrialConfig
from dock_sim import make_env
from dock_sim.bags import BagWriter
from geometry_msgs.msg import Twist

CONFIG = TrialConfig()
OUTCOMES = {'docked': 1, 'missed': 5, 'left_state_space': 2, 'timed_out': 3}
TOPICS = (('/dock/observation', 'dock_interfaces/msg/DockObservation'),
          ('/cmd_vel', 'geometry_msgs/msg/Twist'),
          ('/dock/trial', 'dock_interfaces/msg/TrialEvent'),
          ('/dock/transition', 'dock_interfaces/msg/Transition'))


class Recording:
    """A bag being written with the messages of a run, timed by the caller."""

    def __init__(self, path: pathlib.Path) -> None:
        self.bag = BagWriter(path)
        for topic, kind in TOPICS:
            self.bag.add_topic(topic, kind)

    def write(self, topic: str, when: float, msg) -> None:
        self.bag.write(topic, round(when * 1e9), serialize_message(msg))

    def observe(self, when: float, state, visible: bool = True) -> None:
        msg = DockObservation(visible=visible, alpha=float(state[0]), distance=float(state[1]))
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(when), round((when % 1) * 1e9)
        self.write('/dock/observation', when, msg)

    def command(self, when: float, action: int | None) -> None:
        twist = Twist()
        if action is not None:
            twist.linear.x, twist.angular.z = 0.1, math.radians(5) * (1 - 2 * action)
        self.write('/cmd_vel', when, twist)

    def trial(self, when: float, trial: int, outcome: int, learning: bool = True) -> None:
        self.write('/dock/trial', when, TrialEvent(trial=trial, outcome=outcome,
                                                   learning=learning))


def policy(rng: np.random.Generator, state: np.ndarray) -> int:
    """Epsilon-greedy turning toward the square."""
    return int(rng.integers(2)) if rng.random() < 0.3 else int(state[0] <= 0)


def record_runs(path: pathlib.Path, trials: int, seed: int = 0,
                then: Callable[[Recording, float], None] | None = None) -> list[tuple]:
    """A bag of a run in dock_sim, one observation and one command per decision; the truth.

    The messages are those learner_node would see and send while an epsilon-greedy
    turn-toward-the-square policy drives; `then(recording, t)` may add more at the end.
    """
    env = make_env(seed=seed)
    rng = np.random.default_rng(seed)
    truth = []
    t = 10.0
    rec = Recording(path)
    for trial in range(1, trials + 1):
        obs, info = env.reset()
        rec.trial(t - 0.05, trial, TrialEvent.OUTCOME_STARTED)
        state = info['state']
        while True:
            rec.observe(t, state)
            action = policy(rng, state)
            rec.command(t + 0.01, action)
            _, reward, terminated, truncated, info = env.step(action)
            truth.append((state, action, reward, info['state'], terminated, truncated))
            t += CONFIG.control_period_s
            state = info['state']
            if terminated or truncated:
                rec.observe(t - 0.5, state)
                rec.trial(t - 0.45, trial, OUTCOMES[info['outcome']])
                break
        t += 2.0
    if then is not None:
        then(rec, t)
    rec.bag.close()
    return truth


def record_learner_timing(path: pathlib.Path, trials: int, seed: int = 0) -> list[tuple]:
    """A bag timed as learner_node and a 10 Hz camera make it; the true transitions.

    Observations arrive every 0.1 s with 0-30 ms of jitter; the decision timer ticks every
    control period at its own phase and the decision is made on the first observation after
    the tick, its command sent 2 ms later; the command is republished at 10 Hz at another
    phase. Between decisions the observations move on (the robot drives), so a decision
    taken one observation early or late shows as a wrong state.
    """
    env = make_env(seed=seed)
    rng = np.random.default_rng(seed)
    rec = Recording(path)
    truth = []
    clock = {'obs': 5.0, 'republish': 5.013}
    drift = np.array([0.01, -0.01])

    def republish(until: float, action: int | None) -> None:
        while clock['republish'] < until:
            rec.command(clock['republish'], action)
            clock['republish'] += 0.1

    def observations(until: float, state: np.ndarray, since: float,
                     action: int | None) -> None:
        """Observations before `until`, drifting from state observed at `since`."""
        while (t := clock['obs'] + 0.1 + rng.uniform(0, 0.03)) < until:
            republish(t, action)
            rec.observe(t, state + (t - since) * drift)
            clock['obs'] = t
        republish(until, action)

    def observe_now(after: float, state: np.ndarray, action: int | None) -> float:
        t = clock['obs'] = after + rng.uniform(0.001, 0.1)
        republish(t, action)
        rec.observe(t, state)
        return t

    tick = 5.37
    for trial in range(1, trials + 1):
        _, info = env.reset()
        state, action, decided = info['state'], None, clock['obs']
        observations(tick, state, decided, None)
        while True:
            decided = observe_now(tick, state, action)  # the first after the tick
            if action is None:
                rec.trial(decided + 0.001, trial, TrialEvent.OUTCOME_STARTED)
            action = policy(rng, state)
            rec.command(decided + 0.002, action)
            tick += CONFIG.control_period_s
            _, reward, terminated, truncated, info = env.step(action)
            truth.append((state, action, reward, info['state'], terminated, truncated))
            if truncated:  # the step limit: decided on the next decision's observation
                observations(tick, state, decided, action)
                end = observe_now(tick, info['state'], action)
            elif terminated:  # seen on an observation between two decisions
                observations(tick - 0.45, state, decided, action)
                end = observe_now(tick - 0.45, info['state'], action)
            else:
                observations(tick, state, decided, action)
                state = info['state']
                continue
            rec.trial(end + 0.001, trial, OUTCOMES[info['outcome']])
            rec.command(end + 0.002, None)
            break
        tick += 2 * CONFIG.control_period_s
        observations(tick, info['state'], end, None)
    rec.bag.close()
    return truth


def assert_same(found, truth) -> None:
    """The found transitions are the true ones, in order."""
    assert len(found) == len(truth)
    for k, (got, (obs, action, reward, next_obs, terminated, truncated)) in enumerate(
            zip(found, truth)):
        np.testing.assert_allclose(got.obs, obs, atol=1e-6, err_msg=f'transition {k}')
        np.testing.assert_allclose(got.next_obs, next_obs, atol=1e-6, err_msg=f'transition {k}')
        assert (got.action, got.reward, got.terminated, got.truncated) == (
            action, reward, terminated, truncated), k


def test_transitions_are_recovered_exactly(tmp_path: pathlib.Path) -> None:
    """Every decision of the bag comes back with its state, action, reward and ending."""
    truth = record_runs(tmp_path / 'bag', trials=8)
    contents = read_transitions(tmp_path / 'bag', CONFIG)
    assert contents.source == 'reconstruction'
    assert_same(contents.transitions, truth)


@pytest.mark.parametrize('seed', [1, 2])
def test_reconstruction_follows_the_learners_decisions(tmp_path: pathlib.Path,
                                                       seed: int) -> None:
    """With the learner's timing (10 Hz camera and commands, its own decision timer).

    Every action, reward and ending is the true one. A decision whose action did not change
    sends no new command, so it is placed by time, whole periods after the last changed one;
    where the jitter puts another observation nearer that place, it is taken instead, with
    the right action all the same (526 and 533 of 562 states exact in these two runs).
    """
    truth = record_learner_timing(tmp_path / 'bag', trials=30, seed=seed)
    assert sum(t[4] for t in truth) == 30
    found = read_transitions(tmp_path / 'bag', CONFIG).transitions
    assert len(found) == len(truth)
    assert [(f.action, f.reward, f.terminated, f.truncated) for f in found] == [
        (t[1], t[2], t[4], t[5]) for t in truth]
    same = sum(np.allclose(f.obs, t[0], atol=1e-6) for f, t in zip(found, truth))
    assert same >= 0.9 * len(truth), (same, len(truth))


def test_recorded_transitions_are_used_exactly(tmp_path: pathlib.Path) -> None:
    """A bag with dock/transition gives exactly its learning transitions, not a rebuild."""
    rng = np.random.default_rng(3)
    rec = Recording(tmp_path / 'bag')
    truth = []
    for trial, learning in ((1, True), (2, False), (3, True)):
        rec.trial(trial * 100.0, trial, TrialEvent.OUTCOME_STARTED, learning)
        for step in range(1, 6):
            msg = Transition(trial=trial, step=step, learning=learning, alpha=rng.normal(),
                             distance=rng.uniform(0.2, 2.0), action=int(rng.integers(2)),
                             reward=-1.0, next_alpha=rng.normal(),
                             next_distance=rng.uniform(0.2, 2.0), terminated=step == 5,
                             truncated=False)
            rec.write('/dock/transition', trial * 100.0 + step, msg)
            rec.observe(trial * 100.0 + step, (0.3, 1.0))  # a rebuild would disagree
            rec.command(trial * 100.0 + step + 0.01, 0)
            if learning:
                truth.append(((msg.alpha, msg.distance), msg.action, msg.reward,
                              (msg.next_alpha, msg.next_distance), msg.terminated, False))
        rec.trial(trial * 100.0 + 6, trial, TrialEvent.OUTCOME_DOCKED, learning)
    rec.bag.close()
    contents = read_transitions(tmp_path / 'bag', CONFIG)
    assert contents.source == 'dock/transition'
    assert_same(contents.transitions, truth)
    assert contents.outcomes['learning'] == {'docked': 2}
    assert contents.outcomes['evaluation'] == {'docked': 1}
    assert contents.describe() == ('2 learning (2 docked) and 1 evaluation (1 docked) trials; '
                                   '10 transitions of the learning trials, from dock/transition')


@pytest.mark.parametrize('algorithm, margin', [('lspi_plus', 0.8), ('lspi', 0.15)])
def test_learning_offline_from_a_bag_docks_in_dock_sim(tmp_path: pathlib.Path, algorithm: str,
                                                       margin: float) -> None:
    """A learner taught only a bag's transitions docks far more often than random turning.

    LSPI+ plans on a model of the recorded dynamics (0.94 measured); model-free LSPI with its
    default basis learns much less from the same 40 trials (0.24 measured, docs/results.md).
    """
    record_runs(tmp_path / 'bag', trials=40, seed=1)
    agent, contents = learn_from_bag(tmp_path / 'bag', algorithm, seed=0)
    assert len(contents.transitions) > 400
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


def test_a_bag_of_evaluation_trials_says_so(tmp_path: pathlib.Path, capsys) -> None:
    """Only evaluation trials: bag_learn says exactly that, in one line, exit code 2."""
    rec = Recording(tmp_path / 'bag')
    for trial in (1, 2):
        rec.trial(trial * 10.0, trial, TrialEvent.OUTCOME_STARTED, learning=False)
        rec.observe(trial * 10.0 + 0.1, (0.1, 1.0))
        rec.command(trial * 10.0 + 0.2, 0)
        rec.trial(trial * 10.0 + 5, trial, TrialEvent.OUTCOME_DOCKED, learning=False)
    rec.bag.close()
    with pytest.raises(SystemExit) as exit_:
        main(['--bag', str(tmp_path / 'bag'), '--eval-trials', '10'])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == (
        f'bag_learn: error: {tmp_path / "bag"} holds no learning transition: it holds only '
        'evaluation trials (2, learning=false): there is nothing to learn from\n')


@pytest.mark.parametrize('make, why', [
    (lambda p: None, 'no bag at'),
    (lambda p: (p.mkdir(), (p / 'bag.mcap').write_bytes(b'garbage')), 'not an MCAP file'),
])
def test_a_missing_or_corrupt_bag_is_one_line(tmp_path: pathlib.Path, capsys, make,
                                              why: str) -> None:
    """bag_learn refuses a bag it cannot read in one line, exit code 2, no traceback."""
    make(tmp_path / 'bag')
    with pytest.raises(SystemExit) as exit_:
        main(['--bag', str(tmp_path / 'bag')])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith('bag_learn: error: ') and why in err and err.count('\n') == 1, err


def test_unknown_outcomes_are_warned_about_and_skipped(tmp_path: pathlib.Path) -> None:
    """A trial ending with outcome 99 is skipped with a warning; the others still count."""

    def odd_trial(rec: Recording, t: float) -> None:
        rec.trial(t, 9, TrialEvent.OUTCOME_STARTED)
        rec.observe(t + 0.1, (0.1, 1.0))
        rec.command(t + 0.2, 0)
        rec.observe(t + 1.1, (0.1, 0.9))
        rec.trial(t + 3.0, 9, 99)

    truth = record_runs(tmp_path / 'bag', trials=3, then=odd_trial)
    contents = read_transitions(tmp_path / 'bag', CONFIG)
    assert_same(contents.transitions, truth)
    assert contents.warnings == ['trial 9: unknown outcome 99 (known: [0, 1, 2, 3, 4, 5, 6]): '
                                 'event skipped']
    assert sum(contents.outcomes['learning'].values()) == 3


def test_a_cut_bag_is_learned_from_up_to_the_cut(tmp_path: pathlib.Path) -> None:
    """A bag whose recording was cut off gives the transitions before the cut, and says so."""
    truth = record_runs(tmp_path / 'bag', trials=10)
    mcap = tmp_path / 'bag' / 'bag.mcap'
    mcap.write_bytes(mcap.read_bytes()[:mcap.stat().st_size * 6 // 10])
    contents = read_transitions(tmp_path / 'bag', CONFIG)
    assert contents.warnings and 'is cut inside a record' in contents.warnings[0]
    found = contents.transitions
    assert 0 < len(found) < len(truth)
    assert_same(found, truth[:len(found)])


def test_importing_it_needs_no_dock_sim() -> None:
    """dock_sim is imported only where bag_learn reads a bag or evaluates."""
    code = ('import sys, dock_learning.bag_transitions, dock_learning.online; '
            "sys.exit('dock_sim' in sys.modules)")
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0
