"""What rosdep resolves for Jazzy, and how the modules this workspace imports map to its keys."""

from __future__ import annotations

import pathlib

__all__ = ['MODULE_KEYS', 'PIP_ONLY', 'ROSDEP_KEYS']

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
}
"""Third-party modules and the rosdep key that installs each (rosdep/python.yaml)."""

PIP_ONLY = {
    'foxglove': 'foxglove-sdk',
    'dask': 'dask[distributed]',
    'distributed': 'dask[distributed]',
}
"""Modules with no rosdep key: imported only where an optional feature needs them (inside the
function that uses them), installed with pip (the README says which)."""
