"""bag_record and bag_replay as real processes: bytes in, the same bytes out.

Also: a SIGKILLed recorder leaves a bag readable up to about the kill; latched topics and
dock/trial events published before the recorder joined are recorded and replayed latched;
bad parameters are refused in one line with exit code 2.
"""

from __future__ import annotations

import pathlib
import signal
import time

from rclpy.qos import DurabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.interfaces import QosDurability
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from std_msgs.msg import Bool

from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.qos import LATCHED_QOS, TRIAL_QOS
from dock_sim.bags import BagWriter, open_bag, read_bag, typestore
from graph_harness import Graph

SIM_PARAMS = {'real_time_factor': 2.0, 'camera_rate_hz': 10.0, 'seed': 1}


def observation_bag(path: pathlib.Path, count: int = 20, period_ns: int = 50_000_000) -> None:
    """A bag of DockObservations whose alpha encodes their index, every period_ns."""
    with BagWriter(path) as writer:
        writer.add_topic('/dock/observation', 'dock_interfaces/msg/DockObservation')
        for i in range(count):
            msg = DockObservation(visible=True, alpha=0.01 * i, distance=1.0)
            msg.header.stamp.sec = i
            writer.write('/dock/observation', 1_000_000_000 + i * period_ns,
                         serialize_message(msg))


def test_record_sim_topics(graph: Graph, tmp_path: pathlib.Path) -> None:
    """Recording sim_node gives a bag with its images, ground truth and clock, readable."""
    graph.start('dock_sim', 'sim_node', params=SIM_PARAMS)
    graph.wait_for_topics(['camera/image_raw', 'sim/ground_truth'])
    bag = tmp_path / 'sim_bag'
    recorder = graph.start('dock_sim', 'bag_record', params={
        'topics': "['camera/image_raw', 'sim/ground_truth', '/clock']", 'output': str(bag)})
    graph.spin_until(lambda: 'recording /camera/image_raw' in recorder.log(), 30.0,
                     'the recorder subscribing')
    graph.spin_for(2.0)
    assert recorder.stop() == 0, recorder.log()
    store = typestore()
    messages = list(read_bag(bag, store=store))
    topics = {m.topic for m in messages}
    assert topics == {'/camera/image_raw', '/sim/ground_truth', '/clock'}
    images = [m for m in messages if m.topic == '/camera/image_raw']
    assert len(images) >= 5
    image = store.deserialize_cdr(images[0].data, images[0].msgtype)
    assert (image.width, image.height, image.encoding) == (640, 480, 'bgr8')
    truth = next(m for m in messages if m.topic == '/sim/ground_truth')
    assert store.deserialize_cdr(truth.data, truth.msgtype).visible
    times = [m.time_ns for m in messages]
    assert times == sorted(times)


def test_replay_publishes_the_recorded_bytes_in_time(graph: Graph,
                                                     tmp_path: pathlib.Path) -> None:
    """Replayed messages arrive complete, in order, unchanged, at the recorded spacing."""
    bag = tmp_path / 'obs_bag'
    observation_bag(bag)
    received = graph.subscribe('dock/observation', DockObservation)
    clock = graph.subscribe('/clock', Clock, 1000)
    replay = graph.start('dock_sim', 'bag_replay',
                         params={'bag': str(bag), 'rate': 1.0, 'clock': True})
    graph.spin_until(lambda: len(received) >= 20, 15.0, '20 replayed observations')
    assert [round(m.alpha, 4) for m in received] == [round(0.01 * i, 4) for i in range(20)]
    assert [m.header.stamp.sec for m in received] == list(range(20))
    assert replay.wait(30.0) == 0, replay.log()
    bag_ns = [c.clock.sec * 1_000_000_000 + c.clock.nanosec for c in clock]
    assert bag_ns[0] >= 1_000_000_000 and bag_ns[-1] <= 1_000_000_000 + 19 * 50_000_000
    # Ticks every clock_period_s (0.01 s) of bag time, 96 in all, not one per message: a
    # loaded probe misses a few of them (its queue is deep; the publisher keeps 10), so the
    # count is bounded loosely and each tick must lie on the 10 ms grid.
    assert all((t - 1_000_000_000) % 10_000_000 == 0 for t in bag_ns) and bag_ns == sorted(bag_ns)
    assert len(clock) >= 60
    assert 'published 20 messages' in replay.log()


