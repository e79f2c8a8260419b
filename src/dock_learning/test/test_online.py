"""Online trials from perceptions: starts, ends, rewards, stale data, checkpoints, resume."""

from __future__ import annotations

import json
import math
import pathlib
from typing import NamedTuple

import numpy as np
import pytest

from dock_learning.algorithms import make_agent
from dock_learning.online import (Checkpoint, CheckpointError, OnlineTrials, Outcome,
                                  Transition, TrialConfig, TrialEvent)
from dock_task.task import contact_state, terminal_outcome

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



class Reports(list):
    """A reporter that keeps (kind, message) pairs."""

    def __call__(self, kind: str, message: str) -> None:
        self.append((kind, message))

    def kinds(self) -> list[str]:
        return [kind for kind, _ in self]


def transitions(events: list) -> list[Transition]:
    return [e for e in events if isinstance(e, Transition)]


def trial_events(events: list) -> list[TrialEvent]:
    return [e for e in events if isinstance(e, TrialEvent)]


def learn(folder: pathlib.Path, trials: int, t0: float = 0.0, name: str = 'lspi',
          reports: Reports | None = None) -> tuple[OnlineTrials, float, list]:
    """A learner on folder that learns `trials` docked trials; returns it, the time, events."""
    online = OnlineTrials.resume(Checkpoint(folder, reports), agent(name), CONFIG, report=reports)
    t, events = t0, []
    for _ in range(trials):
        t, more = run_to_goal(online, t + 1.0)
        events += more
    online.update()
    return online, t, events


def journal_lines(folder: pathlib.Path) -> list[str]:
    return (folder / 'samples.jsonl').read_text().splitlines()


def test_a_clock_that_goes_back_interrupts_the_trial_and_the_next_starts_on_the_new_one(
) -> None:
    """A restarted simulator's clock starts again near 0 while a trial runs at t = 205.

    The trial is interrupted (no sample spans the jump), the robot stopped, and the next trial
    starts on the new clock's first sight, not once the new clock has reached 205.
    """
    trials = OnlineTrials(agent(), CONFIG)
    run_to_goal(trials, 200.0)
    trials.observe(205.0, True, 0.0, 2.0)
    assert trials.decide(205.0)[0].outcome == Outcome.STARTED
    steps = trials.agent.steps
    events = trials.clock_reset(0.05)
    assert [(e.trial, e.outcome, e.reason) for e in events] == [
        (2, Outcome.INTERRUPTED, 'the clock went back')]
    assert trials.command(0.1)[0] == (0.0, 0.0)
    trials.observe(1.0, True, 0.1, 1.5)
    started = trials.decide(1.0)
    assert [(e.trial, e.outcome) for e in started] == [(3, Outcome.STARTED)]
    assert trials.agent.steps == steps, 'nothing learned across the jump'


def test_freshness_is_judged_by_arrival_not_by_the_stamp() -> None:
    """An observation stamped 8 s ahead, then silence: a stop obs_timeout_s after it arrived."""
    trials = OnlineTrials(agent(), CONFIG)
    trials.observe(100.0, True, 0.0, 2.0, arrived=100.0)
    trials.decide(100.0, clock=100.0)
    trials.observe(108.0, True, 0.0, 1.9, arrived=100.1)
    assert trials.command(100.5, clock=100.5)[0] != (0.0, 0.0)
    command, events = trials.command(100.7, clock=100.7)
    assert command == (0.0, 0.0)
    assert events[-1].outcome == Outcome.INTERRUPTED
    assert events[-1].reason == 'no observation for 0.5 s', 'the silence stop says why'


