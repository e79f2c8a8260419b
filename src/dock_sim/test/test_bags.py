"""dock_sim.bags: bags every MCAP tool reads, recorded QoS kept, and damaged bags read."""

from __future__ import annotations

import pathlib
import shutil

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from dock_interfaces.msg import DockObservation
from dock_sim.bags import BagError, BagWriter, open_bag, read_bag

LATCHED = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
              QosTime(0, 0), QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)
OBS = '/dock/observation'


def observation(i: int) -> bytes:
    """A DockObservation whose alpha and stamp encode i."""
    msg = DockObservation(visible=True, alpha=0.001 * i, distance=1.0)
    msg.header.stamp.sec = i
    return serialize_message(msg)


def write_bag(path: pathlib.Path, count: int, compression: str = 'zstd',
              flush_every: int = 0) -> BagWriter:
    """An open writer that has written count observations, one per 0.1 s from 1 s.

    flush_every > 0: flushed after every so many (an MCAP chunk each, as bag_record makes).
    """
    writer = BagWriter(path, compression=compression)
    writer.add_topic(OBS, 'dock_interfaces/msg/DockObservation', [LATCHED])
    writer.add_topic('/cmd_vel', 'geometry_msgs/msg/Twist')
    for i in range(count):
        writer.write(OBS, 1_000_000_000 + i * 100_000_000, observation(i))
        if flush_every and (i + 1) % flush_every == 0:
            writer.flush()
    return writer


def stamps(bag) -> list[int]:
    """The header stamps (= indexes) of a bag's observations, in order."""
    return [deserialize_message(m.data, DockObservation).header.stamp.sec
            for m in bag.messages([OBS])]


def test_zstd_is_mcap_chunk_compression_that_the_standard_reader_decodes(
        tmp_path: pathlib.Path) -> None:
    """The mcap reader and its ROS 2 decoder read a zstd bag: chunks compressed, not payloads."""
    write_bag(tmp_path / 'bag', 300).close()
    with open(tmp_path / 'bag' / 'bag.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        chunks = reader.get_summary().chunk_indexes
        assert chunks and {c.compression for c in chunks} == {'zstd'}
        assert sum(c.compressed_size for c in chunks) < sum(c.uncompressed_size for c in chunks)
        decoded = [(channel.topic, msg) for _, channel, _, msg in reader.iter_decoded_messages()]
    assert [round(msg.alpha, 6) for _, msg in decoded] == [round(0.001 * i, 6)
                                                          for i in range(300)]
    assert {topic for topic, _ in decoded} == {OBS}


def test_offered_qos_is_kept(tmp_path: pathlib.Path) -> None:
    """The QoS a topic was recorded with comes back, from metadata and from the MCAP itself."""
    write_bag(tmp_path / 'bag', 3).close()
    assert open_bag(tmp_path / 'bag').topics[OBS].qos == (LATCHED,)
    assert open_bag(tmp_path / 'bag').topics['/cmd_vel'].qos == ()
    assert open_bag(tmp_path / 'bag' / 'bag.mcap').topics[OBS].qos == (LATCHED,)


def test_a_killed_writer_leaves_every_flushed_message(tmp_path: pathlib.Path) -> None:
    """The files of a writer that never closed (as after SIGKILL) hold all it flushed."""
    writer = write_bag(tmp_path / 'bag', 50)
    writer.flush()
    for i in range(50, 60):  # written after the last flush: may be lost
        writer.write(OBS, 1_000_000_000 + i * 100_000_000, observation(i))
    shutil.copytree(tmp_path / 'bag', tmp_path / 'killed')
    writer.close()
    bag = open_bag(tmp_path / 'killed')
    assert stamps(bag) == list(range(50))
    assert 'without its summary and footer' in bag.damage
    assert 'read 50 messages, the last at 5.900 s' in bag.damage
    assert 'metadata.yaml counted 50' not in bag.damage  # it was refreshed by the flush


@pytest.mark.parametrize('compression', ['zstd', 'none'])
def test_a_cut_bag_is_read_up_to_the_cut(tmp_path: pathlib.Path, compression: str) -> None:
    """An MCAP cut anywhere gives the messages before the cut, in order, and says so."""
    write_bag(tmp_path / 'bag', 400, compression, flush_every=100).close()
    data = (tmp_path / 'bag' / 'bag.mcap').read_bytes()
    found = []
    for fraction in (0.1, 0.3, 0.5, 0.7, 0.9, 0.999):
        cut = tmp_path / f'cut{fraction}'
        shutil.copytree(tmp_path / 'bag', cut)
        (cut / 'bag.mcap').write_bytes(data[:int(len(data) * fraction)])
        bag = open_bag(cut)
        got = stamps(bag)
        assert got == list(range(len(got)))
        assert bag.damage and 'rosbags cannot read it' in bag.damage, bag.damage
        if len(got) < 400:
            assert f'at least {400 - len(got)} are lost' in bag.damage
        found.append(len(got))
    assert found == sorted(found) and found[-1] == 400 and found[0] < 100


def test_a_cut_chunk_is_decoded_as_far_as_it_goes(tmp_path: pathlib.Path) -> None:
    """Cutting an uncompressed chunk in its middle keeps the messages before the cut."""
    write_bag(tmp_path / 'bag', 100, 'none').close()  # one chunk
    data = (tmp_path / 'bag' / 'bag.mcap').read_bytes()
    (tmp_path / 'bag' / 'bag.mcap').write_bytes(data[:len(data) // 2])
    got = stamps(open_bag(tmp_path / 'bag'))
    assert 20 < len(got) < 80 and got == list(range(len(got)))


def test_a_bag_without_metadata_is_read_from_its_mcap(tmp_path: pathlib.Path) -> None:
    """No metadata.yaml: the .mcap file is read directly, and the bag says so."""
    write_bag(tmp_path / 'bag', 20).close()
    (tmp_path / 'bag' / 'metadata.yaml').unlink()
    bag = open_bag(tmp_path / 'bag')
    assert stamps(bag) == list(range(20))
    assert bag.damage == 'no metadata.yaml: read the .mcap file directly'


def test_refusals_name_the_problem(tmp_path: pathlib.Path) -> None:
    """A missing path, a folder that is no bag and garbage are refused, saying which."""
    with pytest.raises(BagError, match='no bag at'):
        open_bag(tmp_path / 'nope')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagError, match='no metadata.yaml and 0 .mcap files'):
        open_bag(tmp_path / 'empty')
    (tmp_path / 'junk.mcap').write_bytes(b'not an mcap at all')
    with pytest.raises(BagError, match='not an MCAP file'):
        open_bag(tmp_path / 'junk.mcap')
    write_bag(tmp_path / 'bag', 2).close()
    with pytest.raises(BagError, match='has none of the topics'):
        list(read_bag(tmp_path / 'bag', ['/nothing']))
    with pytest.raises(BagError, match='exists'):
        BagWriter(tmp_path / 'bag')
