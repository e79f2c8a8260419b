"""learner_node in sim.launch.xml's graph: stops, resumes, transitions, pause and resume.

Safety when perception dies, resuming after kill -9, its transitions against its journal, and
a person pausing and resuming the session.
"""

from __future__ import annotations

import json
import pathlib
import signal
import time

from dock_interfaces.msg import Transition, TrialEvent
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist
from rclpy.qos import QoSProfile
from std_srvs.srv import Trigger

from graph_harness import Graph, Process


def sim_graph(graph: Graph, checkpoint: pathlib.Path | None = None, only: list[str] | None = None,
              **learner: object) -> dict[str, Process]:
    """sim.launch.xml at twice real time, with a fast learner and (by default) no evaluations.

    `learner` are learner_node parameters on top of config/sim.yaml's; `only` starts some of
    the launch file's nodes (sim, perception, learner), as the launch file starts them.
    """
    params = graph.params_file('sim.yaml', learner={'eval_every': 0, **learner})
    return graph.launch('sim.launch.xml', only=only, real_time_factor=2.0, seed=3,
                        algorithm='q_learning', params_file=params,
                        checkpoint_dir=str(checkpoint) if checkpoint else '')


def test_learner_stops_the_robot_when_perception_dies(graph: Graph) -> None:
    """Perception killed mid-trial: a stop within the timeout, the trial interrupted; then on."""
    # The stop is bounded by the learner's default 0.5 s observation timeout (sim.yaml has 2 s).
    perception = sim_graph(graph, obs_timeout_s=0.5)['perception']
    trials = graph.subscribe('dock/trial', TrialEvent, qos=TRIAL_QOS)
    commands = graph.subscribe('cmd_vel', Twist, qos=100)
    graph.spin_until(lambda: trials and trials[-1].outcome == TrialEvent.OUTCOME_STARTED
                     and commands and commands[-1].linear.x > 0, 30.0, 'a trial under way')
    perception.signal(signal.SIGKILL)
    perception.wait(5.0)
    killed_at = len(commands)
    graph.spin_until(lambda: any(t.outcome == TrialEvent.OUTCOME_INTERRUPTED for t in trials),
                     5.0, 'the trial interrupted')
    graph.spin_for(0.5)
    after = commands[killed_at:]
    # Commands go out at 10 Hz of sim time; the timeout is 0.5 s: at most ~6 before the stop.
    moving = next(i for i, c in enumerate(after) if c.linear.x == 0.0 and c.angular.z == 0.0)
    assert moving <= 7, [c.linear.x for c in after[:10]]
    graph.spin_for(1.0)
    assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for c in commands[-5:])
    restarted = len(trials)
    sim_graph(graph, only=['perception'], obs_timeout_s=0.5)
    graph.spin_until(lambda: any(t.outcome == TrialEvent.OUTCOME_STARTED
                                 for t in trials[restarted:]), 60.0, 'a new trial')
    moving_again = len(commands)
    graph.spin_until(lambda: any(c.linear.x > 0 for c in commands[moving_again:]), 10.0,
                     'the robot driving again')


def test_learner_killed_resumes_with_every_sample(graph: Graph, tmp_path: pathlib.Path) -> None:
    """A kill -9 of learner_node mid-trial, restart on its checkpoint: no sample lost."""
    checkpoint = tmp_path / 'checkpoint'
    learner = sim_graph(graph, checkpoint)['learner']
    trials = graph.subscribe('dock/trial', TrialEvent, qos=TRIAL_QOS)
    journal = checkpoint / 'samples.jsonl'

    def ended() -> int:
        return sum(t.outcome != TrialEvent.OUTCOME_STARTED for t in trials)

    def journaled_trials() -> set[int]:
        if not journal.exists():
            return set()
        return {json.loads(line)['trial'] for line in journal.read_text().splitlines()}

    def mid_trial() -> bool:
        return ended() >= 2 and trials[-1].outcome == TrialEvent.OUTCOME_STARTED and (
            trials[-1].trial in journaled_trials())

    graph.spin_until(mid_trial, 120.0, 'two trials done and samples of a third')
    learner.signal(signal.SIGKILL)
    learner.wait(5.0)
    samples = journal.read_text().splitlines()
    running = trials[-1].trial
    resumed = sim_graph(graph, checkpoint, only=['learner'])['learner']
    graph.spin_until(lambda: 'resuming after trial' in resumed.log(), 20.0, 'the resume')
    assert f'({len(samples)} samples)' in resumed.log(), resumed.log()
    log = json.loads((checkpoint / 'trials.json').read_text())
    assert [entry['trial'] for entry in log] == list(range(1, running + 1))
    assert log[-1]['outcome'] == 'interrupted'
    # Any event of a later trial (its start, or its end if the start went by unseen): the
    # resumed learner goes on with the next trial number.
    graph.spin_until(lambda: any(t.trial > running for t in trials), 60.0, 'the next trial')
    assert min(t.trial for t in trials if t.trial > running) == running + 1


def journal_samples(checkpoint: pathlib.Path) -> list[dict]:
    """The learner's journal, line by line."""
    return [json.loads(line) for line in (checkpoint / 'samples.jsonl').read_text().splitlines()]