def test_a_stamp_from_the_future_is_refused_and_said_so() -> None:
    """A stamp more than the tolerance ahead of the receiver's clock is not taken at all."""
    reports = Reports()
    trials = OnlineTrials(agent(), CONFIG, report=reports)
    trials.observe(100.0, True, 0.0, 2.0, arrived=100.0, now=100.0)
    trials.decide(100.0, clock=100.0)
    trials.observe(108.0, True, 0.0, 1.9, arrived=100.1, now=100.1)
    assert trials.observation_t == 100.0
    assert reports.kinds() == ['future_stamp'] and '7.900 s in the future' in reports[0][1]
    trials.observe(100.2, True, 0.0, 1.9, arrived=100.2, now=100.1)
    assert trials.observation_t == 100.2, 'within the tolerance: taken'


@pytest.mark.parametrize('alpha, distance', [
    (math.nan, 1.5), (0.1, math.nan), (math.inf, 1.5), (0.1, -math.inf), (math.nan, math.nan)])
def test_non_finite_observations_count_as_not_seen_and_never_reach_the_journal(
        tmp_path, alpha, distance) -> None:
    """NaN or inf with visible=true: the square not seen, warned, and the checkpoint stays good."""
    reports = Reports()
    online, t, _ = learn(tmp_path, 1, reports=reports)
    online.observe(t + 1, True, 0.1, 2.0)
    online.decide(t + 1)
    online.observe(t + 2, True, alpha, distance)
    assert online.decide(t + 2) == [], 'one decision without the square'
    events = online.observe(t + 3, True, alpha, distance) + online.decide(t + 3)
    assert trial_events(events)[-1].outcome == Outcome.LEFT_STATE_SPACE
    online.update()
    assert 'non_finite' in reports.kinds()
    for line in journal_lines(tmp_path):
        sample = json.loads(line)
        assert all(math.isfinite(v) for v in sample['obs'] + sample['next_obs'])
    again = OnlineTrials.resume(Checkpoint(tmp_path), agent('lspi'), CONFIG)
    assert again.agent.steps == len(journal_lines(tmp_path)) == online.agent.steps


def test_a_non_finite_observation_at_a_trial_start_starts_nothing() -> None:
    """NaN values with visible=true before a trial: no trial, the robot searches."""
    trials = OnlineTrials(agent(), CONFIG, report=Reports())
    trials.observe(0.0, True, math.nan, math.nan)
    assert trials.decide(0.0) == []
    assert not trials.in_trial and trials.command(0.1)[0][1] > 0, 'searching'


def test_a_negative_distance_is_refused_not_docked(tmp_path) -> None:
    """A distance of -0.5 m: refused and warned; no +100, nothing of it journaled."""
    reports = Reports()
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG, report=reports)
    online.observe(0.0, True, 0.0, 1.0)
    online.decide(0.0)
    assert online.observe(0.5, True, 0.0, -0.5) == []
    assert online.in_trial and online.observation_t == 0.0
    assert reports.kinds() == ['negative_distance'] and '-0.5' in reports[0][1]
    online.observe(1.0, True, 0.0, 0.9)
    online.decide(1.0)
    assert [json.loads(line)['next_obs'][1] for line in journal_lines(tmp_path)] == [0.9]


def test_a_cut_last_line_is_truncated_and_later_samples_all_replay(tmp_path) -> None:
    """A crash cut the last line; more learning after the restart; every sample replays."""
    first, t, _ = learn(tmp_path, 2)
    kept = len(journal_lines(tmp_path))
    with open(tmp_path / 'samples.jsonl', 'a') as f:
        f.write('{"trial": 3, "obs": [0.1, 1.')
    reports = Reports()
    second, t, _ = learn(tmp_path, 2, t, reports=reports)
    assert reports.kinds()[0] == 'journal_cut' and 'samples.jsonl' in reports[0][1]
    lines = journal_lines(tmp_path)
    assert all(json.loads(line) for line in lines), 'no line merged into the cut one'
    assert len(lines) == kept + 2 * 3 == second.agent.steps
    third = OnlineTrials.resume(Checkpoint(tmp_path), agent('lspi'), CONFIG)
    assert third.agent.steps == len(lines)


