"""The workspace's own scripts: the environment a user sources and the CMake path fix."""

from __future__ import annotations

import importlib.util
import os
import pathlib
import subprocess

from graph_harness import ROOT


def _fix_module():
    spec = importlib.util.spec_from_file_location('fix_cmake_paths',
                                                  ROOT / 'scripts' / 'fix_cmake_paths.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_env_sh_works_under_set_u() -> None:
    """`source scripts/env.sh` under `set -euo pipefail` gives ROS, the messages, localhost DDS."""
    script = ('set -euo pipefail; source scripts/env.sh; source scripts/env.sh; '
              'python -c "import rclpy, dock_interfaces.msg"; '
              'echo "$FASTRTPS_DEFAULT_PROFILES_FILE"; echo "$ROS_AUTOMATIC_DISCOVERY_RANGE"; '
              'echo "$PATH"')
    env = {'PATH': '/usr/bin:/bin', 'HOME': os.environ.get('HOME', '/root')}
    result = subprocess.run(['bash', '-c', script], cwd=ROOT, env=env, capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stderr
    profiles, discovery, path = result.stdout.split()[-3:]
    assert pathlib.Path(profiles) == ROOT / 'src' / 'dock_bringup' / 'config' / 'fastdds.xml'
    assert discovery == 'LOCALHOST'
    assert path.split(':').count(str(ROOT / '.venv' / 'bin')) == 1


def test_fix_cmake_paths_rewrites_builder_paths(tmp_path: pathlib.Path) -> None:
    """The wheel builder's include paths become this interpreter's; a second run changes none."""
    fix = _fix_module()
    cmake = tmp_path / 'std_msgs' / 'cmake' / 'export.cmake'
    cmake.parent.mkdir(parents=True)
    cmake.write_text(f'INTERFACE_INCLUDE_DIRECTORIES "{fix.BUILDER_PYTHON_INCLUDE};'
                     f'{fix.BUILDER_NUMPY_INCLUDE}"\n')
    other = tmp_path / 'notes.txt'
    other.write_text(fix.BUILDER_PYTHON_INCLUDE)
    assert fix.fix_tree(tmp_path) == 1
    text = cmake.read_text()
    assert '/opt/python/cp311-cp311' not in text
    import numpy
    assert numpy.get_include() in text
    assert other.read_text() == fix.BUILDER_PYTHON_INCLUDE
    assert fix.fix_tree(tmp_path) == 0
