"""Bring up parts of the node graph as real processes, as `ros2 run` and `ros2 launch` would.

The PyPI wheels of ROS 2 carry no `launch`; this is the small part of it the project needs,
with no rclpy: find an executable where `ros2 run` finds it (`<prefix>/lib/<package>/<name>`
on AMENT_PREFIX_PATH), give it `--ros-args`, run it in its own process group with its output
in a log file, and stop it the way a user would (Ctrl-C, then SIGTERM, then SIGKILL, to the
whole group) and reap it. `start_launch` starts what one of dock_bringup's XML launch files
describes (read by dock_sim.launch_xml). `make demo` and the graph tests start graphs with it.
"""

from __future__ import annotations

import fcntl
import itertools
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any, Collection, Mapping, NamedTuple, Sequence

import yaml

from dock_sim.launch_xml import find_package_share, LaunchError, load_launch

__all__ = ['BringupError', 'NodeSpec', 'Process', 'executable', 'exit_on_signals', 'graph_env',
           'launch_file', 'next_domain_id', 'release_domain_id', 'ros_args', 'start_launch',
           'start_nodes', 'stop_all']

# Fast DDS derives its ports from the domain id; 1..101 stays below Linux's ephemeral ports.
_DOMAIN_IDS = itertools.cycle([1 + (os.getpid() + i) % 101 for i in range(101)])
DOMAIN_LOCKS = pathlib.Path(tempfile.gettempdir()) / 'dock_ros_domains'
"""One lock file per domain id: a graph's domain is claimed machine-wide while it runs, so two
processes (a benchmark and a test run from another checkout, say) never share one."""
_claimed: dict[int, int] = {}
"""Domain ids this process holds, with the descriptor of each one's locked file."""


class NodeSpec(NamedTuple):
    """An executable to run: package, name and parameters."""

    package: str
    name: str
    params: dict[str, Any]


class BringupError(RuntimeError):
    """An executable could not be found or started; the message says what to do."""


def exit_on_signals() -> None:
    """Turn SIGTERM into SystemExit and SIGINT into KeyboardInterrupt, always.

    So a bring-up's `finally` stops what it started. Started nodes run in sessions of their
    own (so a Ctrl-C reaches each the way a user's would); without this, a bring-up killed by
    `timeout` or a supervisor would leave them running. A command started with `&` from a
    script inherits SIGINT ignored (POSIX shells do that without job control), and Python then
    leaves it ignored: `kill -INT` would not stop it, so its handler is set here too.
    """
    def _exit(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, _exit)
    signal.signal(signal.SIGINT, signal.default_int_handler)


def next_domain_id() -> int:
    """A ROS domain id for a new graph, held by no other graph on this machine.

    It is claimed (an exclusive lock on its file in DOMAIN_LOCKS) until `release_domain_id` or
    the end of this process; ids are tried in turn, so this process does not reuse one soon.
    """
    DOMAIN_LOCKS.mkdir(exist_ok=True)
    for _ in range(101):
        domain = next(_DOMAIN_IDS)
        if domain in _claimed:
            continue
        try:
            fd = os.open(DOMAIN_LOCKS / f'{domain}.lock', os.O_CREAT | os.O_RDWR, 0o666)
        except OSError:
            continue  # another user's lock file: taken as held
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _claimed[domain] = fd
        return domain
    raise BringupError(f'every ROS domain id 1-101 is held by a graph on this machine '
                       f'(lock files in {DOMAIN_LOCKS})')


def release_domain_id(domain: int) -> None:
    """Give back a domain id next_domain_id claimed (its graph has stopped)."""
    fd = _claimed.pop(domain, None)
    if fd is not None:
        os.close(fd)