def test_replay_as_fast_as_possible(graph: Graph, tmp_path: pathlib.Path) -> None:
    """With rate 0 every message of a longer bag still arrives, in order."""
    bag = tmp_path / 'fast_bag'
    observation_bag(bag, count=300, period_ns=1_000_000_000)
    received = graph.subscribe('dock/observation', DockObservation, qos=1000)
    replay = graph.start('dock_sim', 'bag_replay', params={'bag': str(bag), 'rate': 0.0})
    graph.spin_until(lambda: len(received) >= 300, 20.0, '300 replayed observations')
    assert [m.header.stamp.sec for m in received] == list(range(300))
    assert replay.wait(30.0) == 0


def test_replay_of_a_missing_bag_fails_clearly(graph: Graph, tmp_path: pathlib.Path) -> None:
    """A bag path that does not exist ends bag_replay with an error that names it."""
    replay = graph.start('dock_sim', 'bag_replay', params={'bag': str(tmp_path / 'nope')})
    assert replay.wait(30.0) != 0
    assert 'no bag at' in replay.log()


def test_images_survive_record_and_replay_byte_identical(graph: Graph,
                                                        tmp_path: pathlib.Path) -> None:
    """An image recorded from sim_node and replayed is the same bytes as in the bag."""
    graph.start('dock_sim', 'sim_node', params=SIM_PARAMS)
    graph.wait_for_topics(['camera/image_raw'])
    bag = tmp_path / 'img_bag'
    recorder = graph.start('dock_sim', 'bag_record', params={
        'topics': "['camera/image_raw']", 'output': str(bag), 'storage': 'sqlite3',
        'compression': 'zstd'})
    graph.spin_until(lambda: 'recording /camera/image_raw' in recorder.log(), 30.0,
                     'the recorder subscribing')
    graph.spin_for(1.0)
    assert recorder.stop() == 0
    recorded = [m.data for m in read_bag(bag)]
    assert recorded
    graph.processes[0].stop()
    replayed = graph.subscribe('camera/image_raw', Image, qos=100, raw=True)
    graph.start('dock_sim', 'bag_replay', params={'bag': str(bag), 'rate': 0.0})
    graph.spin_until(lambda: len(replayed) >= len(recorded), 20.0, 'replayed images')
    assert replayed == recorded


def test_a_killed_recorder_keeps_all_but_the_last_second(graph: Graph,
                                                         tmp_path: pathlib.Path) -> None:
    """SIGKILL after a few seconds: the bag holds the images up to about a second before."""
    graph.start('dock_sim', 'sim_node', params=SIM_PARAMS)
    graph.wait_for_topics(['camera/image_raw'])
    bag = tmp_path / 'killed'
    recorder = graph.start('dock_sim', 'bag_record', params={
        'topics': "['camera/image_raw', 'sim/ground_truth']", 'output': str(bag),
        'compression': 'zstd'})
    graph.spin_until(lambda: 'recording /camera/image_raw' in recorder.log(), 30.0,
                     'the recorder subscribing')
    graph.spin_for(6.0)
    killed_ns = time.time_ns()
    recorder.signal(signal.SIGKILL)
    assert recorder.wait(5.0) == -signal.SIGKILL
    opened = open_bag(bag)
    assert opened.damage and 'without its summary and footer' in opened.damage, opened.damage
    images = [m.time_ns for m in opened.messages(['/camera/image_raw'])]
    assert len(images) >= 4
    # lost: at most the last flush period (1 s), give or take one image interval and the
    # timer's lateness on a busy machine
    gap = max(b - a for a, b in zip(images, images[1:]))
    assert killed_ns - images[-1] < 1.5e9 + gap, ((killed_ns - images[-1]) * 1e-9, gap * 1e-9)
    assert opened.topics['/camera/image_raw'].qos  # metadata.yaml was written before the kill
    replay = graph.start('dock_sim', 'bag_replay', params={
        'bag': str(bag), 'rate': 0.0, 'wait_for_subscribers_s': 0.0})
    assert replay.wait(40.0) == 0, replay.log()
    assert 'without its summary and footer' in replay.log()
    assert f'published {len(images) + sum(1 for _ in opened.messages(["/sim/ground_truth"]))} ' \
        'messages' in replay.log()


