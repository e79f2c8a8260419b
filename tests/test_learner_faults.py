"""learner_node as a process under faults: signals, stamps from the future, bad configuration.

Observations come from the test's probe (standing in for perception), stamped with its clock,
so each fault can be made exactly: the learner drives as long as they arrive.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import signal
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.qos import TRIAL_QOS
from dock_sim.bringup import executable
from geometry_msgs.msg import Twist
from std_srvs.srv import Trigger

from graph_harness import Graph

FAST = {'control_period_s': 0.5, 'eval_every': 0, 'algorithm': 'q_learning'}
TICK_S = 0.1
"""The learner's command period (cmd_rate_hz 10)."""


class Perception:
    """The probe publishing a square 2 m ahead at 10 Hz, stamped now, until stopped.

    `last_s` is the wall-clock time of the newest publication.
    """

    def __init__(self, graph: Graph) -> None:
        self.graph = graph
        self.pub = graph.publisher('dock/observation', DockObservation, timeout_s=30.0)
        self.timer = graph.node.create_timer(0.1, self.publish)
        self.last_s = 0.0

    def publish(self, ahead_s: float = 0.0) -> None:
        now_ns = time.time_ns()
        ns = now_ns + round(ahead_s * 1e9)
        msg = DockObservation(visible=True, alpha=0.0, distance=2.0)
        msg.header.stamp = Time(sec=ns // 10**9, nanosec=ns % 10**9)
        self.pub.publish(msg)
        self.last_s = now_ns * 1e-9

    def stop(self) -> None:
        self.graph.node.destroy_timer(self.timer)


class Commands(list):
    """cmd_vel as received: (time of reception by DDS, wall clock; speed; turn rate)."""

    def __init__(self, graph: Graph) -> None:
        super().__init__()
        graph.node.create_subscription(Twist, 'cmd_vel', self._on, 100)

    def _on(self, msg: Twist, info: dict) -> None:
        self.append((info['received_timestamp'] * 1e-9, msg.linear.x, msg.angular.z))

    def moving(self) -> bool:
        return bool(self) and self[-1][1] > 0.0

    def first_stop_after(self, t: float) -> float | None:
        return next((at for at, v, w in self if at > t and v == 0.0 and w == 0.0), None)


def drive(graph: Graph, params: dict | None = None, label: str = 'learner'):
    """learner_node started and driving on the probe's observations."""
    learner = graph.start('dock_learning', 'learner_node', params={**FAST, **(params or {})},
                          label=label)
    commands = Commands(graph)
    perception = Perception(graph)
    graph.spin_until(commands.moving, 30.0, 'the learner driving')
    return learner, commands, perception


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_while_driving_sends_a_stop_before_exit(graph: Graph, sig: int) -> None:
    """Ctrl-C or SIGTERM mid-trial: a zero cmd_vel arrives after the signal, exit 0."""
    learner, commands, _ = drive(graph)
    signalled = time.time()
    learner.signal(sig)
    graph.spin_until(lambda: learner.poll() is not None, 10.0, 'the learner exiting')
    graph.spin_for(0.3)
    assert learner.poll() == 0, learner.log()
    assert commands.first_stop_after(signalled) is not None, commands[-5:]
    assert commands[-1][1:] == (0.0, 0.0), 'the last command is the stop'


def test_a_stamp_from_the_future_then_silence_stops_within_the_timeout(graph: Graph) -> None:
    """One observation stamped 8 s ahead, then none: stopped within obs_timeout_s and a tick."""
    learner, commands, perception = drive(graph)
    perception.stop()
    last_good = perception.last_s
    perception.publish(ahead_s=8.0)
    graph.spin_for(2.0)
    last_moving = max(at for at, v, _ in commands if v != 0.0)
    # The newest good observation arrived just after last_good (at most delivery time later).
    assert last_moving - last_good <= 0.5 + TICK_S + 0.4, last_moving - last_good
    assert commands[-1][1:] == (0.0, 0.0) and commands[-1][0] > last_moving
    assert re.search(r'refused an observation stamped (7\.9|8\.0)\d* s in the future',
                     learner.log()), learner.log()
    assert 'no observation for 0.5 s' in learner.log(), 'the silence stop says why'


def test_end_session_stops_saves_everything_and_exits_0(graph: Graph,
                                                        tmp_path: pathlib.Path) -> None:
    """~/end_session mid-trial: stop, the trial interrupted, agent and journal agree, exit 0."""
    checkpoint = tmp_path / 'checkpoint'
    trials = graph.subscribe('dock/trial', TrialEvent, qos=TRIAL_QOS)
    learner, commands, _ = drive(graph, {'checkpoint_dir': str(checkpoint)})
    journal = checkpoint / 'samples.jsonl'
    graph.spin_until(lambda: journal.exists() and len(journal.read_text().splitlines()) >= 2,
                     20.0, 'samples journaled')
    client = graph.node.create_client(Trigger, '/learner/end_session')
    graph.spin_until(client.service_is_ready, 10.0, 'the end_session service')
    future = client.call_async(Trigger.Request())
    graph.spin_until(future.done, 10.0, 'the end_session reply')
    assert future.result().success, future.result().message
    graph.spin_until(lambda: learner.poll() is not None, 10.0, 'the learner exiting')
    assert learner.poll() == 0, learner.log()
    assert commands[-1][1:] == (0.0, 0.0)
    lines = journal.read_text().splitlines()
    with np.load(checkpoint / 'agent.npz') as saved:
        assert json.loads(str(saved['meta']))['steps'] == len(lines)
    log = json.loads((checkpoint / 'trials.json').read_text())
    assert log[-1]['outcome'] == 'interrupted' and log[-1]['steps'] == len(lines)
    graph.spin_until(lambda: any(t.outcome == TrialEvent.OUTCOME_INTERRUPTED for t in trials),
                     5.0, 'the interrupted trial on dock/trial')
    assert [t.reason for t in trials if t.outcome == TrialEvent.OUTCOME_INTERRUPTED] == [
        'session ended']


def run_refused(graph: Graph, params: dict, label: str = 'learner') -> str:
    """Start learner_node with params; it must exit 2 with one FATAL line, which is returned."""
    learner = graph.start('dock_learning', 'learner_node', params=params, label=label)
    assert learner.wait(30.0) == 2, learner.log()
    fatal = [line for line in learner.log().splitlines() if 'FATAL' in line]
    assert len(fatal) == 1 and 'Traceback' not in learner.log(), learner.log()
    return fatal[0]


@pytest.mark.parametrize('name, value, says', [
    ('cmd_rate_hz', '0', 'parameter cmd_rate_hz: got 0.0; allowed: a finite number >= 1 <= 100'),
    ('algorithm', 'bogus', "parameter algorithm: got 'bogus'; allowed: one of 'lspi_plus'"),
    ('control_period_s', '-1.0', 'value: -1.0: control_period_s; allowed: a finite number >= '
                                 '0.01 <= 10')])
def test_a_bad_parameter_is_one_fatal_line_and_exit_2(graph: Graph, name: str, value: str,
                                                      says: str) -> None:
    """The FATAL line names the parameter, the value and what is allowed."""
    # Every kind of refusal is checked in-process by dock_learning's test_learner_node.
    assert says in run_refused(graph, {name: value})


def test_an_integer_for_a_float_parameter_is_accepted(graph: Graph) -> None:
    """control_period_s:=1 and obs_timeout_s:=1 are taken as 1.0."""
    learner = graph.start('dock_learning', 'learner_node',
                          params={'control_period_s': 1, 'obs_timeout_s': 1})
    graph.spin_until(lambda: 'learning with' in learner.log(), 20.0, 'the learner up')
    assert learner.poll() is None, learner.log()


def test_an_unwritable_checkpoint_folder_is_refused_before_any_motion(
        graph: Graph, tmp_path: pathlib.Path) -> None:
    """A read-only checkpoint folder: FATAL naming it, exit 2, never a cmd_vel."""
    folder = tmp_path / 'read_only'
    folder.mkdir()
    folder.chmod(0o555)
    commands = Commands(graph)
    argv = ['--ros-args', '-p', f'checkpoint_dir:={folder}']
    # root writes anywhere: without the capabilities that override permissions it cannot.
    prefix = ['setpriv', '--bounding-set=-dac_override,-dac_read_search,-fowner'] \
        if os.geteuid() == 0 else []
    learner = graph.start_command([*prefix, str(executable('dock_learning', 'learner_node')),
                                   *argv], 'learner')
    assert learner.wait(30.0) == 2, learner.log()
    fatal = [line for line in learner.log().splitlines() if 'FATAL' in line]
    assert len(fatal) == 1 and f'{folder} cannot be written' in fatal[0], learner.log()
    graph.spin_for(0.5)
    assert commands == []