def test_a_bad_line_in_the_middle_is_skipped_counted_and_the_agent_rebuilt(tmp_path) -> None:
    """Garbage inside the journal: said, skipped, every other sample learned."""
    learn(tmp_path, 3)
    lines = journal_lines(tmp_path)
    (tmp_path / 'samples.jsonl').write_text('\n'.join(lines[:4] + ['#garbage#'] + lines[4:])
                                            + '\n')
    reports = Reports()
    resumed = OnlineTrials.resume(Checkpoint(tmp_path, reports), agent('lspi'), CONFIG)
    assert reports.kinds() == ['journal_bad_lines', 'agent_rebuilt']
    assert 'skipped 1 unreadable line(s) (line 5)' in reports[0][1]
    assert resumed.agent.steps == len(lines) and resumed.trial == 3
    state = np.array([[0.1, 1.0]])
    np.testing.assert_allclose(resumed.agent.q_values(state),
                               _retrained(tmp_path).q_values(state))


def _truncate(path: pathlib.Path) -> None:
    path.write_bytes(path.read_bytes()[:len(path.read_bytes()) // 2])


def _flip(path: pathlib.Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize('damage', [
    _truncate, lambda p: p.write_bytes(b''), lambda p: p.write_bytes(b'garbage' * 100), _flip,
    lambda p: p.unlink()], ids=['truncated', 'empty', 'garbage', 'flipped_byte', 'missing'])
def test_a_damaged_agent_is_rebuilt_from_the_journal(tmp_path, damage) -> None:
    """agent.npz is a cache: missing or unreadable, it is rebuilt from the journal, said so."""
    learn(tmp_path, 3)
    damage(tmp_path / 'agent.npz')
    reports = Reports()
    resumed = OnlineTrials.resume(Checkpoint(tmp_path), agent('lspi'), CONFIG, report=reports)
    assert reports.kinds() == ['agent_rebuilt']
    assert str(tmp_path / 'agent.npz') in reports[0][1]
    assert resumed.agent.steps == len(journal_lines(tmp_path)) and resumed.agent.trials == 3
    state = np.array([[0.1, 1.0]])
    np.testing.assert_allclose(resumed.agent.q_values(state),
                               _retrained(tmp_path).q_values(state))
    assert OnlineTrials.resume(Checkpoint(tmp_path), agent('lspi'), CONFIG,
                               report=Reports()).agent.steps == resumed.agent.steps


def test_a_folder_that_cannot_be_written_is_refused_at_once(tmp_path) -> None:
    """A checkpoint folder that cannot be created or written: CheckpointError naming it."""
    blocker = tmp_path / 'a_file'
    blocker.write_text('')
    with pytest.raises(CheckpointError, match=f'{blocker / "checkpoint"} cannot be written'):
        Checkpoint(blocker / 'checkpoint')


def test_learning_transitions_are_exactly_the_journal_and_evaluations_are_not_in_it(
        tmp_path) -> None:
    """Learning steps come out as transitions equal to the journal; evaluation steps too.

    Evaluation trials' steps carry learning false and are not journaled.
    """
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(),
                                 TrialConfig(eval_every=1, eval_trials=1))
    t, events = run_to_goal(online, 1.0)
    t, more = run_to_goal(online, t + 1.0)
    events += more
    learned = [tr for tr in transitions(events) if tr.learning]
    evaluated = [tr for tr in transitions(events) if not tr.learning]
    journal = [json.loads(line) for line in journal_lines(tmp_path)]
    assert [(tr.trial, list(tr.obs), tr.action, tr.reward, list(tr.next_obs), tr.terminated,
             tr.truncated) for tr in learned] == [
        (s['trial'], s['obs'], s['action'], s['reward'], s['next_obs'], s['terminated'],
         s['truncated']) for s in journal]
    assert [tr.step for tr in learned] == [1, 2, 3]
    assert [tr.trial for tr in evaluated] == [2, 2, 2] and evaluated[-1].terminated
    assert len(journal) == 3


def test_pause_stops_interrupts_and_unpause_goes_on_with_the_next_trial(tmp_path) -> None:
    """Paused: stopped, the trial interrupted, no trial starts and nothing is journaled."""
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG)
    online.observe(0.0, True, 0.0, 2.0)
    online.decide(0.0)
    events = online.pause(0.5)
    assert events[-1].outcome == Outcome.INTERRUPTED and events[-1].reason == 'paused'
    journaled = journal_lines(tmp_path)
    for t in (1.0, 2.0, 3.0):
        assert online.observe(t, True, 0.0, 1.5) == [] and online.decide(t) == []
        assert online.command(t + 0.1) == ((0.0, 0.0), [])
    assert journal_lines(tmp_path) == journaled and online.paused
    assert online.unpause(3.5) and not online.unpause(3.5)
    online.observe(4.5, True, 0.0, 1.5)
    assert trial_events(online.decide(4.5))[0] == TrialEvent(2, Outcome.STARTED, 0, 0.0, True)


class Status(NamedTuple):
    """What the reset double returns (dock_learning.reset.ResetStatus's fields)."""

    command: tuple[float, float]
    done: bool
    failed: str | None


class ScriptedReset:
    """A stand-in for DriveReset that follows a script of statuses and records its inputs."""

    def __init__(self, script: list[Status]) -> None:
        self.script = list(script)
        self.begun: list[tuple[float, Outcome]] = []
        self.steps: list[tuple] = []
        self.located: list[tuple] = []

    def begin(self, t: float, outcome: Outcome) -> None:
        self.begun.append((t, outcome))

    def step(self, t, obs, odom, hazard) -> Status:
        self.steps.append((t, obs, odom, hazard))
        return self.script.pop(0)

    def locate(self, alpha: float, distance: float, odom) -> None:
        self.located.append((alpha, distance, odom))


def test_a_drive_reset_commands_between_trials_and_journals_nothing(tmp_path) -> None:
    """After a trial the reset's commands are sent; no sample, no transition; then a trial."""
    reset = ScriptedReset([Status((-0.1, 0.0), False, None), Status((0.0, 0.3), False, None),
                           Status((0.0, 0.0), True, None)])
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG, reset=reset)
    t, _ = run_to_goal(online, 1.0)
    assert reset.begun == [(t, Outcome.DOCKED)] and online.resetting
    journaled = journal_lines(tmp_path)
    online.observe(t + 0.1, True, 0.2, 0.5)
    assert online.decide(t + 0.1) == []
    assert online.command(t + 0.1, odom=(1.0, 0.0, 0.0), hazard='bumper') == (
        (-0.1, 0.0), [])
    assert reset.steps[0] == (t + 0.1, (True, 0.2, 0.5), (1.0, 0.0, 0.0), 'bumper')
    assert reset.located == [], 'not located while resetting (the reset sees for itself)'
    assert online.command(t + 0.2)[0] == (0.0, 0.3)
    assert online.command(t + 0.3) == ((0.0, 0.0), []) and not online.resetting
    assert journal_lines(tmp_path) == journaled
    online.observe(t + 0.4, True, 0.1, 1.2)
    assert trial_events(online.decide(t + 0.4))[0].outcome == Outcome.STARTED


