"""The science of every package imports without ROS.

By the project's naming rule, a package's ROS wiring lives in modules named `*_node` or `ros_*`;
every other module is core and must import with rclpy absent, so it can be tested directly,
reused by the experiment runner and benchmarks, and read as the paper's algorithms.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from graph_harness import ROOT

PACKAGES = ('dock_sim', 'dock_perception', 'dock_learning', 'roomba_driver', 'dock_viz')


def core_modules() -> list[str]:
    modules = []
    for package in PACKAGES:
        for path in sorted((ROOT / 'src' / package / package).glob('*.py')):
            stem = path.stem
            if stem.endswith('_node') or stem.startswith('ros_'):
                continue
            modules.append(package if stem == '__init__' else f'{package}.{stem}')
    return modules


@pytest.mark.parametrize('module', core_modules())
def test_core_module_imports_without_rclpy(module: str) -> None:
    """Importing a core module leaves rclpy out of sys.modules."""
    code = (f'import importlib, sys; importlib.import_module({module!r}); '
            "sys.exit(3 if 'rclpy' in sys.modules else 0)")
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert result.returncode != 3, f'{module} imports rclpy'
    assert result.returncode == 0, result.stderr


def test_the_rule_can_fail() -> None:
    """The check itself detects a module that imports rclpy."""
    code = "import sys, rclpy; sys.exit(3 if 'rclpy' in sys.modules else 0)"
    assert subprocess.run([sys.executable, '-c', code]).returncode == 3
