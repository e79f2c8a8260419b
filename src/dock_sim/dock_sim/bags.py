"""rosbag2 files of the docking graph, with the rosbags library (no ROS needed to read them).

Messages stay the CDR bytes that rmw sends, so recording and replaying change nothing.
dock_interfaces types are registered in the typestore from their installed .msg definitions,
so the bags carry those definitions and any rosbags or `ros2 bag` user can read them.

MCAP bags are compressed per chunk (MCAP's own zstd chunk compression, what
`ros2 bag record -s mcap --storage-preset-profile zstd_fast` writes), so the standard MCAP
readers (Foxglove, the `mcap` CLI, `mcap_ros2`) decode them; each topic keeps the QoS its
publishers offered (`offered_qos_profiles`), so a replay restores reliability and durability.

A recording survives a crash: `BagWriter.flush()` writes the pending MCAP chunk (or commits the
sqlite3 transaction) and refreshes metadata.yaml, so a killed recorder loses only what came
after its last flush. `open_bag` reads such a bag up to the damage: an MCAP without its
summary or footer, or cut inside a chunk, is read record by record in file order, and a bag
folder without metadata.yaml is read from its .mcap file; `Bag.damage` says what was lost.
"""

from __future__ import annotations

import dataclasses
import io
import pathlib
import sys
from typing import Callable, Iterable, Iterator, Sequence

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Qos
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from rosbags.typesys.store import Typestore
from ruamel.yaml import YAML

# The zstd module rosbags itself uses (the standard library's from Python 3.14 on).
if sys.version_info >= (3, 14):
    from compression.zstd import ZstdDecompressor, ZstdError
else:
    from backports.zstd import ZstdDecompressor, ZstdError

__all__ = ['Bag', 'BagError', 'BagMessage', 'BagWriter', 'COMPRESSIONS', 'open_bag', 'read_bag',
           'STORAGES', 'TopicInfo', 'typestore']

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
# zstd: MCAP chunk compression for mcap; sqlite3 has no chunks, so there each message is
# compressed (rosbag2's message mode, which only rosbag2 readers undo).
COMPRESSIONS = ('none', 'zstd')
INTERFACE_PACKAGES = ('dock_interfaces',)
MCAP_MAGIC = b'\x89MCAP0\r\n'


class BagError(RuntimeError):
    """A bag could not be written or read; the message says what to do."""


@dataclasses.dataclass(frozen=True)
class BagMessage:
    """One recorded message: its topic, type, receive time and CDR bytes."""

    topic: str
    msgtype: str
    time_ns: int
    data: bytes


@dataclasses.dataclass(frozen=True)
class TopicInfo:
    """A recorded topic: its type and the QoS profiles its publishers offered."""

    msgtype: str
    qos: tuple[Qos, ...]


def _share_dir(package: str) -> pathlib.Path:
    try:
        return pathlib.Path(get_package_share_directory(package))
    except PackageNotFoundError as error:
        raise BagError(f'package {package} is not installed: source scripts/env.sh after '
                       '`make setup`') from error


