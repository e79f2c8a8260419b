"""The virtual Roomba answers Open Interface bytes on a real pty opened with pyserial.

The serial relay (dock_sim.serial_relay) is tested here too, between the two.
"""

from __future__ import annotations

import math
import pathlib
import signal
import subprocess
import sys
import time
from typing import Iterator

import numpy as np
import pytest
import serial

from dock_sim.serial_relay import SerialRelay
from dock_sim.virtual_roomba import FULL, OFF, PASSIVE, SAFE, VirtualRoomba

START, SAFE_OP, FULL_OP, STOP = b'\x80', b'\x83', b'\x84', b'\xad'
STREAM_7_35 = bytes([148, 2, 7, 35])
"""Stream packets 7 (bumps and wheel drops) and 35 (the OI mode)."""


@pytest.fixture
def robot(tmp_path: pathlib.Path) -> Iterator[VirtualRoomba]:
    """A virtual Roomba whose port is a symlink, like /dev/rfcomm0."""
    with VirtualRoomba(tmp_path / 'rfcomm0') as roomba:
        yield roomba


@pytest.fixture
def port(robot: VirtualRoomba) -> Iterator[serial.Serial]:
    """The robot's port opened as a driver would, at 115200 baud."""
    link = serial.Serial(robot.port, 115200, timeout=0)
    try:
        yield link
    finally:
        link.close()


