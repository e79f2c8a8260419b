"""Run parts of the node graph as real processes and watch them over DDS.

A `Graph` owns a ROS domain of its own, claimed machine-wide (so concurrent graphs, of this
process or another, never hear each other), starts executables from `install/<pkg>/lib/<pkg>/`
the way `ros2 run` would (with dock_sim.bringup, which `make demo` uses too), and carries a
probe node in the test process that waits for topics, collects messages and publishes.
`close()` always stops and reaps every process it started, with its children: SIGINT first
(the clean shutdown a user's Ctrl-C gives), then SIGTERM, then SIGKILL.
"""

from __future__ import annotations

import pathlib
import socket
import sys
from typing import Any, Callable, Collection, Iterable, Sequence

from rclpy.qos import QoSProfile
import yaml

from dock_sim.bringup import (executable, graph_env, launch_file, next_domain_id, Process,
                              release_domain_id, ros_args, start_launch, stop_all)
from dock_sim.launch_xml import find_package_share, LaunchNode
from dock_sim.ros_probe import Probe

ROOT = pathlib.Path(__file__).resolve().parents[1]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now, for a server a test starts."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class GraphError(RuntimeError):
    """A graph did not do what the test waited for; the message carries the process logs."""


class Graph:
    """Processes of one test in their own ROS domain, and a probe node to watch them."""

    def __init__(self, log_dir: pathlib.Path, domain_id: int | None = None) -> None:
        self.domain_id = next_domain_id() if domain_id is None else domain_id
        self.log_dir = log_dir
        self.processes: list[Process] = []
        self.skipped: list[str] = []
        self.env = graph_env(self.domain_id)
        self.probe = Probe(self.domain_id, 'graph_probe')
        self.node = self.probe.node

    def start(self, package: str, name: str, *args: str,
              params: dict[str, Any] | None = None, label: str | None = None) -> Process:
        """Start an installed executable with ROS arguments, as `ros2 run` would."""
        argv = [str(executable(package, name)), *args, *ros_args(params)]
        return self.start_command(argv, label or name)

    def launch(self, name: str, only: Collection[str] | None = None,
               **args: Any) -> dict[str, Process]:
        """Start the nodes of one of dock_bringup's launch files, as `ros2 launch` would.

        `args` are the launch file's arguments; `only` names the nodes to start when not all
        (one restarted, or started after the others). Returns the processes by node name.
        Nodes of packages not installed here (tf2_ros) are skipped; `self.skipped` names them.
        """
        processes, skipped = start_launch(launch_file(name), args, self.env, self.log_dir,
                                          prefix=f'{len(self.processes)}-', only=only)
        self.processes += processes
        self.skipped += skipped
        return {p.name: p for p in processes}

    def params_file(self, config: str, **nodes: dict[str, Any]) -> pathlib.Path:
        """dock_bringup's config/<config> with this test's values for some nodes, as a file.

        `nodes` maps a node name to the parameters it gets on top of the shipped file's (a
        launch file's `params_file` argument takes the result), e.g.
        `params_file('sim.yaml', learner={'eval_every': 0})`.
        """
        shipped = find_package_share('dock_bringup') / 'config' / config
        sections = yaml.safe_load(shipped.read_text())
        for node, params in nodes.items():
            section = sections.setdefault(f'/**/{node}', {'ros__parameters': {}})
            section['ros__parameters'].update(params)
        path = self.log_dir / f'{pathlib.Path(config).stem}-{len(self.processes)}.yaml'
        path.write_text(yaml.safe_dump(sections))
        return path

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
        if not self.probe.spin_until(condition, timeout_s):
            raise GraphError(f'{what} not met within {timeout_s} s\n{self.logs()}')

    def spin_for(self, duration_s: float) -> None:
        """Spin the probe for a while, delivering messages to its callbacks."""
        self.probe.spin_for(duration_s)

    def wait_for_topics(self, topics: Iterable[str], timeout_s: float = 15.0) -> None:
        """Wait until every topic has at least one publisher."""
        wanted = [self._absolute(t) for t in topics]

        def published() -> bool:
            return all(self.node.count_publishers(t) > 0 for t in wanted)

        self.spin_until(published, timeout_s, f'publishers on {wanted}')

    def publisher_nodes(self, topic: str, timeout_s: float = 15.0) -> set[str]:
        """The names of the nodes publishing on topic, once discovery has named every one.

        A publisher's endpoint can be discovered before its participant's node names are
        (they travel on ros_discovery_info); until then it reports _NODE_NAME_UNKNOWN_.
        """
        absolute = self._absolute(topic)
        names: set[str] = set()

        def named() -> bool:
            names.clear()
            names.update(i.node_name for i in self.node.get_publishers_info_by_topic(absolute))
            return bool(names) and '_NODE_NAME_UNKNOWN_' not in names

        self.spin_until(named, timeout_s, f'the names of the publishers on {absolute}')
        return names

    def subscribe(self, topic: str, msg_type: Any, qos: QoSProfile | int = 10,
                  raw: bool = False) -> list[Any]:
        """Subscribe now; return the list that received messages (or raw CDR) go to."""
        received: list[Any] = []
        self.node.create_subscription(msg_type, topic, received.append, qos, raw=raw)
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
        stop_all(self.processes)
        self.probe.close()
        release_domain_id(self.domain_id)

    def _absolute(self, topic: str) -> str:
        return topic if topic.startswith('/') else '/' + topic


def launched_parameters(node: LaunchNode) -> dict[str, Any]:
    """The parameters a launch file's node starts with, as ROS applies them.

    Each parameter file's `/**/<name>` section in order (the sections dock_bringup's files
    have), then the node's own `<param>` values over them.
    """
    values: dict[str, Any] = {}
    for path in node.param_files:
        values.update(yaml.safe_load(path.read_text()).get(f'/**/{node.name}', {}).get(
            'ros__parameters', {}))
    values.update(node.parameters())
    return values
