"""The driver's link and safety logic against the virtual Roomba over a real pty."""

from __future__ import annotations

import math
import pathlib
import time
from typing import Callable, Iterator

from dock_sim.virtual_roomba import FULL, PASSIVE, SAFE, VirtualRoomba
import pytest

from roomba_driver.driver import DriverConfig, LinkState, RoombaDriver


@pytest.fixture
def robot(tmp_path: pathlib.Path) -> Iterator[VirtualRoomba]:
    """A virtual Roomba behind a symlinked port."""
    with VirtualRoomba(tmp_path / 'rfcomm0') as roomba:
        yield roomba


def make_driver(robot: VirtualRoomba, **overrides) -> RoombaDriver:
    return RoombaDriver(DriverConfig(port=robot.port, **overrides))


def run_until(driver: RoombaDriver, condition: Callable[[], bool], timeout_s: float = 2.0,
              command: tuple[float, float] | None = None, period_s: float = 0.015) -> float:
    """Step the driver every period_s (commanding if asked) until condition(); return the time."""
    start = time.monotonic()
    while not condition():
        elapsed = time.monotonic() - start
        assert elapsed < timeout_s, f'condition not met in {timeout_s} s ({driver.reason})'
        if command is not None:
            driver.command(*command)
        driver.step()
        time.sleep(period_s)
    return time.monotonic() - start


def run_for(driver: RoombaDriver, duration_s: float,
            command: tuple[float, float] | None = None, period_s: float = 0.015) -> None:
    deadline = time.monotonic() + duration_s
    while time.monotonic() < deadline:
        if command is not None:
            driver.command(*command)
        driver.step()
        time.sleep(period_s)


def connected(robot: VirtualRoomba, **overrides) -> RoombaDriver:
    driver = make_driver(robot, **overrides)
    run_until(driver, lambda: driver.link is LinkState.UP)
    return driver


def motion_commands(robot: VirtualRoomba) -> list[bytes]:
    return [c for c in robot.commands() if c[0] in (137, 145) and c[1:] != bytes(4)]


@pytest.mark.parametrize('overrides, match', [
    ({'mode': 'passive'}, "mode must be 'safe' or 'full'"),
    ({'baud': 12345}, 'baud 12345 is not an OI rate'),
    ({'baud': 19200}, r'the stream fits \[28800, 38400, 57600, 115200\]'),
    ({'cmd_timeout_s': 0.0}, 'cmd_timeout_s must be positive'),
    ({'link_timeout_s': math.nan}, 'link_timeout_s must be positive'),
    ({'turn_mode': 'smooth'}, "turn_mode must be 'direct' or 'dither'"),
    ({'wheel_quantum_mm_s': -1.0}, 'wheel_quantum_mm_s must be positive'),
])
def test_config_refuses_bad_values(overrides: dict, match: str) -> None:
    """Mode, baud and timeouts are checked when the configuration is made."""
    with pytest.raises(ValueError, match=match):
        DriverConfig(**overrides)


def test_connects_in_safe_mode_and_streams(robot: VirtualRoomba) -> None:
    """Opening sends Start, Safe, a stop and the stream request; frames then bring the link up."""
    driver = connected(robot)
    assert robot.mode == SAFE
    assert robot.commands()[:3] == [b'\x80', b'\x83', bytes([145, 0, 0, 0, 0])]
    assert robot.streaming == [7, 9, 10, 11, 12, 21, 22, 23, 25, 26, 34, 35, 43, 44]
    assert driver.sensors.voltage_mv > 0 and driver.sensors.oi_mode == SAFE


def test_full_mode(robot: VirtualRoomba) -> None:
    """With mode 'full' the driver opens the robot in Full."""
    connected(robot, mode='full')
    assert robot.mode == FULL


