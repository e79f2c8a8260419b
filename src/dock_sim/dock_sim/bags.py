"""rosbag2 files of the docking graph, with the rosbags library (no ROS needed to read them).

Messages stay the CDR bytes that rmw sends, so recording and replaying change nothing.
dock_interfaces types are registered in the typestore from their installed .msg definitions,
so the bags carry those definitions and any rosbags or `ros2 bag` user can read them.
"""

from __future__ import annotations

import dataclasses
import pathlib
from typing import Iterable, Iterator

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from rosbags.typesys.store import Typestore

__all__ = ['BagError', 'BagMessage', 'BagWriter', 'COMPRESSIONS', 'read_bag', 'STORAGES',
           'typestore']

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
# Per-message zstd, as `ros2 bag record --compression-mode message` writes it.
COMPRESSIONS = ('none', 'zstd')
INTERFACE_PACKAGES = ('dock_interfaces',)


class BagError(RuntimeError):
    """A bag could not be written or read; the message says what to do."""


@dataclasses.dataclass(frozen=True)
class BagMessage:
    """One recorded message: its topic, type, receive time and CDR bytes."""

    topic: str
    msgtype: str
    time_ns: int
    data: bytes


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
    """Write raw CDR messages to a new rosbag2 (MCAP by default, optionally zstd-compressed)."""

    def __init__(self, path: str | pathlib.Path, storage: str = 'mcap',
                 store: Typestore | None = None, compression: str = 'none') -> None:
        if storage not in STORAGES:
            raise BagError(f'unknown storage {storage!r}: use one of {sorted(STORAGES)}')
        if compression not in COMPRESSIONS:
            raise BagError(f'unknown compression {compression!r}: use one of {COMPRESSIONS}')
        self.path = pathlib.Path(path)
        if self.path.exists():
            raise BagError(f'{self.path} exists: choose another output or remove it')
        self.store = store or typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        if compression == 'zstd':
            self._writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._connections = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str) -> None:
        """Declare a topic before writing to it; its type must be known to the typestore."""
        if topic in self._connections:
            return
        if msgtype not in self.store.fielddefs:
            raise BagError(f'type {msgtype} of {topic} is unknown to the typestore')
        self._connections[topic] = self._writer.add_connection(topic, msgtype,
                                                               typestore=self.store)
        self.counts[topic] = 0

    def write(self, topic: str, time_ns: int, data: bytes) -> None:
        """Append one message of a declared topic."""
        self._writer.write(self._connections[topic], time_ns, data)
        self.counts[topic] += 1

    def close(self) -> None:
        """Finish the bag (its index and metadata); the bag is readable after this."""
        self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_bag(path: str | pathlib.Path, topics: Iterable[str] | None = None,
             store: Typestore | None = None) -> Iterator[BagMessage]:
    """Yield a bag's messages in time order, optionally only those of some topics."""
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f'no bag at {path}')
    wanted = set(topics) if topics else None
    with AnyReader([path], default_typestore=store or typestore()) as reader:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if wanted and not connections:
            raise BagError(f'{path} has none of the topics {sorted(wanted)}; it has '
                           f'{sorted(c.topic for c in reader.connections)}')
        for connection, time_ns, data in reader.messages(connections=connections):
            yield BagMessage(connection.topic, connection.msgtype, time_ns, bytes(data))
