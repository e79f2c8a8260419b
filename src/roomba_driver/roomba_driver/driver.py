"""The serial driver's logic, without ROS: link state, reconnection, safety, wheel commands.

`RoombaDriver.step()` is called periodically (every 5 ms in the node: three times per 15 ms
stream frame, so a stop for a hazard goes out a few ms after the frame reporting it; the OI's
"do not poll faster than 15 ms" is about asking for sensor data, not reading the stream it
sends). It opens the port when
there is none, reads the sensor stream, decides the link state and sends the wheel command the
safety rules allow. The rules:

- a command that is not finite or asks more than a Roomba can do is refused: it counts as no
  command (the last valid one times out as usual);
- no motion command unless the link is up (a valid frame arrived within `link_timeout_s`);
- wheels stopped once no command came for `cmd_timeout_s` (the OI has no watchdog of its own);
- after the link comes back, or after a hazard, only a command newer than that event drives;
- in safe mode, no motion while a cliff or wheel drop is seen, and no forward motion while a
  bumper is pressed (backing off and turning stay allowed);
- on shutdown the wheels are stopped, the stream paused and the robot put in Passive.

With `turn_mode='dither'` the wheel speeds sent alternate, frame by frame, between the steps a
wheel controller working in `wheel_quantum_mm_s` steps can make, so that their mean is the
commanded speed (see `kinematics.WheelDither`).
"""

from __future__ import annotations

import dataclasses
import enum
import time
from typing import Any, Callable, NamedTuple

import serial

from roomba_driver import oi
from roomba_driver.kinematics import (check_command, Refusal, twist_to_wheels, WheelDither,
                                      WHEEL_QUANTUM_MM_S, WheelSpeeds)

STREAM_IDS = (7, 9, 10, 11, 12, 21, 22, 23, 25, 26, 34, 35, 43, 44)
"""The packets streamed from the robot: hazards, battery, docking, mode, encoders."""

STOPPED = WheelSpeeds(0, 0)
FRAME_BYTES = 3 + oi.StreamParser(STREAM_IDS).body_size
"""Bytes of one stream frame: header, length, the packets with their ids, checksum."""
USABLE_BAUDS = tuple(b for b in sorted(oi.BAUD_CODES) if FRAME_BYTES * 10 / b < oi.STREAM_PERIOD_S)
"""The OI rates at which a frame (10 bits a byte, 8N1) fits in the 15 ms stream period."""
MODE_RETRY_S = 0.2
MODES = ('safe', 'full')
TURN_MODES = ('direct', 'dither')


@dataclasses.dataclass(frozen=True)
class DriverConfig:
    """Settings of the driver, read once from the node's parameters."""

    port: str = '/dev/rfcomm0'
    """Serial device of the robot (an RFCOMM tty for Bluetooth)."""
    baud: int = 115200
    """Serial rate: 115200 for the Roomba 600 / Create 2, 57600 for older models."""
    mode: str = 'safe'
    """OI mode to drive in: 'safe' (the robot's and the driver's hazard stops) or 'full'."""
    cmd_timeout_s: float = 0.5
    """Stop the wheels when no command came for this long."""
    link_timeout_s: float = 0.5
    """Declare the link lost when no valid sensor frame came for this long."""
    reconnect_min_s: float = 0.25
    """First wait before reopening a lost port; it doubles on each failure."""
    reconnect_max_s: float = 0.5
    """Longest wait between reopening attempts. The robot runs its last wheel command until
    the driver reaches it again (the OI has no watchdog), so a link back is used within this."""
    turn_mode: str = 'direct'
    """'direct': send each command's wheel speeds; 'dither': alternate them between the
    wheel controller's speed steps so their mean is right (for a robot that quantises)."""
    wheel_quantum_mm_s: float = WHEEL_QUANTUM_MM_S
    """The wheel controller's speed step, for turn_mode 'dither'."""

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be 'safe' or 'full', not {self.mode!r}")
        if self.turn_mode not in TURN_MODES:
            raise ValueError(f"turn_mode must be 'direct' or 'dither', not {self.turn_mode!r}")
        if self.baud not in USABLE_BAUDS:
            raise ValueError(f'baud {self.baud} is not an OI rate at which the stream fits '
                             f'{list(USABLE_BAUDS)}')
        for name in ('cmd_timeout_s', 'link_timeout_s', 'reconnect_min_s', 'reconnect_max_s',
                     'wheel_quantum_mm_s'):
            if not getattr(self, name) > 0.0:
                raise ValueError(f'{name} must be positive')