def test_commands_reach_the_wheels_with_rep103_signs(robot: VirtualRoomba) -> None:
    """Forward drives both wheels forward; a positive angular z turns left (right wheel faster)."""
    driver = connected(robot)
    run_until(driver, lambda: robot.wheels == (200, 200), command=(0.2, 0.0))
    run_until(driver, lambda: robot.wheels == (141, 259), command=(0.2, 0.5))
    run_until(driver, lambda: robot.wheels == (-118, 118), command=(0.0, 1.0))


def test_reverse_goes_out_as_negative_drive_direct_bytes(robot: VirtualRoomba) -> None:
    """-0.1 m/s at +5 deg/s is Drive Direct right -90, left -110 (0xFFA6, 0xFF92)."""
    driver = connected(robot)
    x0 = robot.pose[0]
    run_until(driver, lambda: robot.wheels == (-110, -90), command=(-0.1, math.radians(5)))
    assert bytes([145, 0xFF, 0xA6, 0xFF, 0x92]) in robot.commands()
    run_for(driver, 0.3, command=(-0.1, math.radians(5)))
    assert robot.pose[0] < x0 - 0.02
    assert robot.pose[2] > 0.0


@pytest.mark.parametrize('linear, angular', [(math.nan, 0.0), (0.1, math.inf), (1e308, 0.0),
                                             (0.0, -1e6)])
def test_bad_commands_are_refused_and_do_not_keep_motion_alive(robot: VirtualRoomba,
                                                               linear: float,
                                                               angular: float) -> None:
    """A non-finite or out-of-range twist is refused and counted; the watchdog still stops."""
    driver = connected(robot, cmd_timeout_s=0.3)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))
    refusal = driver.command(linear, angular)
    assert refusal is not None and driver.refused == {refusal.kind: 1}
    stopped_after = run_until(driver, lambda: robot.wheels == (0, 0), command=(linear, angular))
    assert stopped_after <= 0.5
    assert sum(driver.refused.values()) > 2
    assert all(c[0] != 145 or c == bytes([145, 0, 100, 0, 100]) or c[1:] == bytes(4)
               for c in robot.commands())


def test_dither_makes_the_mean_turn_on_a_quantised_robot(tmp_path: pathlib.Path) -> None:
    """With a 28.5 mm/s wheel quantum, direct 5 deg/s turns at 7; dithered, at 5 within 0.5."""
    rates = {}
    for turn_mode in ('direct', 'dither'):
        with VirtualRoomba(tmp_path / turn_mode, wheel_quantum_mm_s=28.5) as roomba:
            driver = connected(roomba, turn_mode=turn_mode)
            run_for(driver, 0.3, command=(0.1, math.radians(5)), period_s=0.005)
            start_time, start_heading = time.monotonic(), roomba.pose[2]
            run_for(driver, 2.0, command=(0.1, math.radians(5)), period_s=0.005)
            rates[turn_mode] = math.degrees(roomba.pose[2] - start_heading) / (
                time.monotonic() - start_time)
            driver.shutdown()
    assert rates['direct'] == pytest.approx(math.degrees(28.5 / 235), abs=0.3)
    assert rates['dither'] == pytest.approx(5.0, abs=0.5)


def test_watchdog_stops_the_wheels(robot: VirtualRoomba) -> None:
    """The wheels stop about cmd_timeout_s after the last command, without any new one."""
    driver = connected(robot, cmd_timeout_s=0.3)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))
    driver.command(0.1, 0.0)
    stopped_after = run_until(driver, lambda: robot.wheels == (0, 0))
    assert 0.25 <= stopped_after <= 0.5


class MutePort:
    """A port that takes every byte and never answers, recording what was written."""

    def __init__(self) -> None:
        self.written = bytearray()

    def read(self, size: int) -> bytes:
        return b''

    def write(self, data: bytes) -> None:
        self.written += data

    def close(self) -> None:
        pass


