"""docs/interfaces.md against the running graphs: each node's topics, types and QoS.

The simulated graph (sim.launch.xml) and the robot graph (robot.launch.xml, on a video file
and a virtual Roomba) are started from their launch files; the probe reads every node's
publishers and subscriptions from DDS discovery, as `ros2 topic info -v` does. Each endpoint a
node has must be a row of the table (topic, direction, type, reliability and durability), and
each row of the node that holds without a condition must be an endpoint. Discovery carries no
history depth, so the depths of the table are not checked here.
"""

from __future__ import annotations

import pathlib
import re
from typing import Iterator, NamedTuple

import cv2
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from dock_perception.camera_info_yaml import write_camera_info_yaml
from dock_perception.camera_model import CameraModel
from dock_sim.virtual_roomba import VirtualRoomba
from graph_harness import Graph, Process, ROOT

DOC = ROOT / 'docs' / 'interfaces.md'
# Topics every rclpy node has (rosout and parameter events), not the table's business.
IMPLICIT = {'/rosout', '/parameter_events'}
QOS_NAMES = {'R': ReliabilityPolicy.RELIABLE, 'BE': ReliabilityPolicy.BEST_EFFORT,
             'V': DurabilityPolicy.VOLATILE, 'TL': DurabilityPolicy.TRANSIENT_LOCAL}


class Row(NamedTuple):
    """One row of the table: a node's topics in one direction."""

    executable: str
    topics: tuple[str, ...]
    direction: str
    conditional: bool
    types: str
    qos: tuple[tuple[ReliabilityPolicy, DurabilityPolicy], ...]


def doc_rows() -> list[Row]:
    """The pub and sub rows of docs/interfaces.md's table."""
    rows = []
    for line in DOC.read_text().splitlines():
        if not line.startswith('| ') or line.startswith('| node ') or set(line) <= set('|-'):
            continue
        node, topics, direction, types, qos = [c.strip() for c in line.strip('|').split('|')][:5]
        kind = direction.split()[0]
        if kind not in ('pub', 'sub'):
            continue
        rows.append(Row(node.split()[0], tuple(re.findall(r'`([^`]+)`', topics)), kind,
                        '(' in direction, types,
                        tuple((QOS_NAMES[r], QOS_NAMES[d])
                              for r, d in re.findall(r'\b(R|BE), (V|TL)\b', qos))))
    return rows


def absolute(topic: str) -> str:
    return topic if topic.startswith('/') else '/' + topic


class Endpoint(NamedTuple):
    topic: str
    direction: str
    type: str
    reliability: ReliabilityPolicy
    durability: DurabilityPolicy


def endpoints(graph: Graph, name: str) -> set[Endpoint]:
    """The publishers and subscriptions node /name has, as discovery reports them."""
    found: set[Endpoint] = set()
    if name not in graph.node.get_node_names():
        return found
    for direction, by_node, info in (
            ('pub', graph.node.get_publisher_names_and_types_by_node,
             graph.node.get_publishers_info_by_topic),
            ('sub', graph.node.get_subscriber_names_and_types_by_node,
             graph.node.get_subscriptions_info_by_topic)):
        for topic, _ in by_node(name, '/'):
            if topic in IMPLICIT:
                continue
            for endpoint in info(topic):
                if endpoint.node_name == name:
                    qos = endpoint.qos_profile
                    found.add(Endpoint(topic, direction, endpoint.topic_type, qos.reliability,
                                       qos.durability))
    return found


