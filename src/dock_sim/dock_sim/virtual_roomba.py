"""A virtual Roomba on a pseudo-terminal, speaking the Open Interface subset a driver uses.

It opens a pty and answers on the slave side exactly as a Roomba 600 / Create 2 would on its
serial port: it accepts Start, Baud, Safe, Full, Drive, Drive Direct, Stop, Seek Dock, Sensors,
Query List, Stream and Pause/Resume, keeps an OI mode, integrates the wheel speeds into a pose,
and sends the requested sensor packets every 15 ms. In Safe mode a cliff, a wheel drop or the
Home Base stops the wheels and drops it to Passive, as the real robot does. Faults a Bluetooth
link shows can be injected: garbage bytes, a cut frame, a silent link, the port vanishing.

Two options, both off by default, make it more like a robot in a room: `wall_x_m`, a wall
along the plane x = wall_x_m that the round body (radius `body_radius_m`) cannot cross, whose
touch presses the bumper (the bits of packet 7, as the real bumper does; the robot does not
stop for it by itself); and `wheel_quantum_mm_s`, a wheel speed controller that only makes
multiples of that step (the Roomba's is reported to work in steps of about 28.5 mm/s), so a
commanded speed is rounded to the nearest step before it moves the robot.

Like the real robot it has no command watchdog: the last drive command persists, even while
the link is down. It is written from the spec independently of roomba_driver's codec, so the
two check each other. Nothing here imports rclpy.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import pathlib
import queue
import select
import signal
import struct
import termios
import threading
import time
import tty
from typing import Callable, NamedTuple

from dock_task.robot import ROBOT

WHEELBASE_MM = 235.0
METRES_PER_COUNT = math.pi * 0.072 / 508.8
PERIOD_S = 0.015

OFF, PASSIVE, SAFE, FULL = 0, 1, 2, 3

# Packet id -> struct format (the subset of the spec this robot reports).
PACKETS = {7: 'B', 9: 'B', 10: 'B', 11: 'B', 12: 'B', 19: '>h', 20: '>h', 21: 'B', 22: '>H',
           23: '>h', 25: '>H', 26: '>H', 34: 'B', 35: 'B', 43: '>h', 44: '>h'}

# Opcode -> data bytes that follow it; None means `n` then n packet ids.
COMMAND_SIZES = {128: 0, 129: 1, 130: 0, 131: 0, 132: 0, 137: 4, 142: 1, 143: 0, 145: 4,
                 148: None, 149: None, 150: 1, 173: 0}

BAUD_RATES = {0: 300, 1: 600, 2: 1200, 3: 2400, 4: 4800, 5: 9600, 6: 14400, 7: 19200,
              8: 28800, 9: 38400, 10: 57600, 11: 115200}
TERMIOS_SPEEDS = {getattr(termios, f'B{rate}'): rate for rate in BAUD_RATES.values()
                  if hasattr(termios, f'B{rate}')}

REPORTED_WHEEL_QUANTUM_MM_S = 28.5
"""The step the Roomba's wheel speed controller is reported to work in."""
CONTACT_M = 0.001
"""How close the body must be to the wall to touch it (press the bumper)."""
BUMP_CENTRE_RAD = math.radians(10.0)
"""A touch this close to straight ahead presses both halves of the bumper."""


class Mark(NamedTuple):
    """A moment on the robot: its clock, and how many stream frames it had sent by then."""

    time_s: float
    """time.monotonic() of the moment."""
    frames: int
    """Stream frames sent up to and including that moment."""


@dataclasses.dataclass
class World:
    """What the robot's sensors see; tests and the simulator set it."""

    bump_left: bool = False
    bump_right: bool = False
    wheel_drop_left: bool = False
    wheel_drop_right: bool = False
    cliff_left: bool = False
    cliff_front_left: bool = False
    cliff_front_right: bool = False
    cliff_right: bool = False
    on_home_base: bool = False


