"""A serial relay between a driver and the virtual Roomba: the link, with its faults, tapped.

The driver opens the relay's pseudo-terminal and the relay passes the bytes both ways to the
virtual Roomba's port, so the link can fail as a Bluetooth link does and the traffic can be
watched:

- `drop(s)` makes the driver's port vanish for s seconds and come back as a new pty at the
  same path; `garbage(n)` sends n random bytes to the driver;
- `press_bumper(True)` sets both bumper bits of packet 7 in every stream frame sent to the
  driver until `press_bumper(False)`: something in the robot's way that the simulated room does
  not have. The driver and whatever listens to it see a bump as on the robot; the virtual
  Roomba's own motion is untouched, as a Roomba in Safe mode does not stop for its bumper;
- `frames` counts the stream frames passed to the driver, `first_bumped` is the Mark of the
  first one sent with the bumper pressed, and `drives` lists every Drive Direct the driver sent
  with the frames passed before it arrived, so a test can count the frames a driver took to
  stop.

Frames are recognised by the Open Interface's framing (header 19, length, packets, checksum)
and commands by their opcodes' sizes, from the virtual Roomba's tables; bytes that are neither
pass unchanged. Nothing here imports rclpy.
"""

from __future__ import annotations

import os
import pathlib
import select
import struct
import threading
import time
import tty
from typing import NamedTuple

import numpy as np

from dock_sim.virtual_roomba import COMMAND_SIZES, PACKETS, Mark

__all__ = ['Drive', 'SerialRelay']

STREAM_HEADER = 19
DRIVE_DIRECT = 145
BUMP_BITS = 0b11
"""Packet 7's bits of the bumper's right and left halves."""


class Drive(NamedTuple):
    """A Drive Direct the driver sent, as the relay saw it."""

    time_s: float
    """time.monotonic() when it reached the relay."""
    frames: int
    """Stream frames passed to the driver before it."""
    left_mm_s: int
    right_mm_s: int


class SerialRelay:
    """Bytes both ways between the virtual Roomba's port and a pty that a driver opens."""

    def __init__(self, robot_path: pathlib.Path, driver_path: pathlib.Path,
                 rng: np.random.Generator) -> None:
        self.robot_path, self.driver_path, self.rng = robot_path, driver_path, rng
        self._robot_fd: int | None = None
        self._master: int | None = None
        self._down_until = 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._from_robot = bytearray()
        self._from_driver = bytearray()
        self._pressed = False
        self._frames = 0
        self._first_bumped: Mark | None = None
        self._drives: list[Drive] = []

    def start(self) -> None:
        self._open_driver_side()
        self._thread.start()

    def drop(self, seconds: float) -> None:
        with self._lock:
            self._close_driver_side()
            self._down_until = time.monotonic() + seconds

    def garbage(self, n: int) -> None:
        with self._lock:
            if self._master is not None:
                os.write(self._master, self.rng.integers(0, 256, n, dtype=np.uint8).tobytes())

    def press_bumper(self, pressed: bool) -> None:
        """Press (True) or release the bumper in the frames the driver gets from now on."""
        with self._lock:
            self._pressed = pressed

    @property
    def frames(self) -> int:
        with self._lock:
            return self._frames

    @property
    def first_bumped(self) -> Mark | None:
        """When the first frame with the bumper pressed went to the driver; None: none yet."""
        with self._lock:
            return self._first_bumped

    @property
    def drives(self) -> list[Drive]:
        with self._lock:
            return list(self._drives)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        with self._lock:
            self._close_driver_side()
            self._close_robot_side()

    def _open_driver_side(self) -> None:
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        self._master, self._slave = master, slave
        tmp = self.driver_path.with_suffix('.new')
        tmp.unlink(missing_ok=True)
        tmp.symlink_to(os.ttyname(slave))
        os.replace(tmp, self.driver_path)

    def _close_driver_side(self) -> None:
        if self._master is not None:
            self.driver_path.unlink(missing_ok=True)
            os.close(self._master)
            os.close(self._slave)
            self._master = None

    def _close_robot_side(self) -> None:
        if self._robot_fd is not None:
            os.close(self._robot_fd)
            self._robot_fd = None

    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                if self._master is None and time.monotonic() >= self._down_until:
                    self._open_driver_side()
                if self._robot_fd is None and self.robot_path.exists():
                    try:
                        self._robot_fd = os.open(self.robot_path, os.O_RDWR | os.O_NOCTTY)
                        tty.setraw(self._robot_fd)
                    except OSError:
                        self._robot_fd = None
                fds = [fd for fd in (self._robot_fd, self._master) if fd is not None]
            if not fds:
                time.sleep(0.01)
                continue
            ready, _, _ = select.select(fds, [], [], 0.01)
            with self._lock:
                for fd in ready:
                    from_robot = fd == self._robot_fd
                    other = self._master if from_robot else self._robot_fd
                    try:
                        data = os.read(fd, 4096)
                    except OSError:
                        data = b''
                    if not data:
                        # The virtual Roomba went away (sim_node restarted): open it again.
                        if from_robot:
                            self._close_robot_side()
                        continue
                    data = self._to_driver(data) if from_robot else self._to_robot(data)
                    if data and other is not None:
                        try:
                            os.write(other, data)
                        except OSError:
                            pass

    def _to_driver(self, data: bytes) -> bytes:
        """The robot's bytes as the driver gets them: whole frames, the bumper as pressed.

        An incomplete frame at the end waits for the rest (the virtual Roomba writes a frame at
        once, so it seldom does); a candidate whose length or checksum is wrong was not a
        frame, and its first byte passes on as it came.
        """
        buffer, out = self._from_robot, bytearray()
        buffer += data
        while buffer:
            if buffer[0] != STREAM_HEADER:
                out.append(buffer.pop(0))
                continue
            if len(buffer) < 2 or len(buffer) < buffer[1] + 3:
                break
            end = buffer[1] + 3
            frame = bytearray(buffer[:end])
            if sum(frame) & 0xFF or not self._press(frame):
                out.append(buffer.pop(0))
                continue
            del buffer[:end]
            self._frames += 1
            if self._pressed and self._first_bumped is None:
                self._first_bumped = Mark(time.monotonic(), self._frames)
            out += frame
        return bytes(out)

    def _press(self, frame: bytearray) -> bool:
        """Set the bumper bits of a checked frame in place, if pressed; False: not a frame."""
        offset, end = 2, len(frame) - 1
        while offset < end:
            packet_id = frame[offset]
            if packet_id not in PACKETS:
                return False
            if packet_id == 7 and self._pressed:
                frame[offset + 1] |= BUMP_BITS
            offset += 1 + struct.calcsize(PACKETS[packet_id])
        if offset != end:
            return False
        frame[-1] = -sum(frame[:-1]) & 0xFF
        return True

    def _to_robot(self, data: bytes) -> bytes:
        """The driver's bytes, unchanged; each Drive Direct among them is recorded."""
        buffer = self._from_driver
        buffer += data
        while buffer:
            opcode = buffer[0]
            size = COMMAND_SIZES.get(opcode, 0)
            if size is None:
                if len(buffer) < 2:
                    break
                size = 1 + buffer[1]
            if len(buffer) < 1 + size:
                break
            if opcode == DRIVE_DIRECT:
                right, left = struct.unpack('>hh', bytes(buffer[1:5]))
                self._drives.append(Drive(time.monotonic(), self._frames, left, right))
            del buffer[:1 + size]
        return data