def test_a_reset_that_gives_up_stops_the_robot_and_says_why() -> None:
    """failed: RESET_FAILED with the reason, the robot still, no trial until unpause()."""
    reset = ScriptedReset([Status((0.0, 0.3), False, None),
                           Status((0.0, 0.3), False, 'square not found after 3 attempts')])
    online = OnlineTrials(agent(), CONFIG, reset=reset)
    t, _ = run_to_goal(online, 1.0)
    online.command(t + 0.1)
    command, events = online.command(t + 0.2)
    assert command == (0.0, 0.0)
    assert events == [TrialEvent(1, Outcome.RESET_FAILED, 0, 0.0, True,
                                 'square not found after 3 attempts')]
    assert online.stopped
    online.observe(t + 2, True, 0.0, 1.0)
    assert online.decide(t + 2) == [] and online.command(t + 2) == ((0.0, 0.0), [])
    assert online.unpause(t + 3) and reset.begun[-1] == (t + 3, Outcome.INTERRUPTED)


def test_the_first_trial_hands_its_sighting_and_odometry_to_the_reset(tmp_path) -> None:
    """In a trial, with the square in view and odometry, the reset is told where it is.

    The session's first start is in front of the square: the reset measures position angles
    from there (dock_learning.reset.DriveReset.locate), not from where the first trial ends.
    """
    reset = ScriptedReset([])
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG, reset=reset)
    online.observe(0.0, True, 0.1, 1.2)
    online.decide(0.0)
    online.command(0.05)
    assert reset.located == [], 'no odometry, nothing to locate with'
    online.command(0.1, odom=(0.5, 0.2, 3.0))
    assert reset.located == [(0.1, 1.2, (0.5, 0.2, 3.0))]
    online.observe(0.15, False, 0.0, 0.0)
    online.command(0.2, odom=(0.5, 0.2, 3.0))
    assert len(reset.located) == 1, 'not while the square is out of view'