def test_no_motion_while_the_link_is_unknown() -> None:
    """To a robot that hears but never answers, commands send nothing but the stop."""
    ports = []

    def opener(port: str, baud: int) -> MutePort:
        ports.append(MutePort())
        return ports[-1]

    driver = RoombaDriver(DriverConfig(port='mute'), opener=opener)
    run_for(driver, 1.0, command=(0.2, 0.0))
    assert len(ports) == 2 and driver.link is LinkState.UNKNOWN
    handshake = bytes([128, 131, 145, 0, 0, 0, 0, 148, 14])
    for port in ports:
        assert bytes(port.written).startswith(handshake)
        assert bytes(port.written).count(145) == 1


def test_port_vanishing_is_detected_at_once(robot: VirtualRoomba) -> None:
    """A closed port shows as link down within a couple of polls and is reported."""
    driver = connected(robot)
    robot.close_port()
    detected = run_until(driver, lambda: driver.link is LinkState.DOWN)
    assert detected < 0.25
    assert 'read failed' in driver.reason
    assert any(e.warning and 'link lost' in e.text for e in driver.pop_events())


def test_silent_link_is_detected_within_a_second(robot: VirtualRoomba) -> None:
    """A port that stays open but goes quiet is declared down after link_timeout_s."""
    driver = connected(robot)
    robot.set_silent(True)
    detected = run_until(driver, lambda: driver.link is LinkState.DOWN)
    assert 0.45 <= detected < 1.0
    assert 'no valid data for 0.5 s' in driver.reason


def test_reopens_with_backoff_and_resumes_only_on_fresh_commands(robot: VirtualRoomba) -> None:
    """After the port comes back the link recovers, stays stopped, and drives on a new command."""
    driver = connected(robot, cmd_timeout_s=5.0)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))
    robot.close_port()
    run_until(driver, lambda: driver.link is LinkState.DOWN)
    run_for(driver, 0.8)
    attempts = driver.connections
    robot.reopen_port()
    run_until(driver, lambda: driver.link is LinkState.UP, timeout_s=3.0)
    assert driver.connections > attempts
    assert robot.mode == SAFE and robot.wheels == (0, 0)
    run_for(driver, 0.1)
    assert robot.wheels == (0, 0)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))


def test_backoff_doubles_up_to_the_limit(tmp_path: pathlib.Path) -> None:
    """With no port, attempts come at 0.25 s, then every 0.5 s: a port back is used in 0.5 s."""
    now = [0.0]
    attempts = []

    def opener(port: str, baud: int) -> None:
        attempts.append(now[0])
        raise FileNotFoundError(port)

    driver = RoombaDriver(DriverConfig(port=str(tmp_path / 'none')), opener=opener,
                          clock=lambda: now[0])
    while now[0] < 4.0:
        driver.step()
        now[0] = round(now[0] + 0.05, 2)
    assert [round(b - a, 2) for a, b in zip(attempts, attempts[1:])] == [0.25] + [0.5] * 7
    assert 'cannot open' in driver.reason
    assert [e.text for e in driver.pop_events()] == [f'{driver.reason}; retrying']


def test_garbage_and_cut_frames_are_survived(robot: VirtualRoomba) -> None:
    """Garbage and cut frames are counted, while good frames keep coming and the link stays up."""
    driver = connected(robot)
    before = driver.frames
    for _ in range(10):
        robot.inject_garbage(bytes([19, 34, 0, 255, 19]))
        robot.cut_next_frame()
        run_for(driver, 0.03)
    run_for(driver, 0.1)
    assert driver.link is LinkState.UP
    assert driver.frames - before >= 10
    assert driver.discarded_bytes >= 50


def test_the_wall_bump_stops_the_wheels_in_the_poll_that_reads_it(
        tmp_path: pathlib.Path) -> None:
    """Driving into the wall: the step that returns the first bumped frame sends the stop."""
    with VirtualRoomba(tmp_path / 'rfcomm0', wall_x_m=0.0) as roomba:
        roomba.set_pose(0.2, 0.0, math.pi)
        driver = connected(roomba)
        deadline = time.monotonic() + 3.0
        while True:
            assert time.monotonic() < deadline, 'no bump reported'
            driver.command(0.2, 0.0)
            if any(state.bumped for state in driver.step()):
                break
            assert roomba.wheels in ((0, 0), (200, 200))
            time.sleep(0.005)
        # No further step: the stop written by that one reaches the robot.
        wait_for_robot = time.monotonic() + 1.0
        while roomba.wheels != (0, 0):
            assert time.monotonic() < wait_for_robot, 'the stop was not sent with the bump'
            time.sleep(0.001)
        assert roomba.touching_wall and roomba.pose[0] == pytest.approx(0.17, abs=0.001)
        assert driver.sensors.bump_left and driver.sensors.bump_right
        run_until(driver, lambda: roomba.wheels == (-100, -100), command=(-0.1, 0.0))


