"""The README says what is so: its tables against the built workspace and the running nodes.

- the package table names every package of src/ and exactly the executables each installs;
- every `install/<pkg>/lib/<pkg>/<exe>` path the README shows exists;
- every parameter of the parameter table is declared by its node (each node is started as a
  process and asked over its `list_parameters` service, as `ros2 param list` would);
- the learner names are dock_learning's, and every one of them is explained;
- TrialEvent.msg defines every outcome the code has, and the README names each constant;
- no link of README.md or docs/ points at a missing file or outside the repository;
- every script's --help works.
"""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import pytest
from dock_interfaces.msg import TrialEvent
from rcl_interfaces.srv import ListParameters

from dock_task.task import Outcome
from graph_harness import Graph, ROOT

README = (ROOT / 'README.md').read_text()
SCRIPTS = ROOT / 'scripts'


def _section(title: str) -> str:
    """The text of a README section (up to the next heading of the same or a higher level)."""
    match = re.search(rf'^(#+) {re.escape(title)}\s*$', README, re.M)
    assert match, f'README has no section {title!r}'
    level = len(match.group(1))
    rest = README[match.end():]
    end = re.search(rf'^#{{1,{level}}} ', rest, re.M)
    return rest[:end.start()] if end else rest


def _table(text: str) -> list[list[str]]:
    """The rows of the first Markdown table in text, as cells, header and rule dropped."""
    lines = text.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith('|'))
    rows = []
    for line in lines[first:]:
        if not line.startswith('|'):
            break
        rows.append(line)
    return [[cell.strip() for cell in row.strip('|').split('|')] for row in rows[2:]]


def _names(cell: str) -> list[str]:
    return re.findall(r'`([A-Za-z_][\w]*)`', cell)


def _package_table() -> dict[str, list[str]]:
    return {_names(row[0])[0]: _names(row[2]) for row in _table(_section('Packages'))}


def _installed(package: str) -> set[str]:
    lib = ROOT / 'install' / package / 'lib' / package
    return {p.name for p in lib.iterdir() if p.is_file()} if lib.is_dir() else set()


def test_package_table_lists_every_package_and_executable() -> None:
    """Each package of src/ is a row, with exactly the executables it installs."""
    table = _package_table()
    packages = {p.parent.name for p in (ROOT / 'src').glob('*/package.xml')}
    assert set(table) == packages
    for package, executables in table.items():
        assert set(executables) == _installed(package), package


def test_every_install_path_in_the_readme_exists() -> None:
    """Each `install/<pkg>/lib/<pkg>/<exe>` of the README is an installed executable."""
    paths = set(re.findall(r'install/(\w+)/lib/(\w+)/(\w+)', README))
    assert paths
    missing = [f'install/{p}/lib/{q}/{e}' for p, q, e in paths
               if p != q or e not in _installed(p)]
    assert not missing


def _parameter_table() -> dict[str, set[str]]:
    table: dict[str, set[str]] = {}
    for row in _table(_section('Parameters that outside tools set')):
        node = _names(row[0])[0] if _names(row[0]) else row[0]
        table.setdefault(node, set()).update(_names(row[1]))
    return table


def _declared(graph: Graph, package: str, executable: str) -> set[str]:
    before = {name for name, _ in graph.node.get_node_names_and_namespaces()}
    process = graph.start(package, executable)
    found: list[str] = []

    def started() -> bool:
        found[:] = [f'{ns.rstrip("/")}/{name}' for name, ns in
                    graph.node.get_node_names_and_namespaces() if name not in before]
        return bool(found) or process.poll() is not None

    graph.spin_until(started, 30.0, f'{executable} on the graph')
    assert found, f'{executable} exited\n{graph.logs()}'
    client = graph.node.create_client(ListParameters, f'{found[0]}/list_parameters')
    graph.spin_until(client.service_is_ready, 30.0, f'{found[0]}/list_parameters')
    future = client.call_async(ListParameters.Request())
    graph.spin_until(future.done, 30.0, f'{executable} listing its parameters')
    return set(future.result().result.names)