def test_a_bump_ends_a_trial_as_missed_with_the_fail_reward_then_the_reset_begins(
        tmp_path) -> None:
    """A bump in a trial: stopped at once, MISSED with a reason, a terminal sample journaled."""
    reset = ScriptedReset([Status((-0.1, 0.0), False, None)])
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG, reset=reset)
    online.observe(0.0, True, 0.0, 1.0)
    online.decide(0.0)
    online.observe(1.0, True, 0.05, 0.9)
    online.decide(1.0)
    online_command = online.command(1.1)[0]
    assert online_command[0] > 0
    online.observe(1.2, True, 0.06, 0.85)
    command, events = online.command(1.25, hazard='bumper')
    assert command == (0.0, 0.0)
    ended = trial_events(events)[-1]
    assert ended.outcome == Outcome.MISSED and 'bump' in ended.reason and ended.steps == 2
    last = json.loads(journal_lines(tmp_path)[-1])
    assert last['reward'] == CONFIG.fail_reward and last['terminated']
    # Where the bump came: 0.05 s after the last sight, dead-reckoned along the approach.
    assert last['next_obs'] == pytest.approx(list(contact_state(
        0.06, 0.85, *online_command, 0.05)))
    assert last['next_obs'][1] < 0.85
    assert reset.begun == [(1.25, Outcome.MISSED)] and online.resetting
    assert online.command(1.3, hazard='bumper') == ((-0.1, 0.0), [])
    assert reset.steps[-1][3] == 'bumper', 'the reset is told of the bump and backs off'


@pytest.mark.parametrize('alpha_deg, distance, outcome', [
    (1.0, 0.188, Outcome.DOCKED), (8.0, 0.188, Outcome.MISSED), (1.0, 0.25, Outcome.MISSED)])
def test_a_bump_at_the_goal_before_a_frame_shows_it_is_docked(
        tmp_path, alpha_deg: float, distance: float, outcome: Outcome) -> None:
    """The bumper 0.1 s after a sight 0.188 m out, the square ahead: the robot is at the goal.

    Table IV's goal (0.18 m from the centre) is 0.01 m in front of the body: the bump is the
    arrival, docked with the goal reward at the dead-reckoned state; off the goal's bearing, or
    too far out to have reached the goal, it stays a failure.
    """
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG)
    online.observe(0.0, True, 0.0, 0.5)
    online.decide(0.0)
    online.observe(1.0, True, math.radians(alpha_deg), distance)
    online.decide(1.0)
    command, events = online.command(1.1, hazard='bumper')
    assert command == (0.0, 0.0)
    ended = trial_events(events)[-1]
    assert ended.outcome == outcome and '(bumper)' in ended.reason
    last = json.loads(journal_lines(tmp_path)[-1])
    assert last['terminated'] and last['reward'] == (
        CONFIG.goal_reward if outcome == Outcome.DOCKED else CONFIG.fail_reward)
    assert (terminal_outcome(*last['next_obs'], CONFIG) == Outcome.DOCKED) == (
        outcome == Outcome.DOCKED), 'the sample agrees with the task reward of its next state'


