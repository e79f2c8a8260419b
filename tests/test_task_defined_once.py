"""Table IV is defined once: no package but dock_task gives its constants a value."""

from __future__ import annotations

import ast
import dataclasses
import pathlib

from dock_task.starts import StartDistribution
from dock_task.task import Control, Search, TaskConfig

SRC = pathlib.Path(__file__).resolve().parents[1] / 'src'
NAMES = {f.name for cls in (TaskConfig, Control, Search, StartDistribution)
         for f in dataclasses.fields(cls)}


def test_only_dock_task_assigns_table_iv_constants() -> None:
    """No class or module outside dock_task assigns a value to a Table IV field name."""
    offenders = []
    for path in SRC.glob('*/*/*.py'):
        if path.parts[-3] == 'dock_task':
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            targets = []
            if isinstance(node, ast.AnnAssign) and node.value is not None:
                targets = [node.target]
            elif isinstance(node, ast.Assign):
                targets = node.targets
            for target in targets:
                if isinstance(target, ast.Name) and target.id in NAMES:
                    offenders.append(f'{path.relative_to(SRC)}:{node.lineno} {target.id}')
    assert not offenders, offenders
