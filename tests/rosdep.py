"""What rosdep resolves for Jazzy, and how the modules this workspace imports map to its keys."""

from __future__ import annotations

import pathlib

__all__ = ['MODULE_KEYS', 'PIP_ONLY', 'PIP_PACKAGES', 'ROSDEP_KEYS']

# tests/data/rosdep-keys.txt: rosdistro's keys for Jazzy (its header says which commit).
ROSDEP_KEYS = frozenset(
    line.strip() for line in
    (pathlib.Path(__file__).parent / 'data' / 'rosdep-keys.txt').read_text().splitlines()
    if line.strip() and not line.startswith('#'))

MODULE_KEYS = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'cv2': 'python3-opencv',
    'yaml': 'python3-yaml',
    'serial': 'python3-serial',
    'matplotlib': 'python3-matplotlib',
    'rosbags': 'python3-rosbags-pip',
    'PIL': 'python3-pil',
    'pytest': 'python3-pytest',
    'imageio': 'python3-imageio',
    'websockets': 'python3-websockets',
    'mcap': 'mcap-ros2-support',
    'mcap_ros2': 'mcap-ros2-support',
    'tf2_ros': 'tf2_ros_py',
    'ruamel': 'python3-ruamel.yaml',
    # zstd for MCAP chunks: the standard library's `compression.zstd` from Python 3.14, before
    # it `backports.zstd`, which rosbags installs (it has no rosdep key of its own).
    'backports': 'python3-rosbags-pip',
    'compression': 'python3-rosbags-pip',
}
"""Third-party modules and the rosdep key that installs each (rosdep/python.yaml)."""

PIP_ONLY = {
    'foxglove': 'foxglove-sdk',
    'dask': 'dask[distributed]',
    'distributed': 'dask[distributed]',
}
"""Modules with no rosdep key: imported only where an optional feature needs them (inside the
function that uses them), installed with pip (the README says which)."""

PIP_PACKAGES = {'dock_viz': {'foxglove'}}
"""Packages whose whole purpose needs a pip-only module (foxglove_node is the Foxglove SDK's
server): they import it at module level, and the README says to install it with pip or to skip
the package (`colcon build --packages-skip dock_viz`)."""
