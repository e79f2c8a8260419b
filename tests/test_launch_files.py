"""dock_bringup's launch and parameter files: they parse, name what exists, and run a graph."""

from __future__ import annotations

import collections
import pathlib

import pytest
import yaml
from dock_interfaces.msg import TrialEvent
from dock_ros.qos import TRIAL_QOS
from dock_sim.bringup import BringupError, executable, launch_file
from dock_sim.launch_xml import find_package_share, load_launch
from dock_task.robot import ROBOT
from geometry_msgs.msg import Twist
from rcl_interfaces.srv import ListParameters

from graph_harness import Graph
from rosdep import ROSDEP_KEYS

SHARE = find_package_share('dock_bringup')
LAUNCH_FILES = sorted(p.name for p in (SHARE / 'launch').glob('*.launch.xml'))
# Packages a full ROS install has and the PyPI wheels do not: their nodes are skipped here.
FULL_INSTALL_ONLY = {'tf2_ros'}
# The parameter files of this project's nodes (nav2_docking.yaml is Nav2's docking server's).
NODE_PARAMETER_FILES = ('sim.yaml', 'robot.yaml')


def test_each_graph_has_a_launch_file() -> None:
    """The simulated, serial-sim, real-robot and split-robot graphs each have a launch file."""
    assert {'sim.launch.xml', 'serial_sim.launch.xml', 'robot.launch.xml',
            'robot_base.launch.xml', 'robot_laptop.launch.xml'} <= set(LAUNCH_FILES)


@pytest.mark.parametrize('name', LAUNCH_FILES)
def test_launch_file_names_installed_executables(name: str) -> None:
    """Every node's executable is installed, or its package is a rosdep key of a full install."""
    for node in load_launch(launch_file(name)).nodes:
        if node.package in FULL_INSTALL_ONLY:
            assert node.package in ROSDEP_KEYS
            continue
        assert executable(node.package, node.executable).is_file()


@pytest.mark.parametrize('name', LAUNCH_FILES)
def test_launch_file_takes_the_common_arguments(name: str) -> None:
    """namespace, use_sim_time and params_file everywhere; algorithm where a learner runs."""
    launch = load_launch(launch_file(name))
    assert {'namespace', 'use_sim_time', 'params_file'} <= set(launch.arguments)
    if any(n.executable == 'learner_node' for n in launch.nodes):
        assert 'algorithm' in launch.arguments
    if any(n.executable == 'driver_node' for n in launch.nodes):
        assert {'port'} <= set(launch.arguments) or {'serial_link'} <= set(launch.arguments)


def test_namespace_argument_moves_every_node() -> None:
    """namespace:=robot puts every node of the robot graph under /robot."""
    launch = load_launch(launch_file('robot.launch.xml'), {'namespace': 'robot'})
    assert {n.namespace for n in launch.nodes} == {'/robot'}


def test_camera_offset_defaults_are_the_robots() -> None:
    """The launch files' camera offset is dock_task's ROBOT (the one place it is measured)."""
    for name in ('robot_base.launch.xml', 'robot_laptop.launch.xml'):
        text = (SHARE / 'launch' / name).read_text()
        assert f'name="camera_forward_m" default="{ROBOT.camera_forward_m:g}"' in text
    text = (SHARE / 'launch' / 'robot_base.launch.xml').read_text()
    assert f'name="camera_height_m" default="{ROBOT.camera_height_m:g}"' in text


def _yaml_keys() -> dict[str, set[str]]:
    """Node name -> every parameter key the shipped parameter files give it."""
    keys: dict[str, set[str]] = collections.defaultdict(set)
    for path in (SHARE / 'config' / name for name in NODE_PARAMETER_FILES):
        for section, body in yaml.safe_load(path.read_text()).items():
            assert section.startswith('/**/'), f'{path.name}: {section}'
            keys[section[len('/**/'):]] |= set(body['ros__parameters'])
    return keys


def test_parameter_files_parse_and_name_known_nodes() -> None:
    """Every parameter file's sections are nodes some launch file starts."""
    names = {n.name for f in LAUNCH_FILES for n in load_launch(launch_file(f)).nodes}
    assert set(_yaml_keys()) <= names


def test_every_parameter_key_is_declared_by_its_node(graph: Graph,
                                                     tmp_path: pathlib.Path) -> None:
    """Each node, started as its launch files start it, declares every key they give it.

    ROS ignores a parameter a node never declares, so a misspelt key would pass silently:
    this asks each running node for its declared parameters (ListParameters).
    """
    wanted: dict[tuple[str, str, str], set[str]] = collections.defaultdict(set)
    yaml_keys = _yaml_keys()
    for name in LAUNCH_FILES:
        for node in load_launch(launch_file(name)).nodes:
            if node.package in FULL_INSTALL_ONLY:
                continue
            key = (node.package, node.executable, node.name)
            wanted[key] |= {k for k, _ in node.params} | yaml_keys.get(node.name, set())
    for package, exe, name in wanted:
        params = {'checkpoint_dir': str(tmp_path / 'checkpoint')} if exe == 'learner_node' \
            else {}
        graph.start(package, exe, '--ros-args', '-r', f'__node:={name}',
                    params=params, label=name)
    missing = {}
    for (_, _, name), keys in wanted.items():
        client = graph.node.create_client(ListParameters, f'/{name}/list_parameters')
        graph.spin_until(client.service_is_ready, 30.0,
                         f'{name} answering list_parameters')
        future = client.call_async(ListParameters.Request())
        graph.spin_until(future.done, 10.0, f'{name} listing its parameters')
        declared = set(future.result().result.names)
        if keys - declared:
            missing[name] = sorted(keys - declared)
    assert not missing, f'keys the launch/parameter files give that no node declares: {missing}'


def test_sim_launch_file_runs_a_learning_graph(graph: Graph) -> None:
    """sim.launch.xml, started as ros2 launch would: trials start and the robot drives."""
    graph.launch('sim.launch.xml', real_time_factor=3.0)
    trials = graph.subscribe('dock/trial', TrialEvent, qos=TRIAL_QOS)
    commands = graph.subscribe('cmd_vel', Twist, qos=100)
    graph.spin_until(lambda: any(t.outcome == TrialEvent.OUTCOME_STARTED for t in trials)
                     and any(c.linear.x > 0 for c in commands), 60.0,
                     'a trial started and the robot driving')
    assert not graph.skipped


def test_only_starts_the_named_nodes(graph: Graph) -> None:
    """only= starts just the nodes named, as the file starts them; an unknown name is refused."""
    with pytest.raises(BringupError, match=r"starts no node \['camera'\]; it starts: "
                                           r"\['sim', 'perception', 'learner'\]"):
        graph.launch('sim.launch.xml', only=['camera'])
    assert not graph.processes
    started = graph.launch('sim.launch.xml', only=['perception'])
    assert list(started) == ['perception']
    graph.spin_until(lambda: 'perception' in graph.node.get_node_names(), 30.0,
                     'the perception node discovered')
    graph.spin_for(1.0)
    assert not {'sim', 'learner'} & set(graph.node.get_node_names())
