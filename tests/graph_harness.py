"""Run parts of the node graph as real processes and watch them over DDS.

A `Graph` owns a ROS domain of its own (so concurrent graphs never hear each other), starts
executables from `install/<pkg>/lib/<pkg>/` the way `ros2 run` would, and carries a probe node
in the test process that waits for topics, collects messages and publishes. `close()` always
stops and reaps every process it started, with its children: SIGINT first (the clean shutdown a
user's Ctrl-C gives), then SIGTERM, then SIGKILL.
"""

from __future__ import annotations

import itertools
import os
import pathlib
import signal
import subprocess
import sys
import time
from typing import Any, Callable, Iterable, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'

# Fast DDS derives its ports from the domain id; 1..101 stays below Linux's ephemeral ports.
_DOMAIN_IDS = itertools.cycle(
    [1 + (os.getpid() + i) % 101 for i in range(101)])


class GraphError(RuntimeError):
    """A graph did not do what the test waited for; the message carries the process logs."""


def executable(package: str, name: str) -> pathlib.Path:
    """Return the installed path of an executable, as `ros2 run package name` finds it."""
    path = INSTALL / package / 'lib' / package / name
    if not path.is_file():
        raise GraphError(f'{path} does not exist: run `make setup` to build the workspace')
    return path


class Process:
    """One process of the graph, in its own process group, logging to a file."""

    def __init__(self, name: str, argv: Sequence[str], env: dict[str, str],
                 log_path: pathlib.Path) -> None:
        self.name = name
        self.argv = list(argv)
        self.log_path = log_path
        self._log = open(log_path, 'wb')
        self.popen = subprocess.Popen(
            self.argv, env=env, stdin=subprocess.DEVNULL, stdout=self._log,
            stderr=subprocess.STDOUT, start_new_session=True)
        self.pgid = self.popen.pid

    @property
    def pid(self) -> int:
        """The process id (also its process group id)."""
        return self.popen.pid

    def poll(self) -> int | None:
        """Return the exit code, or None while it runs."""
        return self.popen.poll()

    def log(self) -> str:
        """Everything the process printed so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors='replace')

    def signal(self, sig: int) -> None:
        """Send a signal to the whole process group."""
        try:
            os.killpg(self.pgid, sig)
        except ProcessLookupError:
            pass

    def group_alive(self) -> bool:
        """True while any process of the group (the process or its children) exists."""
        try:
            os.killpg(self.pgid, 0)
        except ProcessLookupError:
            return False
        return True

    def wait(self, timeout: float) -> int:
        """Wait for the process to exit and return its exit code."""
        return self.popen.wait(timeout=timeout)

    def stop(self, grace_s: float = 5.0) -> int | None:
        """Stop the process and its children, escalating to SIGKILL, reap it, return its code."""
        for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGTERM, 3.0),
                            (signal.SIGKILL, 5.0)):
            self.signal(sig)
            deadline = time.monotonic() + wait_s
            while self._running() and time.monotonic() < deadline:
                time.sleep(0.05)
            if not self._running():
                break
        self._log.close()
        return self.popen.returncode

    def _running(self) -> bool:
        return self.poll() is None or self.group_alive()


class Graph:
    """Processes of one test in their own ROS domain, and a probe node to watch them."""

    def __init__(self, log_dir: pathlib.Path, domain_id: int | None = None) -> None:
        self.domain_id = next(_DOMAIN_IDS) if domain_id is None else domain_id
        self.log_dir = log_dir
        self.processes: list[Process] = []
        self.env = dict(os.environ)
        self.env.update({
            'ROS_DOMAIN_ID': str(self.domain_id),
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
            'PYTHONUNBUFFERED': '1',
            'RCUTILS_COLORIZED_OUTPUT': '0',
        })
        self.env.pop('ROS_LOCALHOST_ONLY', None)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        self.node = Node('graph_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def start(self, package: str, name: str, *args: str,
              params: dict[str, Any] | None = None, label: str | None = None) -> Process:
        """Start an installed executable with ROS arguments, as `ros2 run` would."""
        argv = [str(executable(package, name)), *args]
        if params:
            argv += ['--ros-args'] + [
                item for key, value in params.items()
                for item in ('-p', f'{key}:={_param_text(value)}')]
        return self.start_command(argv, label or name)

    def start_command(self, argv: Sequence[str], label: str) -> Process:
        """Start any command inside this graph's domain."""
        log_path = self.log_dir / f'{label}-{len(self.processes)}.log'
        process = Process(label, argv, self.env, log_path)
        self.processes.append(process)
        return process

    def start_python(self, script: pathlib.Path, *args: str, label: str | None = None) -> Process:
        """Start a Python script with this interpreter inside this graph's domain."""
        return self.start_command([sys.executable, str(script), *args], label or script.stem)

    def spin_until(self, condition: Callable[[], bool], timeout_s: float,
                   what: str = 'condition') -> None:
        """Spin the probe until condition() holds; raise GraphError at the deadline."""
        deadline = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > deadline:
                raise GraphError(f'{what} not met within {timeout_s} s\n{self.logs()}')
            self.executor.spin_once(timeout_sec=0.02)

    def spin_for(self, duration_s: float) -> None:
        """Spin the probe for a while, delivering messages to its callbacks."""
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def wait_for_topics(self, topics: Iterable[str], timeout_s: float = 15.0) -> None:
        """Wait until every topic has at least one publisher."""
        wanted = [self._absolute(t) for t in topics]

        def published() -> bool:
            return all(self.node.count_publishers(t) > 0 for t in wanted)

        self.spin_until(published, timeout_s, f'publishers on {wanted}')

    def subscribe(self, topic: str, msg_type: Any, qos: QoSProfile | int = 10) -> list[Any]:
        """Subscribe now; return the list that received messages are appended to."""
        received: list[Any] = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def collect(self, topic: str, msg_type: Any, count: int, timeout_s: float = 15.0,
                qos: QoSProfile | int = 10) -> list[Any]:
        """Subscribe to topic and return the first `count` messages received."""
        received: list[Any] = []
        sub = self.node.create_subscription(msg_type, topic, received.append, qos)
        try:
            self.spin_until(lambda: len(received) >= count, timeout_s,
                            f'{count} messages on {topic} (got {len(received)})')
        finally:
            self.node.destroy_subscription(sub)
        return received[:count]

    def publisher(self, topic: str, msg_type: Any, qos: QoSProfile | int = 10,
                  subscribers: int = 1, timeout_s: float = 15.0) -> Any:
        """Create a publisher and wait until `subscribers` subscriptions have matched it."""
        pub = self.node.create_publisher(msg_type, topic, qos)
        self.spin_until(lambda: pub.get_subscription_count() >= subscribers, timeout_s,
                        f'{subscribers} subscriber(s) on {topic}')
        return pub

    def logs(self) -> str:
        """The tail of every process log, for failure messages."""
        parts = []
        for p in self.processes:
            tail = '\n'.join(p.log().splitlines()[-30:])
            parts.append(f'--- {p.name} (pid {p.pid}, exit {p.poll()}) ---\n{tail}')
        return '\n'.join(parts)

    def close(self) -> None:
        """Stop and reap every process, then shut the probe down."""
        for process in reversed(self.processes):
            process.stop()
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def _absolute(self, topic: str) -> str:
        return topic if topic.startswith('/') else '/' + topic


def _param_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)