def wait_for(condition, timeout_s: float = 1.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, 'condition not met in time'
        time.sleep(0.005)


def read_for(link: serial.Serial, duration_s: float) -> bytes:
    data = bytearray()
    deadline = time.monotonic() + duration_s
    while time.monotonic() < deadline:
        data += link.read(4096)
        time.sleep(0.005)
    return bytes(data)


def frames(data: bytes) -> list[bytes]:
    """Whole frames with a good checksum, found by header, length and checksum."""
    found, i = [], 0
    while i + 2 < len(data):
        end = i + data[i + 1] + 3
        if data[i] == 19 and end <= len(data) and sum(data[i:end]) % 256 == 0:
            found.append(data[i:end])
            i = end
        else:
            i += 1
    return found


def test_drive_direct_takes_the_right_wheel_first(robot: VirtualRoomba,
                                                   port: serial.Serial) -> None:
    """Drive Direct 0 100 255 156 in Safe mode means right +100, left -100 mm/s."""
    port.write(START + SAFE_OP + bytes([145, 0, 100, 255, 156]))
    wait_for(lambda: robot.wheels == (-100, 100))
    assert robot.mode == SAFE


def test_drive_radius_turns_left_when_positive(robot: VirtualRoomba,
                                                port: serial.Serial) -> None:
    """Drive -200 mm/s at radius 500 (the spec's example) runs both wheels back, right faster."""
    port.write(START + FULL_OP + bytes([137, 255, 56, 1, 244]))
    wait_for(lambda: robot.wheels != (0, 0))
    left, right = robot.wheels
    assert (left, right) == (round(-200 * 382.5 / 500), round(-200 * 617.5 / 500))
    assert robot.mode == FULL


def test_commands_are_ignored_until_start(robot: VirtualRoomba, port: serial.Serial) -> None:
    """In Off mode only Start is obeyed; in Passive, Drive is ignored."""
    port.write(SAFE_OP + bytes([145, 0, 100, 0, 100]))
    time.sleep(0.05)
    assert (robot.mode, robot.wheels) == (OFF, (0, 0))
    port.write(START + bytes([145, 0, 100, 0, 100]))
    wait_for(lambda: robot.mode == PASSIVE)
    time.sleep(0.05)
    assert robot.wheels == (0, 0)


def test_stop_and_start_stop_the_wheels(robot: VirtualRoomba, port: serial.Serial) -> None:
    """Start drops to Passive and Stop to Off, both with the wheels stopped."""
    port.write(START + SAFE_OP + bytes([145, 0, 50, 0, 50]))
    wait_for(lambda: robot.wheels == (50, 50))
    port.write(START)
    wait_for(lambda: robot.wheels == (0, 0) and robot.mode == PASSIVE)
    port.write(STOP)
    wait_for(lambda: robot.mode == OFF)


def test_stream_sends_requested_packets_every_15_ms(robot: VirtualRoomba,
                                                     port: serial.Serial) -> None:
    """Stream [35, 22] gives 19, 5, 35, mode, 22, mV high, mV low, checksum about 66 times/s."""
    port.write(START + SAFE_OP + bytes([148, 2, 35, 22]))
    data = read_for(port, 0.6)
    got = frames(data)
    assert 25 <= len(got) <= 45
    assert len(data) == 8 * len(got)
    frame = got[-1]
    assert frame[:4] == bytes([19, 5, 35, SAFE]) and frame[4] == 22
    assert 10000 < int.from_bytes(frame[5:7], 'big') < 20000


def test_stream_pause_and_stop(robot: VirtualRoomba, port: serial.Serial) -> None:
    """Pause (150 0) and an empty stream (148 0) both silence the stream; resume restarts it."""
    port.write(START + bytes([148, 1, 35]))
    assert frames(read_for(port, 0.1))
    port.write(bytes([150, 0]))
    time.sleep(0.05)
    port.reset_input_buffer()
    assert read_for(port, 0.1) == b''
    port.write(bytes([150, 1]))
    assert frames(read_for(port, 0.1))
    port.write(bytes([148, 0]))
    time.sleep(0.05)
    port.reset_input_buffer()
    assert read_for(port, 0.1) == b''


def test_sensors_and_query_list_answer_once(robot: VirtualRoomba, port: serial.Serial) -> None:
    """Sensors 35 answers the mode byte; Query List 35, 26 answers 1 + 2 bytes, no header."""
    port.write(START + bytes([142, 35]))
    assert read_for(port, 0.1) == bytes([PASSIVE])
    port.write(bytes([149, 2, 35, 26]))
    assert read_for(port, 0.1) == bytes([PASSIVE]) + (3000).to_bytes(2, 'big')


def test_wheels_integrate_into_pose_and_encoders(robot: VirtualRoomba,
                                                  port: serial.Serial) -> None:
    """200 mm/s for about 0.5 s moves 0.1 m ahead and about 0.1 m of encoder counts."""
    port.write(START + FULL_OP + bytes([149, 1, 43]))
    before = int.from_bytes(read_for(port, 0.1), 'big', signed=True)
    port.write(bytes([145, 0, 200, 0, 200]))
    time.sleep(0.5)
    port.write(bytes([145, 0, 0, 0, 0]))
    time.sleep(0.05)
    x, y, theta = robot.pose
    assert x == pytest.approx(0.1, abs=0.02)
    assert y == pytest.approx(0.0, abs=1e-6) and theta == pytest.approx(0.0, abs=1e-6)
    port.write(bytes([149, 1, 43]))
    after = int.from_bytes(read_for(port, 0.1), 'big', signed=True)
    assert (after - before) * math.pi * 0.072 / 508.8 == pytest.approx(x, abs=0.002)


def test_safe_mode_cliff_drops_to_passive(robot: VirtualRoomba, port: serial.Serial) -> None:
    """A cliff in Safe mode stops the wheels and drops to Passive; Full mode drives on."""
    port.write(START + SAFE_OP + bytes([145, 0, 100, 0, 100]))
    wait_for(lambda: robot.wheels == (100, 100))
    robot.world.cliff_front_left = True
    wait_for(lambda: robot.mode == PASSIVE and robot.wheels == (0, 0))
    port.write(FULL_OP + bytes([145, 0, 100, 0, 100]))
    wait_for(lambda: robot.wheels == (100, 100))
    time.sleep(0.05)
    assert robot.mode == FULL and robot.wheels == (100, 100)


def test_home_base_in_safe_mode_reads_as_docked(robot: VirtualRoomba,
                                                port: serial.Serial) -> None:
    """On the Home Base, Safe drops to Passive, packet 34 bit 1 is set and it charges."""
    port.write(START + SAFE_OP)
    wait_for(lambda: robot.mode == SAFE)
    robot.world.on_home_base = True
    wait_for(lambda: robot.mode == PASSIVE)
    port.reset_input_buffer()
    port.write(bytes([149, 3, 34, 21, 23]))
    assert read_for(port, 0.1) == bytes([2, 2, 0x05, 0xDC])


def test_bumps_and_drops_bits(robot: VirtualRoomba, port: serial.Serial) -> None:
    """Packet 7 carries bump right, bump left, drop right, drop left in bits 0 to 3."""
    robot.world.bump_left = True
    robot.world.wheel_drop_right = True
    port.write(START + bytes([142, 7]))
    assert read_for(port, 0.1) == bytes([0b0110])


def test_garbage_and_cut_frame_faults(robot: VirtualRoomba, port: serial.Serial) -> None:
    """Injected garbage and a cut frame appear on the wire between good frames."""
    port.write(START + bytes([148, 1, 35]))
    read_for(port, 0.05)
    robot.inject_garbage(b'\xde\xad\xbe\xef')
    robot.cut_next_frame()
    data = read_for(port, 0.1)
    assert b'\xde\xad\xbe\xef' + bytes([19, 2]) in data
    whole = frames(data)
    assert whole and len(data) == 4 + 2 + 5 * len(whole)


def test_silent_link_drops_both_directions(robot: VirtualRoomba, port: serial.Serial) -> None:
    """While silent nothing comes out and commands are lost; afterwards the stream resumes."""
    port.write(START + bytes([148, 1, 35]))
    read_for(port, 0.05)
    robot.set_silent(True)
    time.sleep(0.03)
    port.reset_input_buffer()
    port.write(SAFE_OP)
    assert read_for(port, 0.1) == b''
    assert robot.mode == PASSIVE
    robot.set_silent(False)
    assert frames(read_for(port, 0.1))


def test_closed_port_vanishes_and_comes_back(robot: VirtualRoomba, port: serial.Serial) -> None:
    """Closing the port breaks reads and removes the path; reopening serves a new pty there."""
    port.write(START + bytes([148, 1, 35]) + FULL_OP + bytes([145, 0, 80, 0, 80]))
    wait_for(lambda: robot.wheels == (80, 80))
    robot.close_port()
    assert not pathlib.Path(robot.port).exists()
    with pytest.raises(serial.SerialException, match='returned no data|read failed'):
        read_for(port, 0.1)
    with pytest.raises(serial.SerialException, match='No such file'):
        serial.Serial(robot.port, 115200)
    assert robot.wheels == (80, 80)
    robot.reopen_port()
    with serial.Serial(robot.port, 115200, timeout=0) as again:
        assert frames(read_for(again, 0.1))


def test_wrong_baud_rate_gets_no_answer(robot: VirtualRoomba) -> None:
    """A port opened at 57600 to a 115200 robot hears nothing and is not heard."""
    with serial.Serial(robot.port, 57600, timeout=0) as wrong:
        wrong.write(START + bytes([148, 1, 35]))
        assert read_for(wrong, 0.1) == b''
    assert robot.mode == OFF


def test_baud_command_switches_the_rate(robot: VirtualRoomba, port: serial.Serial) -> None:
    """After Baud code 10 the robot talks at 57600 only."""
    port.write(START + bytes([129, 10]))
    time.sleep(0.05)
    port.write(bytes([142, 35]))
    assert read_for(port, 0.1) == b''
    port.baudrate = 57600
    port.write(bytes([142, 35]))
    assert read_for(port, 0.1) == bytes([PASSIVE])


def test_command_line_runs_until_ctrl_c(tmp_path: pathlib.Path) -> None:
    """`python -m dock_sim.virtual_roomba --link PATH` serves PATH, and Ctrl-C removes it."""
    link = tmp_path / 'rfcomm0'
    process = subprocess.Popen([sys.executable, '-m', 'dock_sim.virtual_roomba', '--link',
                                str(link)], stdout=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == f'virtual Roomba on {link}'
        with serial.Serial(str(link), 115200, timeout=0) as port:
            port.write(START + bytes([142, 35]))
            assert read_for(port, 0.2) == bytes([PASSIVE])
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=5.0) == 0
        assert not link.exists()
    finally:
        process.kill()
        process.wait()


def test_the_wall_stops_the_body_and_presses_the_bumper(tmp_path: pathlib.Path) -> None:
    """Driving at the wall x = 0: the centre stops 0.17 m from it and both bumper bits are set."""
    with VirtualRoomba(tmp_path / 'rfcomm0', wall_x_m=0.0) as robot, \
            serial.Serial(robot.port, 115200, timeout=0) as port:
        robot.set_pose(0.3, 0.5, math.pi)
        port.write(START + FULL_OP + bytes([145, 0, 200, 0, 200]))
        wait_for(lambda: robot.touching_wall, timeout_s=2.0)
        time.sleep(0.2)
        x, y, theta = robot.pose
        assert x == pytest.approx(0.17, abs=1e-9) and y == pytest.approx(0.5, abs=1e-6)
        assert robot.wheels == (200, 200) and robot.bump_reported is None
        port.reset_input_buffer()
        port.write(bytes([142, 7]))
        assert read_for(port, 0.1) == bytes([0b0011])
        port.write(bytes([145, 255, 56, 255, 56]))
        wait_for(lambda: not robot.touching_wall)
        port.reset_input_buffer()
        port.write(bytes([142, 7]))
        assert read_for(port, 0.1) == bytes([0])


@pytest.mark.parametrize('heading_deg, bits', [(180.0, 0b11), (135.0, 0b10), (-135.0, 0b01),
                                               (0.0, 0b00)])
def test_the_side_of_the_bumper_follows_the_contact(tmp_path: pathlib.Path, heading_deg: float,
                                                    bits: int) -> None:
    """Facing the wall both halves; the wall on its left the left half; backing into it none."""
    with VirtualRoomba(tmp_path / 'rfcomm0', wall_x_m=0.0) as robot, \
            serial.Serial(robot.port, 115200, timeout=0) as port:
        robot.set_pose(0.1, 0.0, math.radians(heading_deg))
        assert robot.pose[0] == pytest.approx(0.17) and robot.touching_wall
        port.write(START + bytes([142, 7]))
        assert read_for(port, 0.1) == bytes([bits])


def test_bump_reported_marks_the_first_streamed_frame(tmp_path: pathlib.Path) -> None:
    """The first frame with a bump is marked (time, frame count) while it lasts, cleared after."""
    with VirtualRoomba(tmp_path / 'rfcomm0') as robot, \
            serial.Serial(robot.port, 115200, timeout=0) as port:
        port.write(START + FULL_OP + bytes([148, 1, 7]))
        streamed = frames(read_for(port, 0.1))
        before = time.monotonic()
        robot.world.bump_right = True
        wait_for(lambda: robot.bump_reported is not None)
        first = robot.bump_reported
        assert before <= first.time_s <= before + 0.05
        assert first.frames >= len(streamed) + 1
        assert frames(read_for(port, 0.05))[-1][3] == 1
        assert robot.bump_reported == first
        port.write(bytes([145, 0, 50, 0, 50]))
        wait_for(lambda: robot.wheels == (50, 50))
        assert robot.wheels_changed.frames > first.frames
        assert robot.wheels_changed.time_s > first.time_s
        robot.world.bump_right = False
        wait_for(lambda: robot.bump_reported is None)


def test_the_wheel_quantum_rounds_each_wheel(tmp_path: pathlib.Path) -> None:
    """With a 28.5 mm/s quantum, 90 and 110 mm/s are made as 85.5 and 114: a 6.9 deg/s turn."""
    with VirtualRoomba(tmp_path / 'rfcomm0', wheel_quantum_mm_s=28.5) as robot, \
            serial.Serial(robot.port, 115200, timeout=0) as port:
        port.write(START + FULL_OP + bytes([145, 0, 110, 0, 90]))
        wait_for(lambda: robot.wheels == (90, 110))
        assert robot.actual_wheels == pytest.approx((85.5, 114.0))
        start, heading = time.monotonic(), robot.pose[2]
        time.sleep(1.0)
        rate = (robot.pose[2] - heading) / (time.monotonic() - start)
        assert rate == pytest.approx(28.5 / 235, rel=0.05)


def test_without_options_the_robot_is_exact_and_has_no_wall(robot: VirtualRoomba) -> None:
    """By default: no quantum (90 stays 90), and any pose is allowed."""
    robot.set_pose(-5.0, 0.0, 0.0)
    assert robot.pose == (-5.0, 0.0, 0.0) and not robot.touching_wall
    with serial.Serial(robot.port, 115200, timeout=0) as port:
        port.write(START + FULL_OP + bytes([145, 0, 110, 0, 90]))
        wait_for(lambda: robot.wheels == (90, 110))
    assert robot.actual_wheels == (90.0, 110.0)


def test_a_command_between_ticks_counts_from_its_arrival(robot: VirtualRoomba,
                                                         port: serial.Serial) -> None:
    """Speeds switched every few ms still integrate to their time average."""
    port.write(START + FULL_OP)
    wait_for(lambda: robot.mode == FULL)
    start_x, start = robot.pose[0], time.monotonic()
    for _ in range(100):
        port.write(bytes([145, 0, 200, 0, 200]))
        time.sleep(0.004)
        port.write(bytes([145, 0, 0, 0, 0]))
        time.sleep(0.004)
    wait_for(lambda: robot.wheels == (0, 0))
    elapsed = time.monotonic() - start
    assert (robot.pose[0] - start_x) == pytest.approx(0.1 * elapsed, rel=0.25)


@pytest.fixture
def link(tmp_path: pathlib.Path) -> Iterator[tuple[VirtualRoomba, SerialRelay, serial.Serial]]:
    """The virtual Roomba, the relay in front of it, and the relay's port opened as a driver."""
    with VirtualRoomba(tmp_path / 'roomba') as roomba:
        relay = SerialRelay(tmp_path / 'roomba', tmp_path / 'relay', np.random.default_rng(0))
        relay.start()
        port = serial.Serial(str(tmp_path / 'relay'), 115200, timeout=0)
        try:
            yield roomba, relay, port
        finally:
            port.close()
            relay.close()


def test_bytes_pass_both_ways_unchanged(link) -> None:
    """Commands reach the robot as sent; its frames reach the driver whole, as it sent them."""
    roomba, relay, port = link
    port.write(START + SAFE_OP + bytes([145, 0, 100, 255, 156]) + STREAM_7_35)
    wait_for(lambda: roomba.wheels == (-100, 100) and relay.frames > 10, 2.0)
    assert roomba.commands()[:3] == [START, SAFE_OP, bytes([145, 0, 100, 255, 156])]
    data = read_for(port, 0.2)
    # 19, 4, 7, bumps, 35, mode, checksum: the unbumped frame, every byte of it (the read
    # began at the stream's first frame, and may end inside a frame).
    frame = bytes([19, 4, 7, 0, 35, SAFE])
    frame += bytes([-sum(frame) & 0xFF])
    whole = len(data) // len(frame)
    assert whole > 10 and data.startswith(frame * whole)
    assert relay.drives[0][2:] == (-100, 100) and relay.first_bumped is None


def test_a_pressed_bumper_sets_the_bits_with_a_good_checksum(link) -> None:
    """Pressed: both halves in every frame, the checksum mended; released: clear again."""
    roomba, relay, port = link
    port.write(START + SAFE_OP + STREAM_7_35)
    wait_for(lambda: relay.frames > 5)
    relay.press_bumper(True)
    read_for(port, 0.1)
    pressed = read_for(port, 0.2)
    relay.press_bumper(False)
    read_for(port, 0.1)
    released = read_for(port, 0.2)
    for data, bits in ((pressed, 0b11), (released, 0)):
        # frames() finds whole frames by header, length and checksum: a read may cut one.
        got = frames(data)
        assert len(got) > 5 and len(data) < 7 * (len(got) + 2)
        assert all(f[:3] == bytes([19, 4, 7]) and f[3] == bits for f in got)
    # The robot itself felt nothing: nothing pressed its bumper.
    assert not roomba.world.bump_left and not roomba.world.bump_right
    mark = relay.first_bumped
    assert mark is not None and 5 < mark.frames < relay.frames


def test_drives_count_the_frames_passed_before_each(link) -> None:
    """A Drive Direct sent after n frames reached the driver is recorded after n frames."""
    roomba, relay, port = link
    port.write(START + SAFE_OP + STREAM_7_35)
    wait_for(lambda: relay.frames > 5)
    before = relay.frames
    port.write(bytes([145, 0, 50, 0, 50]))
    wait_for(lambda: len(relay.drives) == 1)
    drive = relay.drives[0]
    assert before <= drive.frames <= relay.frames and drive[2:] == (50, 50)
    wait_for(lambda: roomba.wheels == (50, 50))  # passed on after it was recorded


def test_bytes_that_are_not_frames_pass_as_they_came(link) -> None:
    """Garbage from the robot's side (a header byte included) reaches the driver unchanged."""
    roomba, relay, port = link
    port.write(START + SAFE_OP)
    wait_for(lambda: roomba.mode == SAFE)
    roomba.inject_garbage(b'\x13\x02\xde\xad\xbe\xef')
    assert read_for(port, 0.2) == b'\x13\x02\xde\xad\xbe\xef'
