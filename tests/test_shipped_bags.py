"""The bags in bags/ read the same with the standard MCAP reader and with rosbags."""

from __future__ import annotations

import collections
import math
import pathlib

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rosbags.interfaces import QosDurability

from dock_sim.bags import open_bag, typestore
from graph_harness import ROOT

BAGS = sorted(p for p in (ROOT / 'bags').iterdir() if p.is_dir())


def test_there_are_bags() -> None:
    """bags/ holds the recordings bags/README.md describes."""
    assert [p.name for p in BAGS] == ['docking_trial', 'square_lost']


@pytest.mark.parametrize('bag', BAGS, ids=[p.name for p in BAGS])
def test_a_shipped_bag_reads_with_mcap_and_rosbags(bag: pathlib.Path) -> None:
    """The MCAP reader and its ROS 2 decoder read every message, as rosbags does."""
    store = typestore()
    opened = open_bag(bag, store)
    assert opened.damage is None
    ours = list(opened.messages())
    with open(bag / f'{bag.name}.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {c.compression for c in summary.chunk_indexes} == {'zstd'}
        theirs = [(channel, message, decoded) for _, channel, message, decoded
                  in reader.iter_decoded_messages(log_time_order=True)]
    assert collections.Counter(c.topic for c, _, _ in theirs) == collections.Counter(
        m.topic for m in ours)
    assert sorted(m.log_time for _, m, _ in theirs) == sorted(m.time_ns for m in ours)
    # receive times on the simulated clock repeat, so compare each topic in file order
    def fields(o) -> tuple:  # NaN (square not seen) as None, to compare equal
        return (o.header.stamp.sec, o.header.stamp.nanosec, o.visible,
                *(None if math.isnan(v) else v for v in (o.alpha, o.distance)))

    decoded = [fields(d) for c, _, d in theirs if c.topic == '/dock/observation']
    observations = [fields(store.deserialize_cdr(m.data, m.msgtype)) for m in ours
                    if m.topic == '/dock/observation']
    assert len(decoded) > 40
    assert sorted(decoded, key=repr) == sorted(observations, key=repr)
    for channel in summary.channels.values():
        assert 'offered_qos_profiles' in channel.metadata, channel.topic
    assert [q.durability for q in opened.topics['/dock/trial'].qos] == [
        QosDurability.TRANSIENT_LOCAL]
    assert 'compression_mode: message' not in (bag / 'metadata.yaml').read_text()
