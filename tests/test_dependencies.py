"""Every package's dependencies resolve with rosdep, and every module it imports is declared."""

from __future__ import annotations

import ast
import pathlib
import sys
import xml.etree.ElementTree as ElementTree

import pytest

from rosdep import MODULE_KEYS, PIP_ONLY, PIP_PACKAGES, ROSDEP_KEYS

SRC = pathlib.Path(__file__).resolve().parents[1] / 'src'
PACKAGES = {p.parent.name: p for p in SRC.glob('*/package.xml')}
RUN_TAGS = ('depend', 'exec_depend', 'build_export_depend')
# The robot-side packages do not depend on the simulator; their offline tools that need a world
# (experiment, bag_learn, vision mode) import it inside the function that uses it.
ROBOT_SIDE = ('dock_learning', 'dock_perception', 'roomba_driver')
TEST_TAGS = RUN_TAGS + ('test_depend',)


def _dependencies(package: str, tags: tuple[str, ...]) -> set[str]:
    root = ElementTree.parse(PACKAGES[package]).getroot()
    return {e.text.strip() for tag in tags for e in root.iter(tag)}


def _imports(path: pathlib.Path) -> tuple[set[str], set[str]]:
    """Top-level module names a file imports: (at module level, inside functions)."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    top, lazy = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = {a.name.split('.')[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = {node.module.split('.')[0]}
        else:
            continue
        (top if node.col_offset == 0 else lazy).update(names)
    return top, lazy


def _key(module: str) -> str | None:
    """The dependency key that provides module (None for the standard library)."""
    if module in sys.stdlib_module_names or module == '__future__':
        return None
    return MODULE_KEYS.get(module, module)


@pytest.mark.parametrize('package', sorted(PACKAGES))
def test_every_dependency_resolves(package: str) -> None:
    """Each package.xml key is a package of this workspace or a key rosdep knows for Jazzy."""
    tags = TEST_TAGS + ('build_depend', 'buildtool_depend', 'buildtool_export_depend',
                        'exec_depend', 'member_of_group')
    unknown = sorted(k for k in _dependencies(package, tags) if k not in PACKAGES
                     and k not in ROSDEP_KEYS and k != 'rosidl_interface_packages')
    assert not unknown, f'{package}/package.xml: no rosdep key {unknown}'


@pytest.mark.parametrize('package', sorted(p for p in PACKAGES
                                           if (SRC / p / p).is_dir()))
def test_every_imported_module_is_declared(package: str) -> None:
    """What a package's modules import is an exec dependency; what its tests import, any."""
    run, test = _dependencies(package, RUN_TAGS), _dependencies(package, TEST_TAGS)
    problems = []
    for folder, declared in ((SRC / package / package, run), (SRC / package / 'test', test)):
        for path in sorted(folder.glob('*.py')):
            top, lazy = _imports(path)
            for module in sorted(top | lazy):
                if module == package or module in ('test', 'conftest'):
                    continue
                if module in PIP_ONLY or (module == 'dock_sim' and package in ROBOT_SIDE
                                          and folder.name != 'test'):
                    if module in top and module not in PIP_PACKAGES.get(package, ()):
                        problems.append(f'{path.name}: {module} must be imported where it is '
                                        'used, not at module level')
                    continue
                key = _key(module)
                if key is not None and key not in declared and not (folder.name == 'test'
                                                                     and _is_local(package,
                                                                                   module)):
                    problems.append(f'{path.name}: imports {module}, {key} is not declared')
    assert not problems, f'{package}: ' + '; '.join(problems)


def _is_local(package: str, module: str) -> bool:
    """A test's helper module beside it (e.g. toy_env)."""
    return (SRC / package / 'test' / f'{module}.py').is_file()
