"""The bags in bags/ read the same with the standard MCAP reader and with rosbags."""

from __future__ import annotations

import collections
import math
import pathlib
import shutil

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


def test_a_recorded_bag_cut_anywhere_is_read_up_to_the_cut(tmp_path: pathlib.Path) -> None:
    """A recording cut at several offsets gives the messages before the cut, in order.

    docking_trial is bag_record's output; each cut copy says what was lost.
    """
    whole = [(m.topic, m.time_ns, m.data) for m in open_bag(BAGS[0]).messages()]
    data = (BAGS[0] / f'{BAGS[0].name}.mcap').read_bytes()
    counts = []
    for fraction in (0.2, 0.5, 0.8, 0.999):
        cut = tmp_path / f'cut{fraction}'
        shutil.copytree(BAGS[0], cut)
        (cut / f'{BAGS[0].name}.mcap').write_bytes(data[:int(len(data) * fraction)])
        opened = open_bag(cut)
        assert opened.damage.startswith('rosbags cannot read it'), opened.damage
        assert 'lost' in opened.damage or 'without its summary' in opened.damage, opened.damage
        got = [(m.topic, m.time_ns, m.data) for m in opened.messages()]
        assert got == whole[:len(got)]
        counts.append(len(got))
    assert counts == sorted(counts) and counts[0] < 0.5 * len(whole)
    assert counts[-1] == len(whole)  # only the summary was cut off