def typestore(packages: Iterable[str] = INTERFACE_PACKAGES) -> Typestore:
    """The ROS 2 Jazzy typestore with the project's own message types registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for package in packages:
        for path in sorted((_share_dir(package) / 'msg').glob('*.msg')):
            types.update(get_types_from_msg(path.read_text(), f'{package}/msg/{path.stem}'))
    store.register(types)
    return store


class BagWriter:
    """Write raw CDR messages to a new rosbag2 (MCAP by default, optionally zstd-compressed).

    Call `flush()` now and then (bag_record does every `flush_period_s`): what was written
    before it survives a crash of the writing process.
    """

    def __init__(self, path: str | pathlib.Path, storage: str = 'mcap',
                 store: Typestore | None = None, compression: str = 'none') -> None:
        if storage not in STORAGES:
            raise BagError(f'unknown storage {storage!r}: use one of {sorted(STORAGES)}')
        if compression not in COMPRESSIONS:
            raise BagError(f'unknown compression {compression!r}: use one of {COMPRESSIONS}')
        self.path = pathlib.Path(path)
        if self.path.exists():
            raise BagError(f'{self.path} exists: choose another output or remove it')
        self.storage = storage
        self.compression = compression
        self.store = store or typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        if compression == 'zstd':
            self._writer.set_compression(
                CompressionMode.STORAGE if storage == 'mcap' else CompressionMode.MESSAGE,
                CompressionFormat.ZSTD)
        try:
            self._writer.open()
        except OSError as error:
            raise BagError(f'cannot create {self.path}: {error.strerror}') from None
        self._connections = {}
        self.counts: dict[str, int] = {}
        self._write_metadata()

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = ()) -> None:
        """Declare a topic before writing to it, with the QoS profiles its publishers offer."""
        if topic in self._connections:
            return
        if msgtype not in self.store.fielddefs:
            raise BagError(f'type {msgtype} of {topic} is unknown to the typestore')
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=self.store, offered_qos_profiles=list(qos))
        self.counts[topic] = 0
        self._write_metadata()

    def write(self, topic: str, time_ns: int, data: bytes) -> None:
        """Append one message of a declared topic."""
        self._writer.write(self._connections[topic], time_ns, data)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Put everything written so far on disk and refresh metadata.yaml."""
        storage = self._writer.storage
        if self.storage == 'mcap':
            # rosbags' MCAP writer keeps a chunk in memory until it holds 1 MiB: close it now
            # (with its message indexes) so the file holds every message written so far.
            if storage.chunk.msgs:
                storage.close_chunk()
            storage.bio.flush()
        else:
            storage.conn.commit()
        self._write_metadata()

    def _write_metadata(self) -> None:
        """metadata.yaml as rosbag2 writes it, for what the bag holds now.

        rosbags writes it only when the bag is closed; `ros2 bag` and rosbags' Reader need it
        to open a bag at all, so a recording writes it from the start.
        """
        w = self._writer
        start = w.min_timestamp if any(self.counts.values()) else 0
        duration = max(0, w.max_timestamp - w.min_timestamp) if start else 0
        count = sum(self.counts.values())
        name = w.storage.path.name
        info = {
            'version': 9,
            'storage_identifier': self.storage,
            'relative_file_paths': [name],
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count,
            'topics_with_message_count': [{
                'topic_metadata': {
                    'name': c.topic, 'type': c.msgtype,
                    'serialization_format': c.ext.serialization_format,
                    'offered_qos_profiles': dump_qos_v9(c.ext.offered_qos_profiles),
                    'type_description_hash': c.digest},
                'message_count': self.counts[c.topic]} for c in self._connections.values()],
            'compression_format': 'zstd' if self.compression == 'zstd'
            and self.storage == 'sqlite3' else '',
            'compression_mode': 'message' if self.compression == 'zstd'
            and self.storage == 'sqlite3' else '',
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': count}],
            'custom_data': None,
            'ros_distro': 'rosbags',
        }
        yaml = YAML(typ='safe')
        yaml.default_flow_style = False
        text = io.StringIO()
        yaml.dump({'rosbag2_bagfile_information': info}, text)
        tmp = self.path / 'metadata.yaml.tmp'
        tmp.write_text(text.getvalue(), 'utf8')
        tmp.replace(self.path / 'metadata.yaml')

    def close(self) -> None:
        """Finish the bag (its index and metadata); the bag is readable after this."""
        self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclasses.dataclass
class Bag:
    """A bag opened for reading: its topics, its messages, and what was lost, if anything."""

    path: pathlib.Path
    topics: dict[str, TopicInfo]
    damage: str | None
    """None for an intact bag; else how it was read and what was lost, in words."""
    _messages: Callable[[list | None], Iterator[BagMessage]]

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """The bag's messages in time order, optionally only those of some topics."""
        wanted = sorted(set(topics)) if topics else None
        if wanted and not set(wanted) & set(self.topics):
            raise BagError(f'{self.path} has none of the topics {wanted}; it has '
                           f'{sorted(self.topics)}')
        return self._messages(wanted)


