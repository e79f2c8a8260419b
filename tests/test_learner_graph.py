"""learner_node in the simulated graph: safety when perception dies, and resuming after kill -9."""

from __future__ import annotations

import json
import pathlib
import signal

from dock_interfaces.msg import TrialEvent
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist

from graph_harness import Graph

SIM = {'real_time_factor': 2.0, 'seed': 3}
SIM_TIME = {'use_sim_time': True}


def start_learner(graph: Graph, checkpoint: pathlib.Path | None = None, label: str = 'learner'):
    """learner_node on sim time with a fast learner and no evaluation trials."""
    params = {**SIM_TIME, 'algorithm': 'q_learning', 'eval_every': 0}
    if checkpoint is not None:
        params['checkpoint_dir'] = str(checkpoint)
    return graph.start('dock_learning', 'learner_node', params=params, label=label)


def test_learner_stops_the_robot_when_perception_dies(graph: Graph) -> None:
    """Perception killed mid-trial: a stop within the timeout, the trial interrupted; then on."""
    graph.start('dock_sim', 'sim_node', params=SIM)
    perception = graph.start('dock_perception', 'perception_node', params=SIM_TIME)
    start_learner(graph)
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
    graph.start('dock_perception', 'perception_node', params=SIM_TIME, label='perception2')
    graph.spin_until(lambda: any(t.outcome == TrialEvent.OUTCOME_STARTED
                                 for t in trials[restarted:]), 30.0, 'a new trial')
    moving_again = len(commands)
    graph.spin_until(lambda: any(c.linear.x > 0 for c in commands[moving_again:]), 10.0,
                     'the robot driving again')


def test_learner_killed_resumes_with_every_sample(graph: Graph, tmp_path: pathlib.Path) -> None:
    """A kill -9 of learner_node mid-trial, restart on its checkpoint: no sample lost."""
    checkpoint = tmp_path / 'checkpoint'
    graph.start('dock_sim', 'sim_node', params=SIM)
    graph.start('dock_perception', 'perception_node', params=SIM_TIME)
    learner = start_learner(graph, checkpoint)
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
    resumed = start_learner(graph, checkpoint, label='learner2')
    graph.spin_until(lambda: 'resuming after trial' in resumed.log(), 20.0, 'the resume')
    assert f'({len(samples)} samples)' in resumed.log(), resumed.log()
    log = json.loads((checkpoint / 'trials.json').read_text())
    assert [entry['trial'] for entry in log] == list(range(1, running + 1))
    assert log[-1]['outcome'] == 'interrupted'
    # Any event of a later trial (its start, or its end if the start went by unseen): the
    # resumed learner goes on with the next trial number.
    graph.spin_until(lambda: any(t.trial > running for t in trials), 60.0, 'the next trial')
    assert min(t.trial for t in trials if t.trial > running) == running + 1