class VirtualRoomba:
    """The robot behind a pty; `port` is the path a driver opens with pyserial.

    With `link_path` the port is a symlink at that path (like /dev/rfcomm0), which vanishes
    with `close_port()` and comes back, pointing at a new pty, with `reopen_port()`.
    With `wall_x_m` the robot lives at x > wall_x_m behind a solid wall (in the docking world,
    the square's wall is x = 0); with `wheel_quantum_mm_s` (0: off) each wheel's speed is the
    nearest multiple of it.
    """

    def __init__(self, link_path: str | pathlib.Path | None = None, baud: int = 115200,
                 period_s: float = PERIOD_S, *, wall_x_m: float | None = None,
                 body_radius_m: float = ROBOT.body_radius_m,
                 wheel_quantum_mm_s: float = 0.0) -> None:
        if not wheel_quantum_mm_s >= 0.0:
            raise ValueError(f'wheel_quantum_mm_s must be >= 0, not {wheel_quantum_mm_s}')
        self.link_path = pathlib.Path(link_path) if link_path is not None else None
        self.period_s = period_s
        self.wall_x_m = wall_x_m
        self.body_radius_m = body_radius_m
        self.wheel_quantum_mm_s = wheel_quantum_mm_s
        self.world = World()
        self._integrated_at = time.monotonic()
        self._frames = 0
        self._wheels_changed = Mark(self._integrated_at, 0)
        self._bump_reported: Mark | None = None
        self._lock = threading.Lock()
        self._baud = baud
        self._mode = OFF
        self._wheels = (0, 0)
        self._pose = (0.0, 0.0, 0.0)
        self._counts = [0.0, 0.0]
        self._distance_mm = 0.0
        self._angle_deg = 0.0
        self._charge_mah = 2500.0
        self._stream_ids: list[int] = []
        self._paused = False
        self._commands: list[bytes] = []
        self._pending_out = bytearray()
        self._cut_next = False
        self._silent = False
        self._inbox = bytearray()
        self._master: int | None = None
        self._slave: int | None = None
        self._slave_name = ''
        self._calls: queue.Queue = queue.Queue()
        self._wake_r, self._wake_w = os.pipe()
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._run, name='virtual_roomba', daemon=True)
        self._open_pty()
        self._thread.start()

    # -- the port ------------------------------------------------------------------------

    @property
    def port(self) -> str:
        """The device path a driver opens."""
        return str(self.link_path) if self.link_path is not None else self._slave_name

    def close_port(self) -> None:
        """Make the port vanish, as a dropped Bluetooth link does; the robot drives on."""
        self._call(self._close_pty)

    def reopen_port(self) -> None:
        """Bring the port back on a fresh pty."""
        self._call(self._open_pty)

    def close(self) -> None:
        """Stop the robot's thread and release the pty."""
        if self._stopping.is_set():
            return
        self._stopping.set()
        os.write(self._wake_w, b'x')
        self._thread.join(timeout=2.0)
        self._close_pty()
        os.close(self._wake_r)
        os.close(self._wake_w)

    def __enter__(self) -> VirtualRoomba:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- faults --------------------------------------------------------------------------

    def inject_garbage(self, data: bytes) -> None:
        """Send these bytes before the next frame."""
        with self._lock:
            self._pending_out += data

    def cut_next_frame(self) -> None:
        """Send only the first half of the next stream frame."""
        with self._lock:
            self._cut_next = True

    def set_silent(self, silent: bool) -> None:
        """Drop every byte in both directions while silent; the port stays open."""
        with self._lock:
            self._silent = silent

    # -- what a test or the simulator observes -------------------------------------------

    @property
    def mode(self) -> int:
        """The OI mode: 0 Off, 1 Passive, 2 Safe, 3 Full."""
        with self._lock:
            return self._mode

    @property
    def wheels(self) -> tuple[int, int]:
        """The commanded (left, right) wheel velocities in mm/s."""
        with self._lock:
            return self._wheels

    @property
    def actual_wheels(self) -> tuple[float, float]:
        """The (left, right) wheel speeds made, mm/s: the commanded ones, quantised if asked."""
        with self._lock:
            return self._made(self._wheels)

    @property
    def wheels_changed(self) -> Mark:
        """When the commanded wheel speeds last changed."""
        with self._lock:
            return self._wheels_changed

    @property
    def touching_wall(self) -> bool:
        """The body touches the wall (always False without one)."""
        with self._lock:
            return self._touching()

    @property
    def bump_reported(self) -> Mark | None:
        """When the first stream frame carrying the present bump was sent; None: no bump.

        A stop with `wheels_changed.frames == bump_reported.frames` came before the next frame.
        """
        with self._lock:
            return self._bump_reported

    @property
    def pose(self) -> tuple[float, float, float]:
        """The integrated pose (x m, y m, heading rad, counter-clockwise positive)."""
        with self._lock:
            return self._pose

    def set_pose(self, x_m: float, y_m: float, theta_rad: float) -> None:
        """Place the robot (a simulator's reset); encoders keep counting from where they are."""
        with self._lock:
            self._pose = (x_m, y_m, theta_rad)
            self._keep_out_of_the_wall()

    @property
    def streaming(self) -> list[int]:
        """The packet ids being streamed (empty when no stream)."""
        with self._lock:
            return list(self._stream_ids)

    def commands(self) -> list[bytes]:
        """Every command received so far, one bytes object (opcode and data) each."""
        with self._lock:
            return list(self._commands)

    # -- internals -----------------------------------------------------------------------

    def _call(self, fn: Callable[[], None]) -> None:
        done = threading.Event()
        self._calls.put((fn, done))
        os.write(self._wake_w, b'x')
        if not done.wait(timeout=2.0):
            raise TimeoutError('the virtual Roomba thread did not answer')

    def _open_pty(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)
        attrs = termios.tcgetattr(slave)
        speed = getattr(termios, f'B{self._baud}')
        attrs[4] = attrs[5] = speed
        termios.tcsetattr(slave, termios.TCSANOW, attrs)
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self._slave_name = os.ttyname(slave)
        if self.link_path is not None:
            tmp = self.link_path.with_name(self.link_path.name + '.new')
            tmp.unlink(missing_ok=True)
            tmp.symlink_to(self._slave_name)
            tmp.replace(self.link_path)

    def _close_pty(self) -> None:
        if self.link_path is not None:
            self.link_path.unlink(missing_ok=True)
        for fd in (self._master, self._slave):
            if fd is not None:
                os.close(fd)
        self._master = self._slave = None

    def _line_speed(self) -> int | None:
        if self._slave is None:
            return None
        return TERMIOS_SPEEDS.get(termios.tcgetattr(self._slave)[5])

    def _run(self) -> None:
        next_tick = time.monotonic() + self.period_s
        while not self._stopping.is_set():
            fds = [self._wake_r] + ([self._master] if self._master is not None else [])
            ready, _, _ = select.select(fds, [], [], max(0.0, next_tick - time.monotonic()))
            if self._wake_r in ready:
                os.read(self._wake_r, 64)
                self._serve_calls()
            if self._master is not None and self._master in ready:
                self._receive()
            now = time.monotonic()
            if now >= next_tick:
                self._tick(now)
                next_tick = max(next_tick + self.period_s, now)

    def _serve_calls(self) -> None:
        while True:
            try:
                fn, done = self._calls.get_nowait()
            except queue.Empty:
                return
            fn()
            done.set()

    def _receive(self) -> None:
        try:
            data = os.read(self._master, 4096)
        except (BlockingIOError, OSError):
            return
        with self._lock:
            if self._silent or self._line_speed() != self._baud:
                return
            self._inbox += data
            self._parse_commands()

    def _parse_commands(self) -> None:
        while self._inbox:
            opcode = self._inbox[0]
            if opcode not in COMMAND_SIZES:
                del self._inbox[0]
                continue
            size = COMMAND_SIZES[opcode]
            if size is None:
                if len(self._inbox) < 2:
                    return
                size = 1 + self._inbox[1]
            if len(self._inbox) < 1 + size:
                return
            command = bytes(self._inbox[:1 + size])
            del self._inbox[:1 + size]
            self._commands.append(command)
            self._execute(command[0], command[1:])

    def _execute(self, opcode: int, data: bytes) -> None:
        if opcode == 128:
            self._mode = PASSIVE
            self._set_wheels((0, 0))
        elif self._mode == OFF:
            return
        elif opcode == 129:
            self._baud = BAUD_RATES.get(data[0], self._baud)
        elif opcode in (130, 131):
            self._mode = SAFE
        elif opcode == 132:
            self._mode = FULL
        elif opcode == 173:
            self._mode, self._stream_ids = OFF, []
            self._set_wheels((0, 0))
        elif opcode == 143:
            self._mode = PASSIVE
            self._set_wheels((0, 0))
        elif opcode == 137 and self._mode in (SAFE, FULL):
            velocity, radius = struct.unpack('>hH', data)
            self._set_wheels(_drive_wheels(velocity, radius))
        elif opcode == 145 and self._mode in (SAFE, FULL):
            right, left = struct.unpack('>hh', data)
            self._set_wheels((left, right))
        elif opcode == 142:
            self._pending_out += self._packet_bytes(data[0])
        elif opcode == 149:
            for packet_id in data[1:]:
                self._pending_out += self._packet_bytes(packet_id)
        elif opcode == 148:
            self._stream_ids = [i for i in data[1:] if i in PACKETS]
            self._paused = False
        elif opcode == 150:
            self._paused = data[0] == 0

    def _tick(self, now: float) -> None:
        with self._lock:
            self._apply_safety()
            self._advance(now)
            out = bytes(self._pending_out)
            self._pending_out.clear()
            streaming = self._stream_ids and not self._paused
            if streaming:
                frame = self._frame()
                if self._cut_next:
                    frame, self._cut_next = frame[:len(frame) // 2], False
                out += frame
            if self._silent or self._line_speed() != self._baud:
                return
            self._frames += bool(streaming)
            if not self._bump_bits():
                self._bump_reported = None
            elif streaming and 7 in self._stream_ids and self._bump_reported is None:
                self._bump_reported = Mark(now, self._frames)
        if out and self._master is not None:
            try:
                os.write(self._master, out)
            except (BlockingIOError, OSError):
                pass

    def _apply_safety(self) -> None:
        w = self.world
        hazard = (w.wheel_drop_left or w.wheel_drop_right or w.cliff_left or w.cliff_front_left
                  or w.cliff_front_right or w.cliff_right or w.on_home_base)
        if self._mode == SAFE and hazard:
            self._mode = PASSIVE
            self._set_wheels((0, 0))

    def _set_wheels(self, wheels: tuple[int, int]) -> None:
        if wheels != self._wheels:
            now = time.monotonic()
            # Motion up to now was at the old speeds: a command between two ticks counts from
            # when it arrived, so speeds that change every tick average correctly.
            self._advance(now)
            self._wheels = wheels
            self._wheels_changed = Mark(now, self._frames)

    def _advance(self, now: float) -> None:
        self._integrate(now - self._integrated_at)
        self._integrated_at = now

    def _made(self, wheels: tuple[int, int]) -> tuple[float, float]:
        q = self.wheel_quantum_mm_s
        if q == 0.0:
            return float(wheels[0]), float(wheels[1])
        return q * round(wheels[0] / q), q * round(wheels[1] / q)

    def _touching(self) -> bool:
        return (self.wall_x_m is not None
                and self._pose[0] <= self.wall_x_m + self.body_radius_m + CONTACT_M)

    def _keep_out_of_the_wall(self) -> None:
        x, y, theta = self._pose
        if self.wall_x_m is not None and x < self.wall_x_m + self.body_radius_m:
            self._pose = (self.wall_x_m + self.body_radius_m, y, theta)

    def _wall_bumps(self) -> tuple[bool, bool]:
        """(left, right) halves of the bumper the wall presses: it covers the front half."""
        if not self._touching():
            return False, False
        # Bearing of the contact point (straight towards -x) from the heading.
        bearing = math.atan2(math.sin(math.pi - self._pose[2]), math.cos(math.pi - self._pose[2]))
        if abs(bearing) > math.pi / 2:
            return False, False
        return bearing >= -BUMP_CENTRE_RAD, bearing <= BUMP_CENTRE_RAD

    def _integrate(self, dt: float) -> None:
        left, right = self._made(self._wheels)
        d_left, d_right = left * dt / 1000.0, right * dt / 1000.0
        d_centre, d_theta = (d_left + d_right) / 2.0, (d_right - d_left) * 1000.0 / WHEELBASE_MM
        x, y, theta = self._pose
        mid = theta + d_theta / 2.0
        self._pose = (x + d_centre * math.cos(mid), y + d_centre * math.sin(mid),
                      math.atan2(math.sin(theta + d_theta), math.cos(theta + d_theta)))
        # The wall stops the body; the wheels slip on, and the encoders count their turning.
        self._keep_out_of_the_wall()
        self._counts[0] += d_left / METRES_PER_COUNT
        self._counts[1] += d_right / METRES_PER_COUNT
        self._distance_mm += d_centre * 1000.0
        self._angle_deg += math.degrees(d_theta)
        charging = self.world.on_home_base and self._mode == PASSIVE
        current_ma = 1500.0 if charging else -(150.0 + 0.6 * (abs(left) + abs(right)))
        self._charge_mah = min(3000.0, max(0.0, self._charge_mah + current_ma * dt / 3600.0))

    def _bump_bits(self) -> int:
        wall_left, wall_right = self._wall_bumps()
        return (self.world.bump_right or wall_right) | (self.world.bump_left or wall_left) << 1

    def _frame(self) -> bytes:
        body = bytearray()
        for packet_id in self._stream_ids:
            body.append(packet_id)
            body += self._packet_bytes(packet_id)
        frame = bytearray([19, len(body)]) + body
        frame.append(-sum(frame) & 0xFF)
        return bytes(frame)

    def _packet_bytes(self, packet_id: int) -> bytes:
        if packet_id not in PACKETS:
            return b''
        return struct.pack(PACKETS[packet_id], self._packet_value(packet_id))

    def _packet_value(self, packet_id: int) -> int:
        w = self.world
        charging = w.on_home_base and self._mode == PASSIVE
        if packet_id == 7:
            return self._bump_bits() | w.wheel_drop_right << 2 | w.wheel_drop_left << 3
        if packet_id in (9, 10, 11, 12):
            return int((w.cliff_left, w.cliff_front_left, w.cliff_front_right,
                        w.cliff_right)[packet_id - 9])
        if packet_id == 19:
            value = int(self._distance_mm)
            self._distance_mm -= value
            return _clamp16(value)
        if packet_id == 20:
            value = int(self._angle_deg)
            self._angle_deg -= value
            return _clamp16(value)
        if packet_id == 21:
            return 2 if charging else 0
        if packet_id == 22:
            return 16000 if charging else 14800
        if packet_id == 23:
            return 1500 if charging else -(150 + int(0.6 * sum(map(abs, self._wheels))))
        if packet_id == 25:
            return int(self._charge_mah)
        if packet_id == 26:
            return 3000
        if packet_id == 34:
            return 2 if w.on_home_base else 0
        if packet_id == 35:
            return self._mode
        if packet_id in (43, 44):
            counts = int(math.floor(self._counts[packet_id - 43])) & 0xFFFF
            return counts - 0x10000 if counts >= 0x8000 else counts
        return 0


def _clamp16(value: int) -> int:
    return max(-32768, min(32767, value))


def _drive_wheels(velocity: int, radius_raw: int) -> tuple[int, int]:
    """(left, right) mm/s for a Drive command, radius positive to the left."""
    if radius_raw in (0x8000, 0x7FFF):
        return (velocity, velocity)
    radius = radius_raw - 0x10000 if radius_raw >= 0x8000 else radius_raw
    if radius == -1:
        return (velocity, -velocity)
    if radius == 1:
        return (-velocity, velocity)
    half = WHEELBASE_MM / 2.0
    return (int(round(velocity * (radius - half) / radius)),
            int(round(velocity * (radius + half) / radius)))


def main(argv: list[str] | None = None) -> None:
    """Run a virtual Roomba until Ctrl-C, printing the port to open."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--link', help='also expose the port as a symlink at this path')
    parser.add_argument('--baud', type=int, default=115200,
                        choices=sorted(TERMIOS_SPEEDS.values()))
    parser.add_argument('--wall-x', type=float, metavar='M',
                        help='a solid wall along x = M (the robot lives at larger x)')
    parser.add_argument('--wheel-quantum', type=float, default=0.0, metavar='MM_S',
                        help='make wheel speeds in steps of MM_S (the Roomba is reported to '
                        f'use {REPORTED_WHEEL_QUANTUM_MM_S}; default 0: exact)')
    args = parser.parse_args(argv)
    # A process started in the background by a non-interactive shell inherits SIGINT ignored,
    # and Python then leaves it ignored: take Ctrl-C back, it is how this tool is stopped.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    robot = VirtualRoomba(args.link, baud=args.baud, wall_x_m=args.wall_x,
                          wheel_quantum_mm_s=args.wheel_quantum)
    print(f'virtual Roomba on {robot.port}', flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        robot.close()


if __name__ == '__main__':
    main()
