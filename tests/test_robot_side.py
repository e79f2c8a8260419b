"""The robot-side packages run without the simulator: nothing of theirs needs dock_sim."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
ROBOT_SIDE = ('dock_learning', 'dock_perception', 'roomba_driver')
# Every module behind a robot-side executable (setup.py's console scripts).
EXECUTABLE_MODULES = (
    'dock_learning.learner_node', 'dock_learning.experiment', 'dock_learning.bag_transitions',
    'dock_perception.camera_node', 'dock_perception.perception_node',
    'dock_perception.calibrate', 'roomba_driver.driver_node',
)
# An import hook that makes dock_sim (and everything under it) impossible to import, as on a
# robot where it is not installed.
NO_DOCK_SIM = """
import importlib.abc, sys
class NoDockSim(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == 'dock_sim' or name.startswith('dock_sim.'):
            raise ModuleNotFoundError(f'No module named {name!r} (not installed here)')
        return None
sys.meta_path.insert(0, NoDockSim())
"""


def test_building_the_robot_side_builds_no_simulator() -> None:
    """`colcon build --packages-up-to` the robot-side packages selects no dock_sim."""
    result = subprocess.run(
        [sys.executable, '-m', 'colcon', 'list', '--names-only', '--base-paths', 'src',
         '--packages-up-to', *ROBOT_SIDE], cwd=ROOT, capture_output=True, text=True,
        check=True)
    packages = set(result.stdout.split())
    assert set(ROBOT_SIDE) <= packages
    assert 'dock_sim' not in packages, packages


@pytest.mark.parametrize('module', EXECUTABLE_MODULES)
def test_robot_side_executable_imports_without_dock_sim(module: str) -> None:
    """Each robot-side executable's module imports with dock_sim made unimportable."""
    code = NO_DOCK_SIM + f'\nimport {module}\nassert "dock_sim" not in sys.modules\n'
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