class Event(NamedTuple):
    """Something the log should tell: a link change or a safety stop."""

    warning: bool
    text: str


class LinkState(enum.Enum):
    """What the driver knows about the serial link."""

    DOWN = 'down'
    """No port open; reopening with backoff."""
    UNKNOWN = 'unknown'
    """Port open, no valid frame yet: nothing but stops is sent."""
    UP = 'up'
    """Valid frames are arriving."""


def open_serial(port: str, baud: int) -> Any:
    """Open the port 8N1, non-blocking reads, bounded writes, exclusive to this process."""
    return serial.Serial(port, baud, timeout=0, write_timeout=0.2, exclusive=True)


class RoombaDriver:
    """The driver's state machine; `opener` and `clock` are injectable for tests."""

    def __init__(self, config: DriverConfig,
                 opener: Callable[[str, int], Any] = open_serial,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.config = config
        self._opener = opener
        self._clock = clock
        self.link = LinkState.DOWN
        self.sensors: oi.SensorState | None = None
        self.reason = 'not opened yet'
        self.connections = 0
        self.frames = 0
        self.bad_checksums = 0
        self.discarded_bytes = 0
        self._events: list[Event] = []
        self._serial: Any = None
        self._parser = oi.StreamParser(STREAM_IDS)
        self._next_attempt = clock()
        self._backoff_s = config.reconnect_min_s
        self._opened_at = 0.0
        self._last_frame = 0.0
        self._up_since = 0.0
        self._hazard_since = float('-inf')
        self._cmd: WheelSpeeds | None = None
        self._cmd_forward = False
        self._cmd_time = float('-inf')
        self._sent: WheelSpeeds | None = None
        self._mode_sent_at = float('-inf')
        self._mode_command = oi.safe() if config.mode == 'safe' else oi.full()
        self._dither = (WheelDither(config.wheel_quantum_mm_s)
                        if config.turn_mode == 'dither' else None)
        self._dithered: WheelSpeeds | None = None
        self.refused: dict[str, int] = {}
        """Refused commands so far, by kind."""

    def command(self, linear_m_s: float, angular_rad_s: float) -> Refusal | None:
        """Take a velocity command (REP-103), stamped now; return why it was refused, if it was.

        A refused command counts as no command: it neither moves the robot nor keeps an
        earlier command alive.
        """
        refusal = check_command(linear_m_s, angular_rad_s)
        if refusal is not None:
            self.refused[refusal.kind] = self.refused.get(refusal.kind, 0) + 1
            return refusal
        self._cmd = twist_to_wheels(linear_m_s, angular_rad_s)
        self._cmd_forward = linear_m_s > 0.0
        self._cmd_time = self._clock()
        return None

    def command_age_s(self) -> float | None:
        """Seconds since the last command, None before the first."""
        return None if self._cmd is None else self._clock() - self._cmd_time

    @property
    def wheels(self) -> WheelSpeeds | None:
        """The wheel speeds last sent, None when unknown (no link)."""
        return self._sent

    def pop_events(self) -> list[Event]:
        """Link and safety events since the last call, for the log."""
        events, self._events = self._events, []
        return events

    def step(self) -> list[oi.SensorState]:
        """Service the link once; return the sensor frames that arrived, oldest first."""
        now = self._clock()
        if self._serial is None:
            if now < self._next_attempt or not self._connect(now):
                return []
        try:
            data = self._serial.read(4096)
        except (serial.SerialException, OSError) as error:
            self._lose(now, f'read failed: {error}')
            return []
        states = [oi.SensorState.from_packets(p) for p in self._parser.feed(data)]
        self._count_parser()
        for state in states:
            self._note_hazards(state, now)
            self.sensors = state
        if states:
            self._last_frame = now
            if self.link is not LinkState.UP:
                self.link, self._up_since = LinkState.UP, now
                self._backoff_s = self.config.reconnect_min_s
                self._events.append(Event(False, f'link up on {self.config.port}'))
        elif now - max(self._last_frame, self._opened_at) > self.config.link_timeout_s:
            self._lose(now, f'no valid data for {self.config.link_timeout_s} s')
            return states
        self._drive(now, bool(states))
        return states

    def shutdown(self) -> None:
        """Stop the wheels, pause the stream, put the robot in Passive and close the port."""
        if self._serial is None:
            return
        self._send(oi.drive_direct(0, 0) + oi.pause_resume(False) + oi.start())
        if self._serial is not None:
            try:
                self._serial.flush()
            except (serial.SerialException, OSError):
                pass
            self._close()
        self.link, self.reason = LinkState.DOWN, 'shut down'

    def _connect(self, now: float) -> bool:
        try:
            self._serial = self._opener(self.config.port, self.config.baud)
        except (serial.SerialException, OSError, ValueError) as error:
            reason = f'cannot open {self.config.port}: {error}'
            if reason != self.reason:
                self._events.append(Event(True, f'{reason}; retrying'))
            self._retry_later(now, reason)
            return False
        self._parser = oi.StreamParser(STREAM_IDS)
        self._opened_at = now
        self.link = LinkState.UNKNOWN
        self.connections += 1
        self._sent = None
        handshake = (oi.start() + self._mode_command + oi.drive_direct(0, 0)
                     + oi.stream(STREAM_IDS))
        if not self._send(handshake):
            return False
        self._sent = STOPPED
        return True

    def _drive(self, now: float, new_frame: bool) -> None:
        wanted = self._allowed_wheels(now)
        passive = self.sensors is not None and self.sensors.oi_mode == oi.OIMode.PASSIVE
        docked_in_safe = (self.config.mode == 'safe' and self.sensors is not None
                          and self.sensors.on_home_base)
        if (wanted != STOPPED and passive and not docked_in_safe
                and now - self._mode_sent_at > MODE_RETRY_S):
            self._mode_sent_at = now
            self._sent = None
            if not self._send(self._mode_command):
                return
        if self._dither is not None:
            # One dither step per stream frame: the robot's own 15 ms cycle.
            if wanted == STOPPED:
                self._dither.reset()
                self._dithered = None
            else:
                if new_frame or self._dithered is None:
                    self._dithered = self._dither.next(wanted)
                wanted = self._dithered
        if wanted != self._sent and self._send(oi.drive_direct(wanted.right_mm_s,
                                                                wanted.left_mm_s)):
            self._sent = wanted

    def _allowed_wheels(self, now: float) -> WheelSpeeds:
        if self._cmd is None or self.link is not LinkState.UP:
            return STOPPED
        if self._cmd_time <= self._up_since or self._cmd_time <= self._hazard_since:
            return STOPPED
        if now - self._cmd_time > self.config.cmd_timeout_s:
            return STOPPED
        s = self.sensors
        if self.config.mode == 'safe' and s is not None:
            if s.cliff or s.wheel_dropped or (s.bumped and self._cmd_forward):
                return STOPPED
        return self._cmd

    def _note_hazards(self, state: oi.SensorState, now: float) -> None:
        if self.config.mode != 'safe':
            return
        before = self.sensors
        for name in ('bumped', 'cliff', 'wheel_dropped'):
            if getattr(state, name) and (before is None or not getattr(before, name)):
                self._hazard_since = now
                self._events.append(Event(True, f'{name.replace("_", " ")}: wheels stopped'))

    def _send(self, data: bytes) -> bool:
        try:
            self._serial.write(data)
        except (serial.SerialException, OSError) as error:
            self._lose(self._clock(), f'write failed: {error}')
            return False
        return True

    def _lose(self, now: float, reason: str) -> None:
        self._close()
        self._sent = None
        self.sensors = None
        self._events.append(Event(True, f'link lost ({reason})'))
        self._retry_later(now, reason)

    def _retry_later(self, now: float, reason: str) -> None:
        self.link, self.reason = LinkState.DOWN, reason
        self._next_attempt = now + self._backoff_s
        self._backoff_s = min(2.0 * self._backoff_s, self.config.reconnect_max_s)

    def _close(self) -> None:
        if self._serial is None:
            return
        try:
            self._serial.close()
        except (serial.SerialException, OSError):
            pass
        self._serial = None

    def _count_parser(self) -> None:
        self.frames += self._parser.frames
        self.bad_checksums += self._parser.bad_checksums
        self.discarded_bytes += self._parser.discarded_bytes
        self._parser.frames = self._parser.bad_checksums = self._parser.discarded_bytes = 0