def open_bag(path: str | pathlib.Path, store: Typestore | None = None) -> Bag:
    """Open a bag folder (or a bare .mcap file), reading a damaged one up to the damage."""
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f'no bag at {path}')
    store = store or typestore()
    if path.is_file():
        if path.suffix != '.mcap':
            raise BagError(f'{path} is not a bag: give a bag folder or an .mcap file')
        return _salvage(path, store, None)
    if not (path / 'metadata.yaml').exists():
        files = sorted(path.glob('*.mcap'))
        if len(files) != 1:
            raise BagError(f'{path} has no metadata.yaml and {len(files)} .mcap files: it is '
                           'not a bag folder (a sqlite3 bag needs its metadata.yaml)')
        return _salvage(files[0], store, 'no metadata.yaml: read the .mcap file directly')
    try:
        with AnyReader([path], default_typestore=store) as reader:
            topics = {c.topic: TopicInfo(c.msgtype, tuple(c.ext.offered_qos_profiles))
                      for c in reader.connections}
    except Exception as error:  # rosbags raises many kinds for a damaged file
        files = sorted(path.glob('*.mcap'))
        if len(files) != 1:
            raise BagError(f'cannot read {path}: {error}') from None
        return _salvage(files[0], store, f'rosbags cannot read it ({error}): read record by '
                        'record', *_metadata(path))

    def messages(wanted: list | None) -> Iterator[BagMessage]:
        with AnyReader([path], default_typestore=store) as reader:
            connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
            for connection, time_ns, data in reader.messages(connections=connections):
                yield BagMessage(connection.topic, connection.msgtype, time_ns, bytes(data))

    return Bag(path, topics, None, messages)


def read_bag(path: str | pathlib.Path, topics: Iterable[str] | None = None,
             store: Typestore | None = None) -> Iterator[BagMessage]:
    """Yield a bag's messages in time order, optionally only those of some topics."""
    return open_bag(path, store).messages(topics)


def _metadata(path: pathlib.Path) -> tuple[int | None, dict[str, TopicInfo]]:
    """What a bag's metadata.yaml says it holds: (message count, topics); nothing if unread."""
    try:
        info = YAML(typ='safe').load((path / 'metadata.yaml').read_text())
        info = info['rosbag2_bagfile_information']
        topics = {}
        for entry in info['topics_with_message_count']:
            meta = entry['topic_metadata']
            topics[meta['name']] = TopicInfo(
                meta['type'], tuple(parse_qos(meta.get('offered_qos_profiles') or [])))
        return int(info['message_count']), topics
    except Exception:  # a cut or hand-edited metadata.yaml only loses these hints
        return None, {}


class _Cut(Exception):
    """The data ends inside a record."""


class _Buffer:
    """Little-endian MCAP fields from bytes; `_Cut` where the bytes end too soon."""

    def __init__(self, data: bytes) -> None:
        self.data, self.pos = data, 0

    def take(self, size: int) -> bytes:
        if self.pos + size > len(self.data):
            raise _Cut
        out = self.data[self.pos:self.pos + size]
        self.pos += size
        return out

    def uint(self, size: int) -> int:
        return int.from_bytes(self.take(size), 'little')

    def string(self) -> str:
        return self.take(self.uint(4)).decode()

    def left(self) -> int:
        return len(self.data) - self.pos


# MCAP opcodes (https://mcap.dev/spec): the records the salvage reads; it skips the others.
_FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _DATA_END = 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F