def test_latched_topics_and_trials_from_before_the_recording_are_kept(
        graph: Graph, tmp_path: pathlib.Path) -> None:
    """What was latched before the recorder came is in the bag, and is replayed latched.

    A latched value and a trial's STARTED, published before the recorder started, are recorded
    with their QoS; bag_replay publishes the value transient-local again.
    """
    trial = graph.node.create_publisher(TrialEvent, 'dock/trial', TRIAL_QOS)
    docked = graph.node.create_publisher(Bool, 'docked', LATCHED_QOS)
    trial.publish(TrialEvent(trial=1, outcome=TrialEvent.OUTCOME_STARTED, learning=True))
    docked.publish(Bool(data=True))
    graph.spin_for(0.5)
    bag = tmp_path / 'latched'
    recorder = graph.start('dock_sim', 'bag_record', params={
        'topics': "['dock/trial', 'docked']", 'output': str(bag)})
    graph.spin_until(lambda: trial.get_subscription_count() and docked.get_subscription_count(),
                     15.0, 'the recorder subscribing')
    graph.spin_for(3.0)
    trial.publish(TrialEvent(trial=1, outcome=TrialEvent.OUTCOME_DOCKED, learning=True))
    graph.spin_for(1.0)
    assert recorder.stop() == 0, recorder.log()
    assert 'recording /docked (std_msgs/msg/Bool, reliable, transient_local)' in recorder.log()
    opened = open_bag(bag)
    assert opened.damage is None
    store = typestore()
    events = [store.deserialize_cdr(m.data, m.msgtype).outcome
              for m in opened.messages(['/dock/trial'])]
    assert events == [TrialEvent.OUTCOME_STARTED, TrialEvent.OUTCOME_DOCKED]
    assert len(list(opened.messages(['/docked']))) == 1
    for topic in ('/docked', '/dock/trial'):
        assert [q.durability for q in opened.topics[topic].qos] == [
            QosDurability.TRANSIENT_LOCAL]

    graph.node.destroy_publisher(trial)
    graph.node.destroy_publisher(docked)
    replayed_events = graph.subscribe('dock/trial', TrialEvent, TRIAL_QOS)
    replay = graph.start('dock_sim', 'bag_replay', params={
        'bag': str(bag), 'wait_for_subscribers_s': 8.0})
    graph.spin_until(lambda: 'publishing anyway' in replay.log(), 30.0, 'the wait to end')
    # At the start the probe's dock/trial subscription may not be discovered yet; by the end of
    # the wait only /docked has none (a loaded run had not discovered it within 2 s).
    assert 'waiting up to 8 s for a subscriber on each of' in replay.log()
    assert "no subscriber on ['/docked'] after 8 s: publishing anyway" in replay.log()
    graph.spin_for(0.5)  # the latched value is published now, before anyone listens
    (info,) = graph.node.get_publishers_info_by_topic('/docked')
    assert info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    late = graph.subscribe('docked', Bool, LATCHED_QOS)
    graph.spin_until(lambda: late, 5.0, 'the latched value')
    assert late[0].data is True
    assert replay.wait(30.0) == 0, replay.log()
    graph.spin_for(0.5)
    assert [e.outcome for e in replayed_events] == [TrialEvent.OUTCOME_STARTED,
                                                   TrialEvent.OUTCOME_DOCKED]


def test_bad_parameters_are_refused_in_one_line(graph: Graph, tmp_path: pathlib.Path) -> None:
    """Each bad parameter ends the node with exit code 2 and a line naming it."""
    observation_bag(tmp_path / 'bag', count=2)
    cases = [
        ('bag_replay', {'bag': str(tmp_path / 'bag'), 'rate': -1.0}, 'parameter rate'),
        ('bag_replay', {}, 'parameter bag is required'),
        ('bag_replay', {'bag': str(tmp_path / 'bag'), 'topics': "['/nothing']"},
         'has none of the topics'),
        ('bag_record', {}, 'parameter output is required'),
        ('bag_record', {'output': str(tmp_path / 'bag')}, 'exists'),
        ('bag_record', {'output': str(tmp_path / 'new'), 'storage': 'hdf5'},
         'parameter storage'),
        ('bag_record', {'output': str(tmp_path / 'new'), 'flush_period_s': 0.0},
         'parameter flush_period_s'),
    ]
    processes = [(graph.start('dock_sim', name, params=params), why)
                 for name, params, why in cases]
    for process, why in processes:
        assert process.wait(60.0) == 2, process.log()
        log = process.log()
        assert 'cannot start: ' in log and why in log, log
        assert 'Traceback' not in log, log
