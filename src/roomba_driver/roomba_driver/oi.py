"""The iRobot Open Interface (Create 2 / Roomba 600 spec): commands, sensor packets, streams.

Commands are bytes: an opcode, then data, 16-bit values signed and high byte first. Sensor
packets decode to integers; a stream arrives as frames `19, N, id1, data1..., checksum` whose
bytes, checksum included, sum to 0 in their low byte. `StreamParser` cuts frames out of a
byte stream and resynchronises after garbage or a cut frame without losing the next good one.
"""

from __future__ import annotations

import dataclasses
import enum
import struct
from typing import Iterable, Mapping

__all__ = [
    'BAUD_CODES', 'OIError', 'OIMode', 'Opcode', 'PACKET_FORMATS', 'RADIUS_STRAIGHT',
    'SensorState', 'StreamParser', 'STREAM_HEADER', 'STREAM_PERIOD_S', 'baud', 'decode_packet',
    'drive', 'drive_direct', 'encode_frame', 'full', 'pause_resume', 'query_list', 'safe',
    'seek_dock', 'sensors', 'start', 'stop', 'stream',
]


class OIError(ValueError):
    """A command argument or a sensor packet the Open Interface does not accept."""


class Opcode(enum.IntEnum):
    """Command opcodes."""

    START = 128
    BAUD = 129
    SAFE = 131
    FULL = 132
    DRIVE = 137
    SENSORS = 142
    SEEK_DOCK = 143
    DRIVE_DIRECT = 145
    STREAM = 148
    QUERY_LIST = 149
    PAUSE_RESUME = 150
    STOP = 173


class OIMode(enum.IntEnum):
    """The OI mode reported by packet 35."""

    OFF = 0
    PASSIVE = 1
    SAFE = 2
    FULL = 3


BAUD_CODES = {300: 0, 600: 1, 1200: 2, 2400: 3, 4800: 4, 9600: 5, 14400: 6, 19200: 7,
              28800: 8, 38400: 9, 57600: 10, 115200: 11}
"""Baud rate -> the code the Baud command carries."""

RADIUS_STRAIGHT = 32768
"""Drive radius meaning 'straight' (sent as 0x8000)."""

STREAM_PERIOD_S = 0.015
"""The robot sends a stream frame every 15 ms."""
MAX_VELOCITY_MM_S = 500
MAX_RADIUS_MM = 2000
STREAM_HEADER = 19

PACKET_FORMATS: dict[int, str] = {
    7: 'B',     # bumps and wheel drops
    9: 'B',     # cliff left
    10: 'B',    # cliff front left
    11: 'B',    # cliff front right
    12: 'B',    # cliff right
    19: '>h',   # distance, mm since last read
    20: '>h',   # angle, degrees since last read, counter-clockwise positive
    21: 'B',    # charging state
    22: '>H',   # voltage, mV
    23: '>h',   # current, mA, positive = charging
    25: '>H',   # battery charge, mAh
    26: '>H',   # battery capacity, mAh
    34: 'B',    # charging sources available
    35: 'B',    # OI mode
    43: '>h',   # left encoder counts
    44: '>h',   # right encoder counts
}
"""Packet id -> struct format of its data, for the packets this driver decodes."""


def _packet_size(packet_id: int) -> int:
    try:
        return struct.calcsize(PACKET_FORMATS[packet_id])
    except KeyError:
        raise OIError(f'packet {packet_id} is not supported') from None


def start() -> bytes:
    """Start: open the OI, enter Passive."""
    return bytes([Opcode.START])


def baud(rate: int) -> bytes:
    """Baud: switch the robot's serial rate (wait 100 ms before sending again)."""
    try:
        return bytes([Opcode.BAUD, BAUD_CODES[rate]])
    except KeyError:
        raise OIError(f'baud rate {rate} is not one of {sorted(BAUD_CODES)}') from None


def safe() -> bytes:
    """Safe: full control with cliff, wheel-drop and charger safety."""
    return bytes([Opcode.SAFE])


