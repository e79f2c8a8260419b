"""The tests' setup: single-threaded BLAS (see dock_learning/__init__.py for why), the toy env."""

import os
import pathlib

import pytest

for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')


@pytest.fixture
def toy_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make `toy_env` importable, as the workers (forked) will see it too."""
    monkeypatch.syspath_prepend(str(pathlib.Path(__file__).resolve().parent))
