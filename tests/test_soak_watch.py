"""The soak's judge of uncommanded motion (scripts/soak.py's Watch), on made-up message streams.

A pose that moved with no command since the previous one counts from the newest command; a
teleport by the simulator (a new start after a trial end) does not count, whether its trial
end reached the probe before the pose or just after it, or the jump was too far to drive.
"""

from __future__ import annotations

import importlib.util
import pathlib
import sys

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
    driving_then_silence(watch, until=10.7)
    longest, at = watch.longest(1)
    assert abs(longest - 0.8) < 1e-6 and abs(at - 10.7) < 1e-6


def test_a_teleport_whose_trial_end_arrives_just_after_it_is_not_motion() -> None:
    watch = soak.Watch(start_s=0.0)
    driving_then_silence(watch, until=10.3)
    # The robot stands still until the simulator puts it at a new start 0.01 m nearer at 19 s
    # (a driveable step), whose trial end reaches the probe 0.4 s later.
    for i in range(104, 190):
        pose(watch, i * 0.1, 2.0 - 0.01 * 103)
    pose(watch, 19.0, 2.0 - 0.01 * 104)
    assert abs(watch.longest(1)[0] - 9.1) < 1e-6, 'judged until its trial end arrives'
    trial_end(watch, 19.4)
    assert abs(watch.longest(1)[0] - 0.4) < 1e-6


def test_a_jump_no_wheel_can_drive_is_not_motion() -> None:
    watch = soak.Watch(start_s=0.0)
    driving_then_silence(watch, until=10.0)
    pose(watch, 15.0, 2.0 - 0.01 * 100)
    pose(watch, 15.1, 0.9)
    assert watch.longest(1)[0] == 0.0