def full() -> bytes:
    """Full: full control, no safety checks."""
    return bytes([Opcode.FULL])


def stop() -> bytes:
    """Stop: close the OI, enter Off, end streams."""
    return bytes([Opcode.STOP])


def seek_dock() -> bytes:
    """Seek Dock: the robot's own docking behaviour (enters Passive)."""
    return bytes([Opcode.SEEK_DOCK])


def _check_velocity(name: str, value: int) -> None:
    if not -MAX_VELOCITY_MM_S <= value <= MAX_VELOCITY_MM_S:
        raise OIError(f'{name} {value} mm/s is outside -500..500')


def drive(velocity_mm_s: int, radius_mm: int) -> bytes:
    """Drive: velocity and turn radius (positive turns left; 1/-1 spin, 32768 straight)."""
    _check_velocity('velocity', velocity_mm_s)
    straight = radius_mm in (RADIUS_STRAIGHT, 32767)
    if not straight and not -MAX_RADIUS_MM <= radius_mm <= MAX_RADIUS_MM:
        raise OIError(f'radius {radius_mm} mm is outside -2000..2000 and not straight')
    return struct.pack('>BhH', Opcode.DRIVE, velocity_mm_s, radius_mm & 0xFFFF)


def drive_direct(right_mm_s: int, left_mm_s: int) -> bytes:
    """Drive Direct: each wheel's velocity, the RIGHT wheel first."""
    _check_velocity('right wheel velocity', right_mm_s)
    _check_velocity('left wheel velocity', left_mm_s)
    return struct.pack('>Bhh', Opcode.DRIVE_DIRECT, right_mm_s, left_mm_s)


def sensors(packet_id: int) -> bytes:
    """Sensors: ask once for one packet."""
    _packet_size(packet_id)
    return bytes([Opcode.SENSORS, packet_id])


def _id_list(opcode: int, packet_ids: Iterable[int]) -> bytes:
    ids = list(packet_ids)
    for packet_id in ids:
        _packet_size(packet_id)
    return bytes([opcode, len(ids), *ids])


def query_list(packet_ids: Iterable[int]) -> bytes:
    """Query List: ask once for several packets, answered back to back without ids."""
    return _id_list(Opcode.QUERY_LIST, packet_ids)


def stream(packet_ids: Iterable[int]) -> bytes:
    """Stream: send these packets every 15 ms (an empty list stops the stream)."""
    return _id_list(Opcode.STREAM, packet_ids)


def pause_resume(run: bool) -> bytes:
    """Pause/Resume Stream: 0 pauses, 1 resumes."""
    return bytes([Opcode.PAUSE_RESUME, 1 if run else 0])


def decode_packet(packet_id: int, data: bytes) -> int:
    """Decode one sensor packet's data bytes to its integer value."""
    size = _packet_size(packet_id)
    if len(data) != size:
        raise OIError(f'packet {packet_id} has {size} data bytes, got {len(data)}')
    return struct.unpack(PACKET_FORMATS[packet_id], data)[0]


def encode_frame(packets: Mapping[int, int]) -> bytes:
    """Encode a stream frame (header, length, id and data per packet, checksum)."""
    body = bytearray()
    for packet_id, value in packets.items():
        _packet_size(packet_id)
        body.append(packet_id)
        body += struct.pack(PACKET_FORMATS[packet_id], value)
    frame = bytearray([STREAM_HEADER, len(body)]) + body
    frame.append(-sum(frame) & 0xFF)
    return bytes(frame)


