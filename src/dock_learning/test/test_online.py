"""Online trials from perceptions: starts, ends, rewards, stale data, checkpoints, resume."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dock_learning.algorithms import make_agent
from dock_learning.online import Checkpoint, OnlineTrials, Outcome, TrialConfig

LOW = np.array([-math.radians(80), 0.0])
HIGH = np.array([math.radians(80), 3.0])
CONFIG = TrialConfig(eval_every=0)


def agent(name: str = 'q_learning', seed: int = 0):
    """A fresh learner of the state box of Table IV."""
    return make_agent(name, LOW, HIGH, 2, np.random.default_rng(seed))


def run_to_goal(trials: OnlineTrials, t0: float, steps: int = 3) -> tuple[float, list]:
    """Drive a trial from 1 m to the goal at one decision a second; return (t, events)."""
    events = []
    t = t0
    for i in range(steps):
        events += trials.observe(t, True, 0.0, 1.0 - 0.2 * i)
        events += trials.decide(t)
        t += 1.0
    events += trials.observe(t, True, math.radians(2), 0.17)
    return t, events


def test_a_trial_starts_on_sight_and_docks_with_the_goal_reward() -> None:
    """Seeing the square starts a trial; docking gives +100; the update follows the stop."""
    trials = OnlineTrials(agent(), CONFIG)
    t, events = run_to_goal(trials, 10.0)
    started, ended = events[0], events[-1]
    assert started.outcome == Outcome.STARTED and started.trial == 1 and started.learning
    assert ended.outcome == Outcome.DOCKED
    assert ended.steps == 3
    assert ended.total_reward == pytest.approx(2 * -1.0 + 100.0)
    assert trials.command(t)[0] == (0.0, 0.0)
    assert trials.agent.steps == 3 and trials.agent.trials == 0, 'the update waits for update()'
    trials.update()
    assert trials.agent.trials == 1


def test_actions_become_turn_commands_at_the_forward_speed() -> None:
    """During a trial the command is the forward speed and +-5 deg/s (left positive)."""
    trials = OnlineTrials(agent(), CONFIG)
    trials.observe(0.0, True, 0.3, 2.0)
    trials.decide(0.0)
    (speed, turn), _ = trials.command(0.1)
    assert speed == 0.1
    assert abs(turn) == pytest.approx(math.radians(5.0))
    assert (turn > 0) == (trials._action == 0)


@pytest.mark.parametrize('alpha_deg, distance, outcome', [
    (12.0, 0.15, Outcome.MISSED), (85.0, 1.0, Outcome.LEFT_STATE_SPACE),
    (0.0, 3.2, Outcome.LEFT_STATE_SPACE)])
def test_failures_end_with_the_fail_reward(alpha_deg, distance, outcome) -> None:
    """Arriving off the goal or leaving the state space ends with -50 (Table IV)."""
    trials = OnlineTrials(agent(), CONFIG)
    trials.observe(0.0, True, 0.0, 2.0)
    trials.decide(0.0)
    events = trials.observe(0.5, True, math.radians(alpha_deg), distance)
    assert events[-1].outcome == outcome
    assert events[-1].total_reward == -50.0


def test_losing_the_square_ends_the_trial_after_the_limit() -> None:
    """Decisions without the square in view end the trial as having left the state space."""
    trials = OnlineTrials(agent(), CONFIG)
    trials.observe(0.0, True, 0.0, 2.0)
    trials.decide(0.0)
    trials.observe(1.0, False, math.nan, math.nan)
    assert trials.decide(1.0) == []
    trials.observe(2.0, False, math.nan, math.nan)
    events = trials.decide(2.0)
    assert events[-1].outcome == Outcome.LEFT_STATE_SPACE


def test_stale_observations_stop_the_robot_and_interrupt_the_trial() -> None:
    """No observation for obs_timeout_s: the command becomes a stop, the trial interrupted."""
    trials = OnlineTrials(agent(), CONFIG)
    trials.observe(0.0, True, 0.0, 2.0)
    trials.decide(0.0)
    assert trials.command(0.4)[0] != (0.0, 0.0)
    command, events = trials.command(0.6)
    assert command == (0.0, 0.0)
    assert events[-1].outcome == Outcome.INTERRUPTED
    trials.observe(5.0, True, 0.1, 1.5)
    assert trials.decide(5.0)[0].outcome == Outcome.STARTED


def test_search_turns_in_steps_when_nothing_is_seen() -> None:
    """Without the square the robot turns in place for one 10 deg step, then looks."""
    trials = OnlineTrials(agent(), CONFIG)
    trials.observe(0.0, False, math.nan, math.nan)
    trials.decide(0.0)
    turning, _ = trials.command(0.1)
    assert turning[0] == 0.0 and turning[1] == pytest.approx(math.radians(20.0))
    trials.observe(0.9, False, math.nan, math.nan)
    assert trials.command(0.9)[0] == (0.0, 0.0)


def test_step_limit_truncates() -> None:
    """At max_steps decisions the trial times out, the last sample marked truncated."""
    trials = OnlineTrials(agent(), TrialConfig(eval_every=0, max_steps=3))
    events = []
    for i in range(4):
        events += trials.observe(float(i), True, 0.0, 2.0)
        events += trials.decide(float(i))
    assert events[-1].outcome == Outcome.TIMED_OUT and events[-1].steps == 3


def test_evaluation_trials_follow_every_few_learning_trials() -> None:
    """After eval_every learning trials come eval_trials greedy ones that do not learn."""
    trials = OnlineTrials(agent(), TrialConfig(eval_every=2, eval_trials=2))
    t, learned = 0.0, []
    for _ in range(5):
        t, events = run_to_goal(trials, t + 1.0)
        learned.append(events[-1].learning)
    assert learned == [True, True, False, False, True]
    trials.update()
    assert trials.agent.trials == 3


def test_eval_first_evaluates_the_untrained_agent_first() -> None:
    """With eval_first the curve gets its 0-trial point: greedy trials before any learning."""
    trials = OnlineTrials(agent(), TrialConfig(eval_every=2, eval_trials=2, eval_first=True))
    t, learned = 0.0, []
    for _ in range(7):
        t, events = run_to_goal(trials, t + 1.0)
        learned.append(events[-1].learning)
    assert learned == [False, False, True, True, False, False, True]


def test_checkpoint_survives_a_kill_mid_trial(tmp_path) -> None:
    """A learner killed mid-trial resumes from its folder with every sample it had taken."""
    first = OnlineTrials.resume(Checkpoint(tmp_path), agent('lspi'), CONFIG)
    t, _ = run_to_goal(first, 0.0)
    first.observe(t + 1, True, 0.2, 2.0)
    first.decide(t + 1)
    first.observe(t + 2, True, 0.15, 1.9)
    first.decide(t + 2)
    first.observe(t + 3, True, 0.1, 1.8)
    first.decide(t + 3)
    assert first.agent.steps == 5
    second = OnlineTrials.resume(Checkpoint(tmp_path), agent('lspi'), CONFIG)
    assert second.agent.steps == 5
    assert [entry['outcome'] for entry in second.log] == ['docked', 'interrupted']
    assert second.trial == 2
    np.testing.assert_allclose(second.agent.q_values(np.array([[0.1, 1.0]])),
                               _retrained(tmp_path).q_values(np.array([[0.1, 1.0]])))
    _, events = run_to_goal(second, t + 10)
    assert events[0].trial == 3


def _retrained(folder):
    """An agent taught the journal from scratch, trial by trial, as the first one learned."""
    fresh = agent('lspi')
    trial = None
    for s in Checkpoint(folder).samples():
        if trial is not None and s['trial'] != trial:
            fresh.end_trial()
        trial = s['trial']
        fresh.observe(np.array(s['obs']), s['action'], s['reward'], np.array(s['next_obs']),
                      s['terminated'], s['truncated'])
    fresh.end_trial()
    return fresh


def test_a_cut_journal_line_is_dropped(tmp_path) -> None:
    """A journal whose last line a crash cut short still loads, without that line."""
    checkpoint = Checkpoint(tmp_path)
    checkpoint.append_sample({'trial': 1, 'reward': -1.0})
    with open(checkpoint.journal_path, 'a') as f:
        f.write('{"trial": 1, "rew')
    assert checkpoint.samples() == [{'trial': 1, 'reward': -1.0}]
