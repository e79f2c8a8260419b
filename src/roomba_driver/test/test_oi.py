"""The Open Interface codec against byte vectors worked out from the spec."""

from __future__ import annotations

import pytest

from roomba_driver import oi

# Packets 7 (bumps = 3) and 22 (15000 mV): N = 5 bytes between N and the checksum, and
# 19 + 5 + 7 + 3 + 22 + 58 + 152 = 266, so the checksum is 256 - 10.
FRAME = bytes([19, 5, 7, 3, 22, 58, 152, 246])


@pytest.mark.parametrize('command, expected', [
    (oi.start(), [128]),
    (oi.baud(115200), [129, 11]),
    (oi.baud(57600), [129, 10]),
    (oi.baud(19200), [129, 7]),
    (oi.safe(), [131]),
    (oi.full(), [132]),
    (oi.stop(), [173]),
    (oi.seek_dock(), [143]),
    (oi.sensors(35), [142, 35]),
    (oi.query_list([7, 43, 44]), [149, 3, 7, 43, 44]),
    (oi.stream([22, 35]), [148, 2, 22, 35]),
    (oi.stream([]), [148, 0]),
    (oi.pause_resume(False), [150, 0]),
    (oi.pause_resume(True), [150, 1]),
])
def test_simple_commands(command: bytes, expected: list[int]) -> None:
    """Each command is its opcode and data bytes as the spec lists them."""
    assert command == bytes(expected)


@pytest.mark.parametrize('velocity, radius, expected', [
    (-200, 500, [137, 255, 56, 1, 244]),
    (500, oi.RADIUS_STRAIGHT, [137, 1, 244, 128, 0]),
    (100, -1, [137, 0, 100, 255, 255]),
    (100, 1, [137, 0, 100, 0, 1]),
    (-500, -2000, [137, 254, 12, 248, 48]),
])
def test_drive_bytes(velocity: int, radius: int, expected: list[int]) -> None:
    """Drive sends velocity then radius, signed 16-bit, high byte first (spec example first)."""
    assert oi.drive(velocity, radius) == bytes(expected)


def test_drive_direct_sends_right_wheel_first() -> None:
    """Drive Direct(right 100, left -100) is 145, 0 100, 255 156: the right wheel comes first."""
    assert oi.drive_direct(right_mm_s=100, left_mm_s=-100) == bytes([145, 0, 100, 255, 156])


@pytest.mark.parametrize('call, match', [
    (lambda: oi.drive(501, 100), 'velocity 501 mm/s is outside'),
    (lambda: oi.drive(100, 2001), 'radius 2001 mm is outside'),
    (lambda: oi.drive_direct(0, -501), 'left wheel velocity -501'),
    (lambda: oi.drive_direct(600, 0), 'right wheel velocity 600'),
    (lambda: oi.baud(12345), 'baud rate 12345 is not one of'),
    (lambda: oi.sensors(99), 'packet 99 is not supported'),
    (lambda: oi.stream([7, 200]), 'packet 200 is not supported'),
])
def test_out_of_range_arguments_are_refused(call, match: str) -> None:
    """Arguments the OI does not accept raise OIError naming the value."""
    with pytest.raises(oi.OIError, match=match):
        call()


@pytest.mark.parametrize('packet_id, data, value', [
    (7, bytes([0b1010]), 10),
    (22, bytes([0x3A, 0x98]), 15000),
    (23, bytes([0xFF, 0x38]), -200),
    (23, bytes([0x05, 0xDC]), 1500),
    (25, bytes([0xFF, 0xFF]), 65535),
    (19, bytes([0xFF, 0xFF]), -1),
    (20, bytes([0x00, 0x5A]), 90),
    (43, bytes([0x80, 0x00]), -32768),
    (44, bytes([0x7F, 0xFF]), 32767),
    (35, bytes([3]), 3),
])
def test_decode_packet(packet_id: int, data: bytes, value: int) -> None:
    """Packets decode with the spec's size and signedness, high byte first."""
    assert oi.decode_packet(packet_id, data) == value


def test_decode_packet_checks_size() -> None:
    """A packet with the wrong number of data bytes is refused."""
    with pytest.raises(oi.OIError, match='packet 22 has 2 data bytes, got 1'):
        oi.decode_packet(22, b'\x01')


def test_sensor_state_from_packets() -> None:
    """Bit fields, cliffs and docking sources land in the named fields."""
    state = oi.SensorState.from_packets(
        {7: 0b0110, 9: 0, 10: 1, 11: 0, 12: 0, 34: 2, 35: 1, 43: -5, 44: 7})
    assert (state.bump_right, state.bump_left) == (False, True)
    assert (state.wheel_drop_right, state.wheel_drop_left) == (True, False)
    assert state.bumped and state.wheel_dropped and state.cliff and state.cliff_front_left
    assert state.on_home_base and state.oi_mode == oi.OIMode.PASSIVE
    assert (state.left_encoder, state.right_encoder) == (-5, 7)
    assert not oi.SensorState.from_packets({7: 0, 34: 1}).on_home_base


def test_encode_frame_matches_hand_computed_bytes() -> None:
    """A frame is 19, N, id, data..., checksum, and all its bytes sum to 0 modulo 256."""
    assert oi.encode_frame({7: 3, 22: 15000}) == FRAME
    assert sum(FRAME) % 256 == 0


def test_parser_decodes_a_good_frame_fed_byte_by_byte() -> None:
    """A frame split across many reads comes out once, decoded."""
    parser = oi.StreamParser([7, 22])
    frames = [f for byte in FRAME for f in parser.feed(bytes([byte]))]
    assert frames == [{7: 3, 22: 15000}]
    assert parser.discarded_bytes == 0


def test_parser_rejects_a_bad_checksum_and_keeps_the_next_frame() -> None:
    """A frame with a wrong checksum is dropped and counted; the frame after it is decoded."""
    parser = oi.StreamParser([7, 22])
    bad = FRAME[:-1] + bytes([(FRAME[-1] + 1) % 256])
    assert parser.feed(bad) == []
    assert parser.bad_checksums == 1
    assert parser.feed(FRAME) == [{7: 3, 22: 15000}]


def test_parser_resyncs_after_garbage_with_header_bytes() -> None:
    """Garbage full of 19s and lookalike length bytes is skipped without losing the frame."""
    parser = oi.StreamParser([7, 22])
    garbage = bytes([0, 19, 19, 5, 1, 2, 3, 19, 5, 7, 3, 22, 0, 0, 1, 255])
    assert parser.feed(garbage + FRAME + FRAME) == [{7: 3, 22: 15000}] * 2
    assert parser.discarded_bytes == len(garbage)


def test_parser_resyncs_after_a_cut_frame() -> None:
    """Half a frame followed by whole ones loses the half only."""
    parser = oi.StreamParser([7, 22])
    other = oi.encode_frame({7: 0, 22: 14000})
    assert parser.feed(other[:4] + FRAME + other) == [{7: 3, 22: 15000}, {7: 0, 22: 14000}]
    assert parser.frames == 2


def test_parser_refuses_a_frame_with_other_packets() -> None:
    """A checksummed frame of the right length but other packet ids is not taken."""
    parser = oi.StreamParser([7, 22])
    assert parser.feed(oi.encode_frame({9: 1, 23: -5})) == []
    assert parser.feed(FRAME) == [{7: 3, 22: 15000}]