def undocumented(found: set[Endpoint], rows: list[Row]) -> list[str]:
    """The endpoints no row describes (topic and direction, type and QoS)."""
    wrong = []
    for e in sorted(found):
        row = next((r for r in rows if r.direction == e.direction
                    and e.topic in map(absolute, r.topics)), None)
        if row is None:
            wrong.append(f'{e.direction} {e.topic}: no row')
            continue
        short = e.type.rsplit('/', 1)[-1]
        if row.types != 'as above' and not re.search(rf'\b{short}\b', row.types):
            wrong.append(f'{e.direction} {e.topic}: type {e.type}, the row says {row.types!r}')
        if (e.reliability, e.durability) not in row.qos:
            said = '; '.join(f'{r.name}, {d.name}' for r, d in row.qos)
            wrong.append(f'{e.direction} {e.topic}: QoS {e.reliability.name}, '
                         f'{e.durability.name}, the row says {said}')
    return wrong


def executables(started: dict[str, Process]) -> dict[str, str]:
    """Each started node's name and its executable (the table's first column)."""
    return {name: pathlib.Path(p.argv[0]).name for name, p in started.items()}


def check_graph(graph: Graph, nodes: dict[str, str]) -> None:
    """Wait for every unconditional row of each node, then compare every endpoint with the doc.

    `nodes` maps each node's name to its executable (the table's first column).
    """
    rows = doc_rows()
    mine = {name: [r for r in rows if r.executable in (exe, 'all')]
            for name, exe in nodes.items()}
    wanted = {name: {(absolute(t), r.direction) for r in mine[name] if not r.conditional
                     for t in r.topics} for name in nodes}
    assert all(wanted.values()), f'a node without rows in {DOC.name}: {wanted}'

    def present() -> dict[str, set[tuple[str, str]]]:
        return {name: wanted[name] - {(e.topic, e.direction) for e in endpoints(graph, name)}
                for name in nodes}

    graph.probe.spin_until(lambda: not any(present().values()), 60.0)
    graph.spin_for(1.0)  # endpoints a node creates just after its first ones
    missing = {name: sorted(m) for name, m in present().items() if m}
    assert not missing, f'rows of {DOC.name} the running nodes do not have: {missing}\n' \
                        f'{graph.logs()}'
    wrong = {name: undocumented(endpoints(graph, name), mine[name]) for name in nodes}
    assert not any(wrong.values()), {name: w for name, w in wrong.items() if w}


def test_the_table_parses() -> None:
    """Every node of the graphs has pub and sub rows, each with a QoS."""
    rows = doc_rows()
    assert {'camera_node', 'perception_node', 'learner_node', 'driver_node',
            'sim_node'} <= {r.executable for r in rows}
    assert all(r.qos for r in rows if r.executable != 'bag_replay'), rows


def test_the_simulated_graph_is_as_documented(graph: Graph) -> None:
    """sim.launch.xml's sim, perception and learner nodes have the table's topics and QoS."""
    started = graph.launch('sim.launch.xml', real_time_factor=2.0)
    check_graph(graph, executables(started))


@pytest.fixture
def robot(tmp_path: pathlib.Path) -> Iterator[VirtualRoomba]:
    """A virtual Roomba in this process, its port a symlink like /dev/rfcomm0."""
    with VirtualRoomba(tmp_path / 'rfcomm0') as roomba:
        yield roomba


def test_the_robot_graph_is_as_documented(graph: Graph, robot: VirtualRoomba,
                                          tmp_path: pathlib.Path) -> None:
    """robot.launch.xml on a video file and a virtual Roomba: its nodes are as documented."""
    video, info = tmp_path / 'wall.avi', tmp_path / 'camera.yaml'
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*'FFV1'), 10, (640, 480))
    for _ in range(5):
        writer.write(np.full((480, 640, 3), 200, np.uint8))
    writer.release()
    k = np.array([[380.0, 0.0, 320.0], [0.0, 380.0, 240.0], [0.0, 0.0, 1.0]])
    write_camera_info_yaml(info, CameraModel(640, 480, k, np.zeros(5), 'plumb_bob'))
    started = graph.launch('robot.launch.xml', port=robot.port, camera_source=str(video),
                           camera_info_url=f'file://{info}')
    check_graph(graph, executables(started))