class StreamParser:
    """Cut stream frames out of arbitrary chunks of bytes.

    A candidate frame is accepted only when its checksum holds and its body splits exactly
    into the expected packets; otherwise only its first byte is dropped and the search goes on
    from the next header byte, so a good frame hidden behind garbage or a cut frame is kept.
    """

    def __init__(self, packet_ids: Iterable[int]) -> None:
        self.packet_ids = tuple(packet_ids)
        self.body_size = sum(1 + _packet_size(i) for i in self.packet_ids)
        self.frames = 0
        self.bad_checksums = 0
        self.discarded_bytes = 0
        self._buffer = bytearray()

    def feed(self, data: bytes) -> list[dict[int, int]]:
        """Add received bytes; return the frames they completed, each as {packet id: value}."""
        self._buffer += data
        frames = []
        while True:
            start = self._buffer.find(STREAM_HEADER)
            if start < 0:
                self._discard(len(self._buffer))
                return frames
            self._discard(start)
            if len(self._buffer) < 2:
                return frames
            if self._buffer[1] != self.body_size:
                self._discard(1)
                continue
            end = self.body_size + 3
            if len(self._buffer) < end:
                return frames
            frame = bytes(self._buffer[:end])
            packets = self._split(frame)
            if packets is None:
                self._discard(1)
                continue
            del self._buffer[:end]
            self.frames += 1
            frames.append(packets)

    def _split(self, frame: bytes) -> dict[int, int] | None:
        if sum(frame) & 0xFF:
            self.bad_checksums += 1
            return None
        packets = {}
        offset = 2
        for packet_id in self.packet_ids:
            if frame[offset] != packet_id:
                return None
            size = _packet_size(packet_id)
            packets[packet_id] = decode_packet(packet_id, frame[offset + 1:offset + 1 + size])
            offset += 1 + size
        return packets

    def _discard(self, count: int) -> None:
        self.discarded_bytes += count
        del self._buffer[:count]


@dataclasses.dataclass(frozen=True)
class SensorState:
    """The decoded sensor packets a docking robot needs."""

    bump_right: bool = False
    bump_left: bool = False
    wheel_drop_right: bool = False
    wheel_drop_left: bool = False
    cliff_left: bool = False
    cliff_front_left: bool = False
    cliff_front_right: bool = False
    cliff_right: bool = False
    charging_state: int = 0
    voltage_mv: int = 0
    current_ma: int = 0
    charge_mah: int = 0
    capacity_mah: int = 0
    charging_sources: int = 0
    oi_mode: int = OIMode.OFF
    left_encoder: int = 0
    right_encoder: int = 0

    @classmethod
    def from_packets(cls, packets: Mapping[int, int]) -> SensorState:
        """Build the state from decoded packets {id: value} (missing packets stay default)."""
        fields: dict[str, int | bool] = {}
        if 7 in packets:
            bits = packets[7]
            fields.update(bump_right=bool(bits & 1), bump_left=bool(bits & 2),
                          wheel_drop_right=bool(bits & 4), wheel_drop_left=bool(bits & 8))
        names = {9: 'cliff_left', 10: 'cliff_front_left', 11: 'cliff_front_right',
                 12: 'cliff_right'}
        for packet_id, name in names.items():
            if packet_id in packets:
                fields[name] = bool(packets[packet_id])
        values = {21: 'charging_state', 22: 'voltage_mv', 23: 'current_ma', 25: 'charge_mah',
                  26: 'capacity_mah', 34: 'charging_sources', 35: 'oi_mode',
                  43: 'left_encoder', 44: 'right_encoder'}
        for packet_id, name in values.items():
            if packet_id in packets:
                fields[name] = packets[packet_id]
        return cls(**fields)

    @property
    def bumped(self) -> bool:
        """Either bumper pressed."""
        return self.bump_left or self.bump_right

    @property
    def cliff(self) -> bool:
        """Any cliff sensor sees a drop."""
        return (self.cliff_left or self.cliff_front_left or self.cliff_front_right
                or self.cliff_right)

    @property
    def wheel_dropped(self) -> bool:
        """Either wheel dropped."""
        return self.wheel_drop_left or self.wheel_drop_right

    @property
    def on_home_base(self) -> bool:
        """The Home Base is a charging source (bit 1 of packet 34): the robot is docked."""
        return bool(self.charging_sources & 2)
