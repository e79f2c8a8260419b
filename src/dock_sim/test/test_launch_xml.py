"""dock_sim.launch_xml: the launch XML subset read as ros2 launch reads it, the rest refused."""

from __future__ import annotations

import pathlib

import pytest

from dock_sim.launch_xml import LaunchError, load_launch


def write(folder: pathlib.Path, name: str, body: str) -> pathlib.Path:
    path = folder / name
    path.write_text(f'<launch>\n{body}\n</launch>\n')
    return path


def test_arguments_substitutions_and_conditions(tmp_path: pathlib.Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """var, env, dirname, if/unless and inline params come out as ros2 launch gives them."""
    monkeypatch.setenv('DOCK_TEST_PORT', '/dev/ttyUSB7')
    path = write(tmp_path, 'a.launch.xml', """
  <arg name="ns" default="robot"/>
  <arg name="fast" default="false"/>
  <let name="rate" value="30.0"/>
  <set-env name="SOME_FILE" value="$(dirname)/x.xml"/>
  <node pkg="p" exec="e" name="n" namespace="$(var ns)" args="--flag $(var rate)">
    <param name="port" value="$(env DOCK_TEST_PORT)"/>
    <param name="rate_hz" value="$(var rate)"/>
    <param name="label" value=""/>
    <param name="only_fast" value="1" if="$(var fast)"/>
    <remap from="cmd_vel" to="cmd_vel_safe" unless="$(var fast)"/>
  </node>
  <node pkg="p" exec="fast" if="$(var fast)"/>""")
    launch = load_launch(path)
    (node,) = launch.nodes
    assert (node.package, node.executable, node.name, node.namespace) == ('p', 'e', 'n',
                                                                          '/robot')
    assert node.parameters() == {'port': '/dev/ttyUSB7', 'rate_hz': 30.0, 'label': ''}
    assert node.remaps == (('cmd_vel', 'cmd_vel_safe'),)
    assert node.args == ('--flag', '30.0')
    assert launch.env == (('SOME_FILE', f'{tmp_path}/x.xml'),)
    fast = load_launch(path, {'fast': True, 'ns': ''})
    assert [n.executable for n in fast.nodes] == ['e', 'fast']
    assert fast.nodes[0].namespace == '' and fast.nodes[0].remaps == ()
    assert fast.nodes[0].ros_args(tmp_path / 'inline.yaml') == [
        '--ros-args', '-r', '__node:=n', '--params-file', str(tmp_path / 'inline.yaml')]


def test_includes_see_the_includers_values_and_their_own_arguments(tmp_path: pathlib.Path
                                                                   ) -> None:
    """An include's <arg> children override; the includer's variables reach the file."""
    write(tmp_path, 'inner.launch.xml', """
  <arg name="who" default="inner"/>
  <arg name="port" default="/dev/a"/>
  <node pkg="p" exec="$(var who)"><param name="port" value="$(var port)"/></node>""")
    outer = write(tmp_path, 'outer.launch.xml', """
  <arg name="port" default="/dev/b"/>
  <include file="$(dirname)/inner.launch.xml"><arg name="who" value="given"/></include>
  <group><let name="port" value="/dev/c"/></group>""")
    (node,) = load_launch(outer).nodes
    assert node.executable == 'given'
    assert node.parameters() == {'port': '/dev/b'}


@pytest.mark.parametrize('body, args, message', [
    ('<timer period="1"/>', {}, '<timer> is not in the subset'),
    ('<arg name="x"/>', {}, "argument 'x' has no default"),
    ('<node pkg="p" exec="$(var nope)"/>', {}, r'\$\(var nope\) is not defined'),
    ('<node pkg="p" exec="e" if="maybe"/>', {}, 'neither true nor false'),
    ('<node exec="e"/>', {}, "needs the attribute 'pkg'"),
    ('<node pkg="p" exec="$(eval 1)"/>', {}, 'not understood here'),
    ('<arg name="x" default="1"/>', {'y': 2}, r"has no argument\(s\) \['y'\]"),
])
def test_what_is_not_understood_is_refused_by_name(tmp_path: pathlib.Path, body: str,
                                                   args: dict, message: str) -> None:
    """Elements, substitutions and arguments outside the subset raise LaunchError, named."""
    with pytest.raises(LaunchError, match=message):
        load_launch(write(tmp_path, 'bad.launch.xml', body), args)