def test_published_transitions_are_the_journal(graph: Graph, tmp_path: pathlib.Path) -> None:
    """dock/transition carries every learning sample as journaled, in order, and evaluations."""
    checkpoint = tmp_path / 'checkpoint'
    learner = sim_graph(graph, checkpoint, only=['learner'], eval_every=1,
                        eval_trials=1)['learner']
    transitions: list[Transition] = []
    sub = graph.node.create_subscription(Transition, 'dock/transition', transitions.append,
                                         QoSProfile(depth=1000))
    trials = graph.subscribe('dock/trial', TrialEvent, qos=TRIAL_QOS)
    # Matched before the world starts: no transition can go out before the probe hears it.
    graph.spin_until(lambda: sub.get_publisher_count() > 0, 20.0,
                     'the transition topic matched')
    sim_graph(graph, only=['sim', 'perception'])

    def ended(learning: bool) -> int:
        return sum(t.outcome != TrialEvent.OUTCOME_STARTED and t.learning == learning
                   for t in trials)

    graph.spin_until(lambda: ended(True) >= 2 and ended(False) >= 1, 150.0,
                     'two learning trials and an evaluation')
    learner.signal(signal.SIGINT)
    assert learner.wait(10.0) == 0, learner.log()
    # Under load the probe may still be working through what the learner sent before it
    # exited: as many learning transitions as journal lines, or the comparison below says
    # which are missing.
    graph.probe.spin_until(lambda: sum(t.learning for t in transitions) >= len(
        journal_samples(checkpoint)), 10.0)
    learned = [t for t in transitions if t.learning]
    assert [(t.trial, t.alpha, t.distance, t.action, t.reward, [t.next_alpha, t.next_distance],
             t.terminated, t.truncated) for t in learned] == [
        (s['trial'], *s['obs'], s['action'], s['reward'], s['next_obs'], s['terminated'],
         s['truncated']) for s in journal_samples(checkpoint)]
    evaluation = {t.trial for t in trials if not t.learning}
    assert {t.trial for t in transitions if not t.learning} <= evaluation
    assert all(t.trial not in evaluation for t in learned)
    for trial in {t.trial for t in transitions}:
        assert [t.step for t in transitions if t.trial == trial] == list(
            range(1, 1 + sum(t.trial == trial for t in transitions)))


def call(graph: Graph, service: str) -> Trigger.Response:
    """Call a std_srvs/Trigger service of the graph and return its reply."""
    client = graph.node.create_client(Trigger, service)
    graph.spin_until(client.service_is_ready, 15.0, f'the service {service}')
    future = client.call_async(Trigger.Request())
    graph.spin_until(future.done, 10.0, f'the reply of {service}')
    return future.result()


def test_pause_stops_the_wheels_and_resume_goes_on_with_the_next_trial(
        graph: Graph, tmp_path: pathlib.Path) -> None:
    """~/pause mid-trial: a stop within a control period, no trial, nothing journaled; then on."""
    checkpoint = tmp_path / 'checkpoint'
    sim_graph(graph, checkpoint)
    trials = graph.subscribe('dock/trial', TrialEvent, qos=TRIAL_QOS)
    commands: list[tuple[float, Twist]] = []  # (wall-clock time DDS received it, command)
    graph.node.create_subscription(
        Twist, 'cmd_vel', lambda m, info: commands.append((info['received_timestamp'] * 1e-9, m)),
        100)
    journal = checkpoint / 'samples.jsonl'
    graph.spin_until(lambda: trials and trials[-1].outcome == TrialEvent.OUTCOME_STARTED
                     and commands and commands[-1][1].linear.x > 0 and journal.exists()
                     and trials[-1].trial in {s['trial'] for s in journal_samples(checkpoint)},
                     60.0, 'a trial under way with samples')
    paused_trial = trials[-1].trial
    asked = time.time()
    reply = call(graph, '/learner/pause')
    assert reply.success, reply.message
    graph.spin_until(lambda: any(at > asked and m.linear.x == 0.0 for at, m in commands), 2.0,
                     'a stop')
    stop = next(at for at, m in commands if at > asked and m.linear.x == 0.0)
    # One control period: 1 s of sim time, 0.5 s of wall time at real_time_factor 2.
    assert stop - asked <= 0.5, stop - asked
    journaled = journal.read_text()
    events = len(trials)
    graph.spin_for(3.0)
    assert all(m.linear.x == 0.0 and m.angular.z == 0.0 for at, m in commands if at > stop)
    assert journal.read_text() == journaled, 'nothing journaled while paused'
    assert [(t.trial, t.outcome, t.reason) for t in trials[events - 1:]] == [
        (paused_trial, TrialEvent.OUTCOME_INTERRUPTED, 'paused')], 'no trial while paused'
    assert call(graph, '/learner/resume').success
    graph.spin_until(lambda: any(t.trial > paused_trial for t in trials), 30.0, 'the next trial')
    assert min(t.trial for t in trials if t.trial > paused_trial) == paused_trial + 1
    resumed = time.time()
    graph.spin_until(lambda: any(at > resumed and m.linear.x > 0 for at, m in commands), 15.0,
                     'the robot driving again')