def test_parameter_table_names_only_declared_parameters(graph: Graph) -> None:
    """Each node of the parameter table, started as a process, declares every name given."""
    table = _parameter_table()
    owners = {exe: package for package, exes in _package_table().items() for exe in exes}
    common = table.pop('all')
    assert common == {'use_sim_time'}
    assert table, 'no node in the parameter table'
    undeclared = {}
    for executable, names in table.items():
        assert executable in owners, f'{executable} is in no package'
        declared = _declared(graph, owners[executable], executable)
        assert 'use_sim_time' in declared
        if names - declared:
            undeclared[executable] = sorted(names - declared)
    assert not undeclared, f'README parameters that the nodes do not declare: {undeclared}'


def test_learner_names_are_dock_learnings() -> None:
    """The learner-name table lists exactly dock_learning's algorithms."""
    from dock_learning.algorithms import ALGORITHMS  # noqa: PLC0415 (a package's core)
    names = {_names(row[0])[0] for row in _table(_section('Learner names'))}
    assert names == set(ALGORITHMS)


def test_trial_event_defines_every_outcome_and_the_readme_names_them() -> None:
    """Each dock_task Outcome is a TrialEvent constant of the same value, named in the README."""
    for name, member in Outcome.__members__.items():
        if name == 'RUNNING':  # STARTED's other name: one value, one constant
            continue
        assert getattr(TrialEvent, f'OUTCOME_{name}') == int(member), name
    constants = [c for c in dir(TrialEvent) if c.startswith('OUTCOME_')]
    assert {getattr(TrialEvent, c) for c in constants} == {int(m) for m in Outcome}
    messages = _section('Messages')
    assert [c for c in constants if f'`{c}`' not in messages] == []


def _documents() -> list[pathlib.Path]:
    return [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md')),
            *sorted((ROOT / 'bags').glob('*.md'))]


def _links(text: str) -> list[str]:
    targets = re.findall(r'\]\(([^)\s]+)(?:\s+"[^"]*")?\)', text)
    targets += re.findall(r'<img[^>]*\ssrc="([^"]+)"', text)
    return [t for t in targets if not re.match(r'[a-z]+://|mailto:|#', t)]


@pytest.mark.parametrize('document', _documents(), ids=lambda p: p.name)
def test_links_point_at_files_of_the_repository(document: pathlib.Path) -> None:
    """Every relative link resolves to a file or folder inside the repository."""
    bad = []
    for target in _links(document.read_text()):
        path = (document.parent / target.split('#')[0]).resolve()
        if not path.is_relative_to(ROOT) or not path.exists():
            bad.append(target)
    assert not bad, f'{document.name}: {bad}'


def test_the_link_check_can_fail(tmp_path: pathlib.Path) -> None:
    """The link pattern finds Markdown and HTML links, and leaves web addresses out."""
    text = ('[a](docs/x.md) ![b](../outside.png "t") <img src="docs/y.gif" width="5"> '
            '[c](https://example.org/z)')
    assert _links(text) == ['docs/x.md', '../outside.png', 'docs/y.gif']


def _scripts_with_options() -> list[pathlib.Path]:
    return [p for p in sorted(SCRIPTS.glob('*.py')) if "__name__ == '__main__'" in p.read_text()]


@pytest.mark.parametrize('script', _scripts_with_options(), ids=lambda p: p.name)
def test_script_help_works(script: pathlib.Path) -> None:
    """`python scripts/<name>.py --help` prints its usage and exits 0."""
    result = subprocess.run([sys.executable, str(script), '--help'], cwd=ROOT,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith('usage:')


def test_demo_help_works_from_a_fresh_shell() -> None:
    """scripts/run_demo.sh --help and python3 scripts/demo.py --help need no sourced shell."""
    env = {'PATH': '/usr/local/bin:/usr/bin:/bin', 'HOME': '/root'}
    for argv in (['scripts/run_demo.sh', '--help'], ['python3', 'scripts/demo.py', '--help']):
        result = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True,
                                timeout=60)
        assert result.returncode == 0, result.stderr
        text = ' '.join(result.stdout.split())
        assert '--algorithm' in text and '(default: lspi_plus_known_task)' in text
