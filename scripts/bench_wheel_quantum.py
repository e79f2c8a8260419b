"""The turn a Roomba actually makes for the learner's commands, with and without a wheel quantum.

The learner drives at 0.1 m/s turning +-5 deg/s for 1 s decisions, a difference of only
+-20.5 mm/s between the wheels, while the Roomba's wheel speed controller is reported to work
in steps of about 28.5 mm/s. This drives the virtual Roomba (over a real pty, through
roomba_driver's RoombaDriver stepped every 5 ms as driver_node does) with each command, for
the exact robot and for one with the quantum, with turn_mode 'direct' and 'dither', and
measures the turn rate and forward speed the robot's pose shows over 1 s windows.
Prints a table and writes results/bench/wheel_quantum.json.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import statistics
import tempfile
import time

from benchlib import table, write
from dock_sim.virtual_roomba import REPORTED_WHEEL_QUANTUM_MM_S, SAFE, VirtualRoomba
from dock_task.task import Control
from roomba_driver.driver import DriverConfig, LinkState, RoombaDriver

POLL_S = 0.005


def run(driver: RoombaDriver, duration_s: float, command: tuple[float, float]) -> None:
    """Step the driver every POLL_S for duration_s, commanding as the learner's 10 Hz ticks."""
    deadline = time.monotonic() + duration_s
    next_command = 0.0
    while time.monotonic() < deadline:
        if time.monotonic() >= next_command:
            driver.command(*command)
            next_command = time.monotonic() + 0.1
        driver.step()
        time.sleep(POLL_S)


def measure(quantum: float, turn_mode: str, command: tuple[float, float], windows: int,
            folder: pathlib.Path) -> dict:
    """Turn rate (deg/s) and speed (m/s) of the robot over `windows` 1 s windows."""
    with VirtualRoomba(folder / f'{quantum}-{turn_mode}-{command[1]:+.3f}',
                       wheel_quantum_mm_s=quantum) as robot:
        driver = RoombaDriver(DriverConfig(port=robot.port, turn_mode=turn_mode))
        deadline = time.monotonic() + 5.0
        while not (driver.link is LinkState.UP and robot.mode == SAFE):
            assert time.monotonic() < deadline, 'the driver did not connect'
            driver.step()
            time.sleep(POLL_S)
        run(driver, 0.5, command)
        rates, speeds = [], []
        for _ in range(windows):
            x0, y0, theta0 = robot.pose
            t0 = time.monotonic()
            run(driver, 1.0, command)
            x1, y1, theta1 = robot.pose
            dt = time.monotonic() - t0
            turn = math.atan2(math.sin(theta1 - theta0), math.cos(theta1 - theta0))
            rates.append(math.degrees(turn) / dt)
            speeds.append(math.hypot(x1 - x0, y1 - y0) / dt)
        driver.shutdown()
    return {'turn_deg_s_mean': statistics.fmean(rates), 'turn_deg_s_min': min(rates),
            'turn_deg_s_max': max(rates), 'speed_m_s_mean': statistics.fmean(speeds)}


def main() -> None:
    """Measure every combination and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--windows', type=int, default=5, help='1 s windows per case')
    args = parser.parse_args()
    control = Control()
    speed, turn = control.forward_speed_m_s, math.radians(control.turn_rate_deg_s)
    cases = [(0.0, 'direct'), (REPORTED_WHEEL_QUANTUM_MM_S, 'direct'),
             (REPORTED_WHEEL_QUANTUM_MM_S, 'dither')]
    rows, results = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for quantum, mode in cases:
            for sign in (1.0, -1.0):
                command = (speed, sign * turn)
                r = measure(quantum, mode, command, args.windows, pathlib.Path(tmp))
                r.update(quantum_mm_s=quantum, turn_mode=mode,
                         commanded_turn_deg_s=math.degrees(command[1]),
                         commanded_speed_m_s=speed)
                results.append(r)
                rows.append([quantum or 'off', mode, f'{math.degrees(command[1]):+.1f}',
                             f'{r["turn_deg_s_mean"]:+.2f}',
                             f'{r["turn_deg_s_min"]:+.2f} .. {r["turn_deg_s_max"]:+.2f}',
                             f'{r["speed_m_s_mean"]:.4f}'])
    print(table(f'Turn made for {speed} m/s and +-{control.turn_rate_deg_s} deg/s '
                f'({args.windows} windows of 1 s each)',
                ['quantum mm/s', 'turn_mode', 'commanded deg/s', 'made deg/s (mean)',
                 'made deg/s (1 s windows)', 'speed m/s'], rows))
    write('wheel_quantum', {'windows': args.windows, 'poll_s': POLL_S,
                                   'cases': results})


if __name__ == '__main__':
    main()
