"""The graph harness runs real processes and leaves none behind."""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import pytest
import yaml

from dock_interfaces.msg import DockObservation
from dock_sim.bringup import (BringupError, executable, next_domain_id, Process, release_domain_id,
                              stop_all)
from dock_sim.launch_xml import find_package_share
from graph_harness import Graph, GraphError, ROOT

TALKER = ROOT / 'tests' / 'probes' / 'observation_talker.py'


def test_close_stops_and_reaps_everything(tmp_path: pathlib.Path) -> None:
    """A clean node, one that ignores Ctrl-C and one with a child are all gone after close()."""
    graph = Graph(tmp_path)
    try:
        clean = graph.start_python(TALKER, label='clean')
        stubborn = graph.start_python(TALKER, '--ignore-sigint', label='stubborn')
        parent = graph.start_python(TALKER, '--spawn-child', label='parent')
        graph.wait_for_topics(['dock/observation'])
        graph.collect('dock/observation', DockObservation, 5)
        assert all(p.poll() is None for p in (clean, stubborn, parent))
    finally:
        graph.close()
    for process in (clean, stubborn, parent):
        assert not process.group_alive(), f'{process.name} left processes behind'
    assert clean.popen.returncode == 0, clean.log()
    assert stubborn.popen.returncode == -signal.SIGTERM


def test_a_second_ctrl_c_while_stopping_is_ignored_and_the_stop_completes(
        tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Ctrl-C twice (or `timeout`, which signals the whole group) must not abandon the stop."""
    code = ('import signal, sys, time; signal.signal(signal.SIGINT, lambda *a: None); '
            'print("ready", flush=True); time.sleep(2.0)')
    slow = Process('slow', [sys.executable, '-c', code], dict(os.environ), tmp_path / 'slow.log')
    deadline = time.monotonic() + 30.0
    while 'ready' not in slow.log():
        assert time.monotonic() < deadline and slow.poll() is None, slow.log()
        time.sleep(0.05)
    handlers = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    again = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    again.start()
    try:
        stop_all([slow])  # SIGINT is ignored by the child, which ends by itself after 2 s
    finally:
        again.cancel()
    assert slow.popen.returncode == 0 and not slow.group_alive()
    assert 'SIGINT while stopping the nodes: ignored' in capsys.readouterr().err
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers


def test_graphs_get_distinct_domains(tmp_path: pathlib.Path) -> None:
    """Two graphs side by side never share a ROS domain."""
    first, second = Graph(tmp_path), Graph(tmp_path)
    try:
        assert first.domain_id != second.domain_id
        assert first.env['ROS_DOMAIN_ID'] == str(first.domain_id)
    finally:
        first.close()
        second.close()


def test_a_domain_another_process_holds_is_never_given_until_it_is_released() -> None:
    """Domain ids are claimed machine-wide: a benchmark's graph and a test's never share one.

    This process claims every id left (for a moment: another graph starting on the machine
    right then would be refused), then the holder's id once the holder has died.
    """
    holder = subprocess.Popen(
        [sys.executable, '-c', 'import time; from dock_sim.bringup import next_domain_id; '
         'print(next_domain_id(), flush=True); time.sleep(60)'], stdout=subprocess.PIPE,
        text=True)
    mine: list[int] = []
    try:
        held = int(holder.stdout.readline())
        with pytest.raises(BringupError, match='every ROS domain id 1-101 is held'):
            for _ in range(102):
                mine.append(next_domain_id())
        assert held not in mine and len(set(mine)) == len(mine)
        holder.kill()
        holder.wait(10.0)
        mine.append(next_domain_id())
        assert mine[-1] == held, 'the only free id, once its holder has gone'
    finally:
        holder.kill()
        for domain in mine:
            release_domain_id(domain)


def test_wait_for_missing_topic_fails_clearly(graph: Graph) -> None:
    """Waiting for a topic nobody publishes raises at the deadline and names the topic."""
    with pytest.raises(GraphError, match='/nobody/publishes'):
        graph.wait_for_topics(['nobody/publishes'], timeout_s=0.5)


def test_missing_executable_names_the_fix() -> None:
    """Asking for an executable that is not installed says to build the workspace."""
    with pytest.raises(BringupError, match='make setup'):
        executable('dock_sim', 'no_such_node')


def test_params_file_puts_a_tests_values_over_the_shipped_file(graph: Graph) -> None:
    """The shipped config's values stay, the test's win, and a node not in it gets a section."""
    shipped = yaml.safe_load((find_package_share('dock_bringup') / 'config' / 'sim.yaml')
                             .read_text())
    path = graph.params_file('sim.yaml', learner={'eval_every': 0},
                             driver={'cmd_timeout_s': 0.3})
    written = yaml.safe_load(path.read_text())
    assert written['/**/learner']['ros__parameters'] == {
        **shipped['/**/learner']['ros__parameters'], 'eval_every': 0}
    assert written['/**/driver'] == {'ros__parameters': {'cmd_timeout_s': 0.3}}
    assert written['/**/sim'] == shipped['/**/sim']