class _Salvage:
    """An MCAP file's records read in file order, as far as they are whole.

    rosbags needs an MCAP's footer and summary; a file whose writer was killed has neither,
    but its chunks are complete records, in order, each with its schemas and channels before
    its messages. So the records are read one by one, and a chunk cut short is decoded as far
    as its compressed data goes (zstd decodes block by block).
    """

    def __init__(self, data: bytes) -> None:
        self.schemas: dict[int, tuple[str, str]] = {}
        self.channels: dict[int, tuple[str, str, str]] = {}
        self.messages: list[tuple[int, int, bytes]] = []
        self.cut: str | None = None
        """None if the data section is whole; else where and how it ends."""
        self.whole_bytes = 8
        """The file up to here was read whole."""
        if data[:8] != MCAP_MAGIC:
            raise BagError('not an MCAP file (bad magic)')
        buf = _Buffer(data)
        buf.pos = 8
        while True:
            start = buf.pos
            try:
                op, size = buf.uint(1), buf.uint(8)
            except _Cut:
                self.cut = f'ends at byte {len(data)}, without its summary and footer'
                return
            if op in (_FOOTER, _DATA_END):
                return
            body = buf.data[buf.pos:buf.pos + size]
            buf.pos += len(body)
            try:
                if op == _CHUNK:
                    self._chunk(_Buffer(body))
                else:
                    self._record(op, _Buffer(body))
                if len(body) < size:
                    raise _Cut
            except (_Cut, ZstdError, UnicodeDecodeError):
                self.cut = (f'is cut inside a record at byte {start} ({len(body)} of its '
                            f'{size} bytes are there)')
                return
            self.whole_bytes = buf.pos

    def _record(self, op: int, rec: _Buffer) -> None:
        if op == _SCHEMA:
            key = rec.uint(2)
            name, _encoding = rec.string(), rec.string()
            self.schemas[key] = (name, rec.take(rec.uint(4)).decode())
        elif op == _CHANNEL:
            key, schema = rec.uint(2), rec.uint(2)
            topic, _encoding = rec.string(), rec.string()
            meta = _Buffer(rec.take(rec.uint(4)))
            fields = {}
            while meta.left():
                field = meta.string()
                fields[field] = meta.string()
            self.channels[key] = (topic, self.schemas.get(schema, ('', ''))[0],
                                  fields.get('offered_qos_profiles', ''))
        elif op == _MESSAGE:
            channel, _sequence, log_time = rec.uint(2), rec.uint(4), rec.uint(8)
            rec.uint(8)  # publish time
            self.messages.append((log_time, channel, rec.data[rec.pos:]))

    def _chunk(self, rec: _Buffer) -> None:
        rec.take(16)  # start and end time
        size, _crc = rec.uint(8), rec.uint(4)
        compression = rec.string()
        payload = rec.data[rec.pos + 8:rec.pos + 8 + rec.uint(8)]
        if compression == 'zstd':
            records = ZstdDecompressor().decompress(payload)
        elif compression == '':
            records = payload
        else:
            raise BagError(f'unsupported MCAP chunk compression {compression!r}')
        inner = _Buffer(records)
        while inner.left():
            op, length = inner.uint(1), inner.uint(8)
            self._record(op, _Buffer(inner.take(length)))
        if len(records) < size:
            raise _Cut


def _salvage(mcap: pathlib.Path, store: Typestore, note: str | None,
             expected: int | None = None, listed: dict[str, TopicInfo] | None = None) -> Bag:
    """Read an MCAP file without rosbags' reader (see _Salvage); say what was lost."""
    try:
        found = _Salvage(mcap.read_bytes())
    except OSError as error:
        raise BagError(f'cannot read {mcap}: {error.strerror}') from None
    except BagError as error:
        raise BagError(f'{mcap}: {error}') from None
    for name, definition in found.schemas.values():
        if name not in store.fielddefs and definition:
            store.register(get_types_from_msg(definition, name))
    # Topics metadata.yaml lists whose channel record was lost in the cut have no messages
    # left, but they are still the bag's topics.
    topics = dict(listed or {})
    topics.update({topic: TopicInfo(msgtype, tuple(parse_qos(qos)) if qos else ())
                   for topic, msgtype, qos in found.channels.values()})
    known = {key: (topic, msgtype) for key, (topic, msgtype, _) in found.channels.items()}
    # in time order; messages with the same time stay in file order (the order they arrived)
    messages = sorted(((t, known[c], d) for t, c, d in found.messages if c in known),
                      key=lambda m: m[0])
    said = [note] if note else []
    if found.cut is not None:
        last = f', the last at {messages[-1][0] * 1e-9:.3f} s' if messages else ''
        rest = mcap.stat().st_size - found.whole_bytes
        said.append(f'{mcap.name} {found.cut}: read {len(messages)} messages{last}' + (
            f'; the last {rest} bytes (from byte {found.whole_bytes}) were not whole and were '
            'read as far as they go' if rest else ''))
        if expected is not None and expected > len(messages):
            said.append(f'metadata.yaml counted {expected} messages when it was last written, '
                        f'so at least {expected - len(messages)} are lost')

    def iterate(wanted: list | None) -> Iterator[BagMessage]:
        for time_ns, (topic, msgtype), data in messages:
            if wanted is None or topic in wanted:
                yield BagMessage(topic, msgtype, time_ns, data)

    return Bag(mcap, topics, '; '.join(said) or None, iterate)
