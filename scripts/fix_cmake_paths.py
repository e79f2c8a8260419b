"""Point the ROS wheels' exported CMake files at this interpreter's headers.

The PyPI wheels of ROS 2 Jazzy were built under /opt/python/cp311-cp311 and their exported
CMake targets name that builder's include directories. CMake refuses an imported target whose
include directory does not exist, so an interface package cannot be generated against them
until the paths name this interpreter's Python and numpy headers. Idempotent.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import sysconfig

import numpy

BUILDER_PYTHON_INCLUDE = '/opt/python/cp311-cp311/include/python3.11'
BUILDER_NUMPY_INCLUDE = '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include'


def fix_tree(share: pathlib.Path) -> int:
    """Rewrite every *.cmake file under share; return how many files changed."""
    replacements = {
        BUILDER_NUMPY_INCLUDE: numpy.get_include(),
        BUILDER_PYTHON_INCLUDE: sysconfig.get_paths()['include'],
    }
    changed = 0
    for path in share.rglob('*.cmake'):
        text = path.read_text()
        fixed = text
        for old, new in replacements.items():
            fixed = fixed.replace(old, new)
        if fixed != text:
            path.write_text(fixed)
            changed += 1
    return changed


def main() -> int:
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args()  # --help
    share = pathlib.Path(sys.prefix) / 'share'
    if not share.is_dir():
        print(f'fix_cmake_paths: {share} does not exist; run it with the venv python',
              file=sys.stderr)
        return 1
    changed = fix_tree(share)
    print(f'fix_cmake_paths: {changed} CMake files pointed at {sys.prefix}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
