"""Read ROS 2 XML launch files into the processes they describe, without `launch` installed.

The PyPI wheels of ROS 2 carry no `launch`, so `make demo`, the graph tests and a by-hand
bring-up read dock_bringup's launch files with this module, and `ros2 launch` runs the same
files on a full install: the launch files stay the one description of each graph.

The subset of the XML frontend understood (anything else is refused by name, so a launch file
cannot silently mean more here than `ros2 launch` makes of it):
- `<launch>`, `<arg name default description>`, `<let name value>`;
- `<include file>` with `<arg name value>` children;
- `<group>` (scoped: what is set inside stays inside);
- `<set-env name value>` (or `set_env`);
- `<node pkg exec name namespace args output>` with `<param name value>`,
  `<param from>` (a parameter file) and `<remap from to>` children;
- `if` and `unless` on every element;
- substitutions `$(var NAME)`, `$(env NAME [DEFAULT])`, `$(find-pkg-share PKG)` and
  `$(dirname)` (no `eval`, no Python launch files).
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
import re
import xml.etree.ElementTree as ElementTree
from typing import Mapping

import yaml

__all__ = ['LaunchError', 'LaunchFile', 'LaunchNode', 'find_package_share', 'load_launch']

_SUBSTITUTION = re.compile(r'\$\(([a-z-]+)((?:\s+[^()\s]+)*)\s*\)')
_TRUE, _FALSE = ('true', '1'), ('false', '0')


class LaunchError(ValueError):
    """A launch file uses what this reader does not understand, or lacks an argument."""


@dataclasses.dataclass(frozen=True)
class LaunchNode:
    """One `<node>`: what to run and with which ROS arguments."""

    package: str
    executable: str
    name: str | None = None
    namespace: str = ''
    params: tuple[tuple[str, str], ...] = ()
    """Inline `<param name value>`, in order (values as written, parsed by ROS as YAML)."""
    param_files: tuple[pathlib.Path, ...] = ()
    remaps: tuple[tuple[str, str], ...] = ()
    args: tuple[str, ...] = ()
    """Command-line arguments before `--ros-args` (the `args` attribute, split on spaces)."""

    def parameters(self) -> dict[str, object]:
        """The inline parameters' values, as `ros2 launch` reads them (YAML; '' stays '')."""
        return {key: yaml.safe_load(value) if value.strip() else value
                for key, value in self.params}

    def ros_args(self, inline_params_file: pathlib.Path | None = None) -> list[str]:
        """The `--ros-args` of the command line: name, namespace, parameter files, remaps.

        The inline parameters go in `inline_params_file` (written by the caller with
        `parameters()`), after the node's own parameter files, so they win as in launch.
        """
        items: list[str] = []
        if self.name:
            items += ['-r', f'__node:={self.name}']
        if self.namespace:
            items += ['-r', f'__ns:={self.namespace}']
        for path in (*self.param_files, *([inline_params_file] if inline_params_file else [])):
            items += ['--params-file', str(path)]
        for old, new in self.remaps:
            items += ['-r', f'{old}:={new}']
        return ['--ros-args', *items] if items else []


@dataclasses.dataclass(frozen=True)
class LaunchFile:
    """What a launch file (with its includes) describes."""

    nodes: tuple[LaunchNode, ...]
    env: tuple[tuple[str, str], ...]
    """`<set-env>` values, in order."""
    arguments: tuple[str, ...]
    """The names of the top file's `<arg>`s."""


