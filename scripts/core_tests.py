"""List the core test files: every package test that runs without ROS installed.

A test file is core when nothing it imports at module level needs ROS: neither the file, nor
the project modules and test helpers it imports, transitively, import rclpy, dock_ros, a
message package (`*_msgs`, `*_srvs`, `*_interfaces`) or another module that only a ROS
install provides. Imports inside functions are not followed: they are a module's optional
parts, and a core test that reaches one fails loudly where ROS is absent.

    python scripts/core_tests.py             # the core test files, one a line
    python scripts/core_tests.py --excluded  # the others, each with the import that needs ROS
    python scripts/core_tests.py --deselect  # single tests of core files that need the build

A test of a core file that runs an executable colcon installed is not core either: the
installed entry points belong to the interpreter that built them. Those are listed by name in
DESELECTED, each with the reason.
"""

from __future__ import annotations

import argparse
import ast
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
ROS_MODULES = {'ament_index_python', 'builtin_interfaces', 'dock_ros', 'launch', 'launch_ros',
               'rcl_interfaces', 'rclpy', 'rosidl_runtime_py', 'tf2_ros'}
ROS_SUFFIXES = ('_msgs', '_srvs', '_interfaces')
PIP_ONLY = {'dask', 'distributed', 'foxglove', 'mcap', 'mcap_ros2', 'websockets'}
"""Optional pip-only packages (no apt package on Ubuntu 24.04): a test file importing one at
module level is left out like a ROS one; the stock leg pins Ubuntu's own packages."""
DESELECTED = {
    'src/dock_learning/test/test_experiment.py::test_installed_executable_runs':
        "runs install/'s experiment, whose entry point is registered for the build's Python",
    'src/dock_learning/test/test_experiment.py::test_a_dask_cluster_gives_the_local_pools_results':
        'needs dask[distributed], a pip-only option',
    'src/dock_learning/test/test_sweep.py::'
    'test_a_small_sweep_on_an_in_process_dask_cluster_equals_the_local_pool':
        'needs dask[distributed], a pip-only option',
}


def _module_level_imports(path: pathlib.Path) -> list[str]:
    """The modules a file imports when it is imported (function bodies are not run)."""
    names = []
    todo = list(ast.parse(path.read_text(), str(path)).body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.append(node.module)
            names.extend(f'{node.module}.{alias.name}' for alias in node.names)
        elif not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            todo.extend(ast.iter_child_nodes(node))
    return names


def _is_ros(module: str) -> bool:
    top = module.split('.')[0]
    return top in ROS_MODULES or top in PIP_ONLY or top.endswith(ROS_SUFFIXES)


def _project_file(module: str, search: list[pathlib.Path]) -> pathlib.Path | None:
    """The file of a project module or test helper, or None for anything else."""
    parts = module.split('.')
    for base in search:
        stem = base.joinpath(*parts)
        for candidate in (stem.with_suffix('.py'), stem / '__init__.py'):
            if candidate.is_file():
                return candidate
    return None


def ros_import(test: pathlib.Path) -> str | None:
    """The first import chain from a test file (or a conftest.py) to a ROS module, or None."""
    search = [test.parent, ROOT / 'tests'] + sorted(
        p for p in (ROOT / 'src').iterdir() if p.is_dir())
    seen: set[pathlib.Path] = set()
    # pytest imports the conftest.py files from the root down to the test's folder first.
    todo: list[tuple[pathlib.Path, str]] = [(test, test.name)] + [
        (folder / 'conftest.py', str((folder / 'conftest.py').relative_to(ROOT)))
        for folder in test.parents if folder.is_relative_to(ROOT)
        and (folder / 'conftest.py').is_file()]
    while todo:
        path, chain = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for module in _module_level_imports(path):
            if _is_ros(module):
                return f'{chain} -> {module}'
            parts = module.split('.')
            for depth in range(1, len(parts) + 1):  # a.b.c runs a and a.b first
                found = _project_file('.'.join(parts[:depth]), search)
                if found is not None:
                    todo.append((found, f'{chain} -> {".".join(parts[:depth])}'))
    return None


def test_files() -> list[pathlib.Path]:
    """Every package's test files."""
    return sorted((ROOT / 'src').glob('*/test/test_*.py'))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--excluded', action='store_true',
                        help='list the test files that need ROS, with the import that does')
    parser.add_argument('--deselect', action='store_true',
                        help='list the tests of core files that need the colcon build')
    args = parser.parse_args(argv)
    if args.deselect:
        for test in DESELECTED:
            print(test)
        return 0
    for test in test_files():
        chain = ros_import(test)
        if args.excluded and chain is not None:
            print(f'{test.relative_to(ROOT)}: {chain}')
        elif not args.excluded and chain is None:
            print(test.relative_to(ROOT))
    return 0


if __name__ == '__main__':
    sys.exit(main())
