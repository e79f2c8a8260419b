"""The soak's judge of uncommanded motion (scripts/soak.py's Watch), on made-up message streams.

A pose that moved with no command since the previous one counts from the newest command; while
a restarted learner is not yet matched by the probe, its commands reach the driver unseen here,
so no pose is judged until the match and the first command heard after it.
"""

from __future__ import annotations

import importlib.util
import pathlib
import sys
import types

from dock_interfaces.msg import DockObservation, TrialEvent
from geometry_msgs.msg import Twist

ROOT = pathlib.Path(__file__).resolve().parents[1]
SPEC = importlib.util.spec_from_file_location('soak', ROOT / 'scripts' / 'soak.py')
soak = importlib.util.module_from_spec(SPEC)
sys.modules['soak'] = soak  # its dataclasses look their module up
SPEC.loader.exec_module(soak)


def info(t: float) -> dict:
    return {'received_timestamp': int(t * 1e9)}


def pose(watch, t: float, distance: float, alpha: float = 0.0) -> None:
    msg = DockObservation()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int((t % 1) * 1e9)
    msg.distance, msg.alpha = distance, alpha
    watch.on_truth(msg, info(t))


def command(watch, t: float, speed: float) -> None:
    msg = Twist()
    msg.linear.x = speed
    watch.on_cmd(msg, info(t))


def trial_end(watch, t: float) -> None:
    msg = TrialEvent()
    msg.outcome = TrialEvent.OUTCOME_INTERRUPTED
    watch.on_trial(msg, info(t))


def driving_then_silence(watch, until: float) -> None:
    """Commands at 10 Hz until 10 s, then none; poses at 10 Hz, moving at 0.1 m/s to `until`."""
    for i in range(100):
        command(watch, i * 0.1, 0.1)
    for i in range(1, int(until * 10) + 1):
        pose(watch, i * 0.1, 2.0 - 0.01 * i)


def test_motion_after_the_last_command_counts_from_it() -> None:
    watch = soak.Watch(start_s=0.0)
    matched(watch, 1)
    driving_then_silence(watch, until=10.7)
    assert abs(watch.longest_uncommanded_s - 0.8) < 1e-6
    assert abs(watch.longest_uncommanded_at_s - 10.7) < 1e-6


def matched(watch, total: int) -> None:
    """The probe's cmd_vel subscription has matched `total` publishers so far."""
    watch.on_cmd_matched(types.SimpleNamespace(total_count=total))


def test_motion_before_the_first_learner_is_matched_is_not_judged() -> None:
    """At the start the learner's first commands can reach the driver before this probe."""
    watch = soak.Watch(start_s=0.0)
    for i in range(1, 30):
        pose(watch, i * 0.1, 2.0 - 0.01 * i)
    assert (watch.longest_uncommanded_s, watch.longest_uncommanded_at_s) == (0.0, None)
    matched(watch, 1)
    command(watch, 3.0, 0.1)
    pose(watch, 3.1, 1.7)
    pose(watch, 3.8, 1.69)
    assert abs(watch.longest_uncommanded_s - 0.8) < 1e-6


def test_motion_while_a_restarted_learner_is_unmatched_is_not_judged() -> None:
    watch = soak.Watch(start_s=0.0)
    matched(watch, 1)
    driving_then_silence(watch, until=10.3)
    watch.learner_restarted()
    # The new learner drives from 12 s on; the probe matches it only at 14 s.
    for i in range(104, 140):
        pose(watch, i * 0.1, 0.97 - 0.01 * max(0, i - 120))
    assert abs(watch.longest_uncommanded_s - 0.4) < 1e-6, 'nothing judged before the match'
    matched(watch, 2)
    pose(watch, 14.0, 0.97 - 0.01 * 21)
    assert abs(watch.longest_uncommanded_s - 0.4) < 1e-6, \
        'matched, but no command of the new learner yet: its earlier ones may still drive'
    command(watch, 14.05, 0.1)
    for i in range(141, 150):
        pose(watch, i * 0.1, 0.97 - 0.01 * (i - 120))
    assert abs(watch.longest_uncommanded_s - 0.85) < 1e-6, 'judged from its first command on'


def test_motion_in_a_link_outage_is_judged_apart_from_the_link_back() -> None:
    """During an outage nothing reaches the robot; after it, motion counts from the link back."""
    watch = soak.Watch(start_s=0.0)
    matched(watch, 1)
    watch.link_outage(9.0, 10.5)
    driving_then_silence(watch, until=11.3)
    assert abs(watch.longest_uncommanded_s - 1.4) < 1e-6, 'the plain figure keeps all of it'
    assert abs(watch.longest_outside_outage_s - 0.8) < 1e-6, 'from 10.5 s, the link back'
    assert abs(watch.longest_outside_outage_at_s - 11.3) < 1e-6


def test_motion_inside_an_outage_alone_is_not_judged_outside_outages() -> None:
    watch = soak.Watch(start_s=0.0)
    matched(watch, 1)
    watch.link_outage(9.5, 12.0)
    driving_then_silence(watch, until=11.9)
    assert abs(watch.longest_uncommanded_s - 2.0) < 1e-6
    assert (watch.longest_outside_outage_s, watch.longest_outside_outage_at_s) == (0.0, None)


def journal_of_trials(folder: pathlib.Path, trials: list[list[dict]]) -> None:
    """A checkpoint whose journal and trial log hold these trials' samples, as a learner's."""
    from dock_learning.online import Checkpoint
    store = Checkpoint(folder)
    for n, samples in enumerate(trials, start=1):
        for sample in samples:
            store.append_sample({**sample, 'trial': n})
    store.write_trials([{'trial': n, 'outcome': 'docked', 'learning': True}
                        for n in range(1, len(trials) + 1)])
    store.close()


def sample(alpha: float, action: int, reward: float, terminated: bool) -> dict:
    return {'obs': [alpha, 1.0], 'action': action, 'reward': reward,
            'next_obs': [alpha, 0.9], 'terminated': terminated, 'truncated': False}


def test_resampled_success_judges_agents_of_resampled_trials(tmp_path: pathlib.Path) -> None:
    """One greedy success per resample, the same again for the same seed.

    A session of a single trial gives every resample that trial, so every value equals that of
    the session's own agent.
    """
    one = [[sample(0.1, 0, -1.0, False), sample(0.1, 1, -50.0, True)]]
    journal_of_trials(tmp_path / 'one', one)
    values = soak.resampled_success(tmp_path / 'one', 'q_learning', 0, 20, 3, jobs=1)
    agent = soak.fresh_agent('q_learning', 0)
    from dock_learning.online import teach
    teach(agent, [{**s, 'trial': 1} for s in one[0]], {1})
    assert values == [soak.greedy_success(agent, 20, 100)] * 3
    several = [[sample(a, a > 0, -1.0, False)] for a in (-0.5, -0.2, 0.2, 0.5)]
    journal_of_trials(tmp_path / 'four', several)
    first = soak.resampled_success(tmp_path / 'four', 'q_learning', 0, 20, 4, jobs=2)
    assert len(first) == 4 and all(0.0 <= v <= 1.0 for v in first)
    assert soak.resampled_success(tmp_path / 'four', 'q_learning', 0, 20, 4, jobs=2) == first