def executable(package: str, name: str) -> pathlib.Path:
    """The installed path of an executable, as `ros2 run package name` finds it."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes:
        path = pathlib.Path(prefix) / 'lib' / package / name
        if path.is_file():
            return path
    raise BringupError(f'no executable {name} of package {package} on AMENT_PREFIX_PATH: run '
                       '`make setup` and `source scripts/env.sh`')


def ros_args(params: dict[str, Any] | None = None,
             remaps: dict[str, str] | None = None) -> list[str]:
    """`--ros-args` setting parameters and remapping names (empty when there are none)."""
    items = [item for key, value in (params or {}).items()
             for item in ('-p', f'{key}:={_param_text(value)}')]
    items += [item for old, new in (remaps or {}).items() for item in ('-r', f'{old}:={new}')]
    return ['--ros-args', *items] if items else []


def graph_env(domain_id: int) -> dict[str, str]:
    """This environment, confined to one ROS domain on this machine, with unbuffered logs."""
    env = dict(os.environ)
    env.update({'ROS_DOMAIN_ID': str(domain_id), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                'PYTHONUNBUFFERED': '1', 'RCUTILS_COLORIZED_OUTPUT': '0'})
    env.pop('ROS_LOCALHOST_ONLY', None)
    return env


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


def _param_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


def start_nodes(specs: Sequence[NodeSpec], env: dict[str, str], log_dir: pathlib.Path,
                prefix: str = '') -> list[Process]:
    """Start each executable with its parameters; logs go to log_dir/<prefix><name>.log."""
    log_dir.mkdir(parents=True, exist_ok=True)
    return [Process(spec.name, [str(executable(spec.package, spec.name)),
                                *ros_args(spec.params)], env,
                    log_dir / f'{prefix}{spec.name}.log') for spec in specs]


def stop_all(processes: Sequence[Process]) -> None:
    """Stop processes in the reverse order of their start (consumers before producers).

    A second Ctrl-C or a SIGTERM while they stop (a user pressing it twice, `timeout`
    signalling the whole group) is ignored with a line saying so: abandoning the stop would
    leave nodes running, and a driver killed before its own SIGINT handler ran leaves the
    robot moving with its last command. The stop is bounded anyway (SIGKILL at the end).
    """
    told = []

    def _ignore(signum: int, frame: object) -> None:
        if not told:
            told.append(signum)
            print(f'{signal.Signals(signum).name} while stopping the nodes: ignored; each '
                  'gets SIGINT, then SIGTERM, then SIGKILL', file=sys.stderr, flush=True)

    # Handlers can be set only in the main thread; elsewhere the signals stay as they are.
    previous = ({sig: signal.signal(sig, _ignore) for sig in (signal.SIGINT, signal.SIGTERM)}
                if threading.current_thread() is threading.main_thread() else {})
    try:
        for process in reversed(processes):
            process.stop()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def launch_file(name: str) -> pathlib.Path:
    """The installed path of one of dock_bringup's launch files (`sim.launch.xml`, ...)."""
    path = find_package_share('dock_bringup') / 'launch' / name
    if not path.is_file():
        known = sorted(p.name for p in path.parent.glob('*.launch.xml'))
        raise BringupError(f'dock_bringup has no launch file {name}; it has: {known}')
    return path


def start_launch(path: pathlib.Path, args: Mapping[str, Any], env: dict[str, str],
                 log_dir: pathlib.Path, prefix: str = '', only: Collection[str] | None = None
                 ) -> tuple[list[Process], list[str]]:
    """Start every node of a launch file; return the processes and the nodes skipped.

    A node whose package is not installed (tf2_ros's static_transform_publisher, on the PyPI
    wheels) is skipped and named in the second list; the caller says so. Each node's inline
    `<param>`s go to log_dir/<prefix><name>.params.yaml, passed after its parameter files.
    `only` names the nodes to start (by name) when not all: a node restarted, or started
    after the others, the way the launch file starts it.
    """
    try:
        launch = load_launch(path, args)
    except LaunchError as exc:
        raise BringupError(str(exc)) from None
    labels = [node.name or node.executable for node in launch.nodes]
    unknown = sorted(set(only or ()) - set(labels))
    if unknown:
        raise BringupError(f'{path.name} starts no node {unknown}; it starts: {labels}')
    log_dir.mkdir(parents=True, exist_ok=True)
    env = {**env, **dict(launch.env)}
    processes, skipped = [], []
    for node, label in zip(launch.nodes, labels):
        if only is not None and label not in only:
            continue
        try:
            exe = executable(node.package, node.executable)
        except BringupError:
            skipped.append(f'{node.package}/{node.executable} ({label})')
            continue
        inline = None
        if node.params:
            inline = log_dir / f'{prefix}{label}.params.yaml'
            inline.write_text(yaml.safe_dump({'/**': {'ros__parameters': node.parameters()}}))
        argv = [str(exe), *node.args, *node.ros_args(inline)]
        processes.append(Process(label, argv, env, log_dir / f'{prefix}{label}.log'))
    return processes, skipped