def test_bump_stops_forward_motion_but_allows_backing_off(robot: VirtualRoomba) -> None:
    """In safe mode a bump stops the wheels; only a fresh reverse or turn command moves them."""
    driver = connected(robot)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))
    robot.world.bump_left = True
    run_until(driver, lambda: robot.wheels == (0, 0), command=(0.1, 0.0))
    run_for(driver, 0.1, command=(0.1, 0.0))
    assert robot.wheels == (0, 0)
    assert any('bumped' in e.text for e in driver.pop_events())
    run_until(driver, lambda: robot.wheels == (-100, -100), command=(-0.1, 0.0))


def test_cliff_stops_everything_and_safe_is_reentered_after(robot: VirtualRoomba) -> None:
    """A cliff stops all motion; once clear, a fresh command re-enters Safe and drives."""
    driver = connected(robot)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))
    robot.world.cliff_right = True
    run_until(driver, lambda: robot.mode == PASSIVE)
    run_for(driver, 0.1, command=(-0.1, 0.0))
    assert robot.wheels == (0, 0)
    robot.world.cliff_right = False
    run_until(driver, lambda: robot.wheels == (-100, -100), command=(-0.1, 0.0))
    assert robot.mode == SAFE


def test_full_mode_does_not_stop_on_bump(robot: VirtualRoomba) -> None:
    """In full mode the driver leaves bumps to the user (the watchdog still applies)."""
    driver = connected(robot, mode='full')
    robot.world.bump_right = True
    run_for(driver, 0.05)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))


def test_docked_in_safe_mode_stays_passive(robot: VirtualRoomba) -> None:
    """On the Home Base the robot drops to Passive and the driver does not fight it."""
    driver = connected(robot)
    robot.world.on_home_base = True
    run_until(driver, lambda: driver.sensors is not None and driver.sensors.on_home_base)
    run_for(driver, 0.3, command=(0.1, 0.0))
    assert robot.mode == PASSIVE
    assert robot.commands().count(b'\x83') == 1


def test_shutdown_stops_and_leaves_passive(robot: VirtualRoomba) -> None:
    """Shutdown sends stop, pause and Start: wheels stopped, stream paused, robot in Passive."""
    driver = connected(robot)
    run_until(driver, lambda: robot.wheels == (100, 100), command=(0.1, 0.0))
    driver.shutdown()
    time.sleep(0.05)
    assert robot.commands()[-3:] == [bytes([145, 0, 0, 0, 0]), bytes([150, 0]), b'\x80']
    assert robot.mode == PASSIVE and robot.wheels == (0, 0)
    assert driver.link is LinkState.DOWN


def test_wrong_baud_rate_never_brings_the_link_up(robot: VirtualRoomba) -> None:
    """At 57600 to a 115200 robot the link never comes up and the wheels never move."""
    driver = make_driver(robot, baud=57600)
    run_for(driver, 0.8, command=(0.2, 0.0))
    assert driver.link is not LinkState.UP and driver.frames == 0
    assert robot.commands() == [] and robot.wheels == (0, 0)


def test_a_port_in_use_is_refused(robot: VirtualRoomba) -> None:
    """A second driver on the same port cannot open it while the first holds it."""
    first = connected(robot)
    second = make_driver(robot)
    second.step()
    assert second.link is LinkState.DOWN
    assert 'exclusively lock' in second.reason
    assert first.link is LinkState.UP