def test_a_bump_is_dead_reckoned_from_the_sights_frame_not_its_arrival(tmp_path) -> None:
    """A sight 0.190 m out arrives 0.1 s after its frame; the bump comes 0.01 s later: docked.

    The robot drove on at 0.1 m/s while perception worked, so it touched at about 0.179 m.
    Counted from the arrival only (as before), the contact was 0.189 m out, a miss: in a loaded
    graph that called a third of the bumps at the goal failures. A stamp on another clock
    (beyond obs_timeout_s) is not taken for latency.
    """
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG)
    online.observe(0.0, True, 0.0, 0.5, arrived=0.0, now=0.0)
    online.decide(0.0)
    online.observe(0.9, True, 0.0, 0.190, arrived=1.0, now=1.0)
    online.decide(1.0)
    assert online.command(1.0)[0][0] == CONFIG.forward_speed_m_s
    _, events = online.command(1.01, hazard='bumper')
    assert [e.outcome for e in trial_events(events)] == [Outcome.DOCKED]
    assert json.loads(journal_lines(tmp_path)[-1])['next_obs'][1] == pytest.approx(
        0.190 - CONFIG.forward_speed_m_s * 0.11, abs=1e-3)

    online = OnlineTrials.resume(Checkpoint(tmp_path / 'apart'), agent(), CONFIG)
    online.observe(0.0, True, 0.0, 0.5, arrived=0.0, now=0.0)
    online.decide(0.0)
    online.observe(0.9 - 100.0, True, 0.0, 0.190, arrived=1.0, now=1.0)
    online.decide(1.0)
    _, events = online.command(1.01, hazard='bumper')
    assert [e.outcome for e in trial_events(events)] == [Outcome.MISSED]


def test_a_bump_long_after_the_last_sight_is_not_docked(tmp_path) -> None:
    """A sight older than obs_timeout_s says nothing of where the bump came: a failure."""
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG)
    online.observe(0.0, True, 0.0, 0.5)
    online.decide(0.0)
    online.observe(1.0, True, 0.0, 0.19)
    online.decide(1.0)
    _, events = online.command(1.0 + CONFIG.obs_timeout_s + 0.1, hazard='bumper')
    assert [e.outcome for e in trial_events(events)] == [Outcome.MISSED]


@pytest.mark.parametrize('hazard', ['cliff', 'wheel_drop'])
def test_a_cliff_or_wheel_drop_interrupts_a_trial_and_journals_no_sample(
        tmp_path, hazard: str) -> None:
    """A cliff or a wheel drop in a trial: stopped at once, INTERRUPTED, the step not learned."""
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG)
    online.observe(0.0, True, 0.0, 1.0)
    online.decide(0.0)
    online.observe(0.5, True, 0.0, 0.95)
    command, events = online.command(0.6, hazard=hazard)
    assert command == (0.0, 0.0)
    assert trial_events(events)[-1] == TrialEvent(1, Outcome.INTERRUPTED, 0, 0.0, True,
                                                  f'{hazard.replace("_", " ")} during the trial')
    assert journal_lines(tmp_path) == [] and not online.in_trial


def test_a_bearing_beyond_a_turn_is_the_same_bearing() -> None:
    """A bearing of 2 pi + 0.02 rad is 0.02 rad: the trial goes on, not out of the space."""
    trials = OnlineTrials(agent(), CONFIG)
    trials.observe(0.0, True, 0.0, 2.0)
    trials.decide(0.0)
    assert trials.observe(0.5, True, 2 * math.pi + 0.02, 1.9) == [] and trials.in_trial
    assert trials.observe(1.0, True, 4.0, 1.9)[-1].outcome == Outcome.LEFT_STATE_SPACE


