"""Fixtures shared by the graph-level tests."""

from __future__ import annotations

import pathlib
from typing import Iterator

import pytest

from graph_harness import Graph


@pytest.fixture
def graph(tmp_path: pathlib.Path) -> Iterator[Graph]:
    """A graph in a ROS domain of its own; every process it started is stopped afterwards."""
    g = Graph(tmp_path)
    try:
        yield g
    finally:
        g.close()
