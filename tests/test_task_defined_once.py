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
    """No module outside dock_task gives a Table IV field a number of its own.

    A field named like one of Table IV's that takes its value from dock_task (or from another
    name) is a use, not a definition; a literal number there is a second definition.
    """
    offenders = []
    for path in SRC.glob('*/*/*.py'):
        if path.parts[-3] == 'dock_task':
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            targets = []
            if isinstance(node, ast.AnnAssign) and _literal(node.value):
                targets = [node.target]
            elif isinstance(node, ast.Assign) and _literal(node.value):
                targets = node.targets
            for target in targets:
                if isinstance(target, ast.Name) and target.id in NAMES:
                    offenders.append(f'{path.relative_to(SRC)}:{node.lineno} {target.id}')
    assert not offenders, offenders


def _literal(value: ast.expr | None) -> bool:
    """A number written out (5.0, -50.0, (1.2, 2.6)), not a value taken from elsewhere."""
    if isinstance(value, ast.UnaryOp):
        value = value.operand
    if isinstance(value, ast.Tuple):
        return bool(value.elts) and all(_literal(v) for v in value.elts)
    return isinstance(value, ast.Constant) and isinstance(value.value, (int, float)) and (
        not isinstance(value.value, bool))