def test_a_trial_ended_by_a_command_tick_restarts_on_time_with_stamps_behind() -> None:
    """Stamps 5 s behind the receiver's clock, a trial ended on a command tick (a bump).

    The restart delay counts on the stamps' clock from the newest observation at the end, so
    the next trial starts restart_delay_s later, not 5 s more (the lag) later.
    """
    lag_s = 5.0
    online = OnlineTrials(agent(), CONFIG)
    clock = 100.0
    online.observe(clock - lag_s, True, 0.0, 2.0, arrived=clock, now=clock)
    online.decide(clock - lag_s, clock=clock)
    assert online.in_trial
    _, ended = online.command(clock + 0.1, clock=clock + 0.1, hazard='bumper')
    assert [e.outcome for e in trial_events(ended)] == [Outcome.MISSED]
    started = []
    for tick in range(1, 21):
        at = clock + 0.1 + 0.1 * tick
        online.observe(at - lag_s, True, 0.0, 1.5, arrived=at, now=at)
        started += [(round(at - clock, 1), e.outcome) for e in trial_events(
            online.decide(at - lag_s, clock=at))]
    # The newest observation at the end arrived at 0.0; the first one stamped more than
    # restart_delay_s after it (0.1 s apart) starts the trial.
    assert started == [(round(CONFIG.restart_delay_s + 0.1, 1), Outcome.STARTED)]


@pytest.mark.parametrize('lag_s, late_s', [(5.0, 0.0), (0.0, 0.3)],
                         ids=['stamps_5_s_in_the_past', 'out_of_order_by_0_3_s'])
def test_stamps_in_the_past_or_out_of_order_are_tolerated(tmp_path, lag_s: float,
                                                          late_s: float) -> None:
    """Stamps lag_s behind the receiver's clock, or an image late_s older arriving after one.

    As learner_node calls it: freshness by arrival, so an old stamp still drives; an older
    image arriving late is taken as the newest (its values are late_s old, the robot moves
    on). The trial docks with every step journaled, and the next trial starts once the
    stamps have passed the end by restart_delay_s.
    """
    online = OnlineTrials.resume(Checkpoint(tmp_path), agent(), CONFIG)
    clock, events = 100.0, []

    def seen(at: float, stamp: float, distance: float) -> None:
        events.extend(online.observe(stamp, True, 0.0, distance, arrived=at, now=at))

    for distance in (2.0, 1.7, 1.4, 1.1):
        seen(clock, clock - lag_s, distance)
        events.extend(online.decide(clock - lag_s, clock=clock))
        seen(clock + 0.5, clock + 0.5 - lag_s, distance - 0.1)
        if late_s:
            seen(clock + 0.6, clock + 0.5 - late_s, distance - 0.05)
            assert online.observation_t == pytest.approx(clock + 0.5 - late_s), 'taken'
        command, more = online.command(clock + 0.7, clock=clock + 0.7)
        assert command[0] == CONFIG.forward_speed_m_s and more == [], 'driving'
        clock += 1.0
    seen(clock, clock - lag_s, 0.17)
    ended = trial_events(events)
    assert [(e.trial, e.outcome) for e in ended] == [(1, Outcome.STARTED), (1, Outcome.DOCKED)]
    assert ended[-1].steps == 4 and ended[-1].total_reward == pytest.approx(3 * -1.0 + 100.0)
    online.update()
    assert len(journal_lines(tmp_path)) == online.agent.steps == 4
    for dt in (0.2, 0.4):
        seen(clock + dt, clock + dt - lag_s, 1.5)
        assert online.decide(clock + dt - lag_s, clock=clock + dt) == [], 'restart delay'
    seen(clock + 0.6, clock + 0.6 - lag_s, 1.5)
    started = online.decide(clock + 0.6 - lag_s, clock=clock + 0.6)
    assert [(e.trial, e.outcome) for e in started] == [(2, Outcome.STARTED)]
