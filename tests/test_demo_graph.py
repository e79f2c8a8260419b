"""make demo's graph learns to dock online over DDS within its budget, and writes its results."""

from __future__ import annotations

import importlib
import json
import os
import pathlib
import subprocess
import sys

import pytest
from PIL import Image

from graph_harness import launched_parameters, ROOT


def script(name: str):
    """scripts/<name>.py as a module, for its helpers."""
    sys.path.insert(0, str(ROOT / 'scripts'))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.pop(0)


def test_demo_learns_to_dock_within_its_budget(tmp_path: pathlib.Path) -> None:
    """sim, perception and learner learn to dock over DDS; bag_learn on the run's bag matches.

    A 10-trial evaluation in the graph is a coarse measure (its binomial spread is 0.11 at a
    true success of 0.85, and the graph judges docking on perception 8 cm from the square), so
    the run stops at 70% there; what the agent learned is then measured on 500 dock_sim trials.
    Those must lie within what the stopping evaluation allows (its 95% Wilson interval: 7 of 10
    is consistent with 0.40 and up, and a run stopped so has given 0.678), far above the
    untrained agent's; the learner and seed given the same bag must do at least 0.9 as well.
    """
    out = tmp_path / 'demo'
    env = dict(os.environ, ROS_DOMAIN_ID='77')
    result = subprocess.run(
        [sys.executable, str(ROOT / 'scripts' / 'demo.py'), '--out', str(out),
         '--budget', '40', '--target', '0.7', '--max-wall-s', '480'],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert 'ROS domain 77 (from ROS_DOMAIN_ID)' in result.stdout
    assert 'greedy success' in result.stdout
    runs = [p for p in out.iterdir() if p.is_dir() and not p.is_symlink()]
    assert len(runs) == 1 and (out / 'latest').resolve() == runs[0].resolve()
    run = out / 'latest'
    summary = json.loads((run / 'summary.json').read_text())
    assert summary['reached'] and summary['curve'][-1]['greedy_success'] >= 0.7
    assert summary['curve'][0]['learning_trials'] == 0, 'the before-learning evaluation'
    assert summary['curve'][0]['greedy_success'] <= 0.3, 'the untrained agent docks by chance'
    assert summary['learning_trials'] <= 40 and summary['ros_domain_id'] == 77
    check = summary['offline_check']
    assert check['bag_learning_trials'] == summary['learning_trials'], \
        'every learning trial of the run is in its bag'
    stopped_at = summary['curve'][-1]['greedy_success']
    low, _ = script('soak').wilson(stopped_at, 10)
    assert check['online_greedy_success'] >= low, (check, stopped_at, low)
    assert check['bag_learn_greedy_success'] >= 0.9 * check['online_greedy_success'], check
    assert 'bag_learn on this run' in result.stdout
    for name in ('curve.png', 'curve.csv', 'checkpoint/agent.npz', 'checkpoint/trials.json',
                 'checkpoint/samples.jsonl', 'run/metadata.yaml'):
        assert (run / name).stat().st_size > 0, name
    gif = run / 'docking.gif'
    assert gif.stat().st_size < 2_000_000
    with Image.open(gif) as image:
        assert image.size == (640, 480) and image.n_frames >= 8


def test_demo_keeps_earlier_runs(tmp_path: pathlib.Path) -> None:
    """A second run's folder sits beside the first; latest moves to the newest."""
    demo = script('demo')
    first = demo.new_run_folder(tmp_path, 'lspi', 3)
    (first / 'summary.json').write_text('{}')
    second = demo.new_run_folder(tmp_path, 'lspi', 3)
    assert first != second and (first / 'summary.json').exists()
    assert (tmp_path / 'latest').resolve() == second.resolve()
    assert demo.domain_id({'ROS_DOMAIN_ID': '12'}, 5) == (12, 'from ROS_DOMAIN_ID')
    assert demo.domain_id({}, 5)[0] == 5
    with pytest.raises(SystemExit, match='ROS_DOMAIN_ID=.abc. is not a domain id'):
        demo.domain_id({'ROS_DOMAIN_ID': 'abc'}, 5)


@pytest.mark.parametrize('robot', ['kinematic', 'serial'])
def test_demo_reset_drive_makes_the_learner_drive_its_resets(robot: str,
                                                             tmp_path: pathlib.Path) -> None:
    """--reset drive reaches the launch file, whose learner and sim then both say drive."""
    demo = script('demo')
    from dock_sim.bringup import launch_file
    from dock_sim.launch_xml import load_launch
    name = 'serial_sim.launch.xml' if robot == 'serial' else 'sim.launch.xml'
    # The run's parameter file, as the demo writes it: the shipped one.
    (tmp_path / 'params.yaml').write_text(
        (launch_file(name).parents[1] / 'config' / 'sim.yaml').read_text())
    for reset, learner_reset in (('drive', 'drive'), ('teleport', 'wait')):
        args = demo.parse_args(['--robot', robot, '--reset', reset])
        nodes = load_launch(launch_file(name), demo.launch_arguments(args, tmp_path)).nodes
        values = {node.executable: launched_parameters(node).get('reset') for node in nodes
                  if node.executable in ('learner_node', 'sim_node')}
        assert values == {'learner_node': learner_reset, 'sim_node': reset}, (robot, values)
    assert demo.parse_args(['--reset', 'drive']).max_wall_s > demo.parse_args([]).max_wall_s
    with pytest.raises(SystemExit):
        demo.parse_args(['--reset', 'carry'])
