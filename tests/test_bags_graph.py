"""bag_record and bag_replay as real processes: bytes in, the same bytes out."""

from __future__ import annotations

import pathlib

from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image

from dock_interfaces.msg import DockObservation
from dock_sim.bags import BagWriter, read_bag, typestore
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
    graph.spin_until(lambda: 'recording /camera/image_raw' in recorder.log(), 10.0,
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
    clock = graph.subscribe('/clock', Clock)
    replay = graph.start('dock_sim', 'bag_replay',
                         params={'bag': str(bag), 'rate': 1.0, 'clock': True})
    graph.spin_until(lambda: len(received) >= 20, 15.0, '20 replayed observations')
    assert [round(m.alpha, 4) for m in received] == [round(0.01 * i, 4) for i in range(20)]
    assert [m.header.stamp.sec for m in received] == list(range(20))
    assert replay.wait(10.0) == 0, replay.log()
    bag_times = [c.clock.sec + c.clock.nanosec * 1e-9 for c in clock]
    assert bag_times[0] >= 1.0 and bag_times[-1] <= 1.0 + 19 * 0.05 + 1e-9
    assert len(clock) >= 80
    assert 'published 20 messages' in replay.log()


def test_replay_as_fast_as_possible(graph: Graph, tmp_path: pathlib.Path) -> None:
    """With rate 0 every message of a longer bag still arrives, in order."""
    bag = tmp_path / 'fast_bag'
    observation_bag(bag, count=300, period_ns=1_000_000_000)
    received = graph.subscribe('dock/observation', DockObservation, qos=1000)
    replay = graph.start('dock_sim', 'bag_replay', params={'bag': str(bag), 'rate': 0.0})
    graph.spin_until(lambda: len(received) >= 300, 20.0, '300 replayed observations')
    assert [m.header.stamp.sec for m in received] == list(range(300))
    assert replay.wait(10.0) == 0


def test_replay_of_a_missing_bag_fails_clearly(graph: Graph, tmp_path: pathlib.Path) -> None:
    """A bag path that does not exist ends bag_replay with an error that names it."""
    replay = graph.start('dock_sim', 'bag_replay', params={'bag': str(tmp_path / 'nope')})
    assert replay.wait(15.0) != 0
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
    graph.spin_until(lambda: 'recording /camera/image_raw' in recorder.log(), 10.0,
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