def find_package_share(package: str) -> pathlib.Path:
    """`$(find-pkg-share package)`: <prefix>/share/<package> on AMENT_PREFIX_PATH."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix and (pathlib.Path(prefix) / 'share' / package / 'package.xml').is_file():
            return pathlib.Path(prefix) / 'share' / package
    raise LaunchError(f'package {package!r} not found on AMENT_PREFIX_PATH (run make setup '
                      'and source scripts/env.sh)')


def load_launch(path: str | os.PathLike, args: Mapping[str, object] | None = None
                ) -> LaunchFile:
    """Read a launch file with argument values (strings; booleans as 'true'/'false')."""
    path = pathlib.Path(path)
    given = {k: _text(v) for k, v in (args or {}).items()}
    reader = _Reader()
    arguments = reader.read_file(path, given, top=True)
    return LaunchFile(tuple(reader.nodes), tuple(reader.env), tuple(arguments))


def _text(value: object) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


class _Reader:
    def __init__(self) -> None:
        self.nodes: list[LaunchNode] = []
        self.env: list[tuple[str, str]] = []

    def read_file(self, path: pathlib.Path, given: dict[str, str], top: bool = False
                  ) -> list[str]:
        try:
            root = ElementTree.parse(path).getroot()
        except (OSError, ElementTree.ParseError) as exc:
            raise LaunchError(f'{path}: {exc}') from None
        if root.tag != 'launch':
            raise LaunchError(f'{path}: the root element is <{root.tag}>, not <launch>')
        scope = _Scope(path, dict(given))
        declared = [e.get('name') for e in root if e.tag == 'arg']
        unknown = sorted(set(given) - set(declared))
        if unknown and top:
            raise LaunchError(f'{path.name} has no argument(s) {unknown}; it takes: '
                              f'{", ".join(declared)}')
        self._children(root, scope)
        return declared

    def _children(self, element: ElementTree.Element, scope: _Scope) -> None:
        for child in element:
            if not scope.condition(child):
                continue
            handler = getattr(self, '_' + child.tag.replace('-', '_'), None)
            if handler is None:
                raise LaunchError(f'{scope.path.name}: <{child.tag}> is not in the subset of '
                                  'the launch XML this reader understands (see '
                                  'dock_sim.launch_xml)')
            handler(child, scope)

    def _arg(self, e: ElementTree.Element, scope: _Scope) -> None:
        name = scope.required(e, 'name')
        if name not in scope.vars:
            if e.get('default') is None:
                raise LaunchError(f'{scope.path.name}: argument {name!r} has no default and '
                                  'none was given')
            scope.vars[name] = scope.sub(e.get('default'))

    def _let(self, e: ElementTree.Element, scope: _Scope) -> None:
        scope.vars[scope.required(e, 'name')] = scope.sub(scope.required(e, 'value'))

    def _set_env(self, e: ElementTree.Element, scope: _Scope) -> None:
        self.env.append((scope.required(e, 'name'), scope.sub(scope.required(e, 'value'))))

    def _group(self, e: ElementTree.Element, scope: _Scope) -> None:
        self._children(e, _Scope(scope.path, dict(scope.vars)))

    def _include(self, e: ElementTree.Element, scope: _Scope) -> None:
        path = pathlib.Path(scope.sub(scope.required(e, 'file')))
        given = {}
        for child in e:
            if child.tag != 'arg':
                raise LaunchError(f'{scope.path.name}: <include> takes only <arg> children, '
                                  f'got <{child.tag}>')
            if scope.condition(child):
                given[scope.required(child, 'name')] = scope.sub(scope.required(child, 'value'))
        # An include sees the includer's variables; the arguments given to it override them.
        self.read_file(path, {**scope.vars, **given})

    def _node(self, e: ElementTree.Element, scope: _Scope) -> None:
        params, files, remaps = [], [], []
        for child in e:
            if not scope.condition(child):
                continue
            if child.tag == 'param':
                if child.get('from') is not None:
                    files.append(pathlib.Path(scope.sub(child.get('from'))))
                else:
                    params.append((scope.required(child, 'name'),
                                   scope.sub(scope.required(child, 'value'))))
            elif child.tag == 'remap':
                remaps.append((scope.sub(scope.required(child, 'from')),
                               scope.sub(scope.required(child, 'to'))))
            else:
                raise LaunchError(f'{scope.path.name}: <node> takes <param> and <remap>, got '
                                  f'<{child.tag}>')
        namespace = scope.sub(e.get('namespace', '')).strip('/')
        self.nodes.append(LaunchNode(
            package=scope.sub(scope.required(e, 'pkg')),
            executable=scope.sub(scope.required(e, 'exec')),
            name=scope.sub(e.get('name')) if e.get('name') else None,
            namespace='/' + namespace if namespace else '', params=tuple(params),
            param_files=tuple(files), remaps=tuple(remaps),
            args=tuple(scope.sub(e.get('args', '')).split())))


class _Scope:
    def __init__(self, path: pathlib.Path, variables: dict[str, str]) -> None:
        self.path = path
        self.vars = variables

    def required(self, e: ElementTree.Element, attribute: str) -> str:
        value = e.get(attribute)
        if value is None:
            raise LaunchError(f'{self.path.name}: <{e.tag}> needs the attribute {attribute!r}')
        return value

    def condition(self, e: ElementTree.Element) -> bool:
        for attribute, wanted in (('if', True), ('unless', False)):
            if e.get(attribute) is not None:
                value = self.sub(e.get(attribute)).strip().lower()
                if value not in _TRUE + _FALSE:
                    raise LaunchError(f'{self.path.name}: {attribute}={value!r} on <{e.tag}> '
                                      'is neither true nor false')
                if (value in _TRUE) != wanted:
                    return False
        return True

    def sub(self, text: str) -> str:
        def replace(match: re.Match) -> str:
            kind, words = match.group(1), match.group(2).split()
            if kind == 'var' and len(words) == 1:
                if words[0] not in self.vars:
                    raise LaunchError(f'{self.path.name}: $(var {words[0]}) is not defined')
                return self.vars[words[0]]
            if kind == 'env' and len(words) in (1, 2):
                value = os.environ.get(words[0])
                if value is None and len(words) == 1:
                    raise LaunchError(f'{self.path.name}: environment variable {words[0]} is '
                                      'not set')
                return value if value is not None else words[1]
            if kind == 'find-pkg-share' and len(words) == 1:
                return str(find_package_share(words[0]))
            if kind == 'dirname' and not words:
                return str(self.path.parent)
            raise LaunchError(f'{self.path.name}: the substitution {match.group(0)} is not '
                              'understood here')
        # Substitutions nest ($(find-pkg-share $(var pkg))): replace innermost first.
        previous = None
        while previous != text:
            previous, text = text, _SUBSTITUTION.sub(replace, text)
        return text

