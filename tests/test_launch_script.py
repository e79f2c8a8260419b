"""scripts/launch.py, ros2 launch's stand-in on the PyPI wheels: its arguments and refusals."""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
from xml.etree import ElementTree

import pytest
from dock_sim.bringup import launch_file

from graph_harness import Graph

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / 'scripts' / 'launch.py'


def launch(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True,
                          text=True, timeout=60)


@pytest.mark.parametrize('name', ['sim.launch.xml', 'serial_sim.launch.xml',
                                  'robot.launch.xml'])
def test_show_args_lists_every_argument_with_its_description_and_default(name: str) -> None:
    """As `ros2 launch --show-args`: each <arg> of the file, its description and default."""
    done = launch(name, '--show-args')
    assert done.returncode == 0, done.stderr
    args = [e for e in ElementTree.parse(launch_file(name)).getroot() if e.tag == 'arg']
    assert args
    for arg in args:
        block = done.stdout.split(f"    '{arg.get('name')}':\n", 1)
        assert len(block) == 2, f"{arg.get('name')} not listed:\n{done.stdout}"
        described, default = block[1].splitlines()[:2]
        assert described.strip() == arg.get('description')
        assert default.strip() == (f"(default: '{arg.get('default')}')"
                                   if arg.get('default') is not None else '(required)')


def test_an_unknown_argument_is_refused_naming_the_known_ones() -> None:
    """A misspelt argument starts nothing and says which arguments the file has."""
    done = launch('sim.launch.xml', 'real_time_factr:=3.0')
    assert done.returncode == 2
    assert 'real_time_factr' in done.stderr and 'real_time_factor' in done.stderr, done.stderr


def test_sigint_stops_the_graph_also_when_started_in_the_background_of_a_script(
        graph: Graph) -> None:
    """`launch.py ... &` in a script inherits SIGINT ignored; `kill -INT` still stops it all."""
    process = subprocess.Popen(
        [sys.executable, str(SCRIPT), 'sim.launch.xml', 'real_time_factor:=3.0',
         '--log-dir', str(graph.log_dir)], env=graph.env, stdout=subprocess.PIPE, text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        graph.wait_for_topics(['/dock/trial', '/dock/observation', '/cmd_vel'], 60.0)
        process.send_signal(signal.SIGINT)
        assert process.wait(30.0) == 0, process.stdout.read()
        graph.spin_until(lambda: not any(graph.node.count_publishers(t)
                                         for t in ('/dock/observation', '/cmd_vel')),
                         30.0, 'the nodes gone')
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
