"""Readings of Table IV's "Alpha sampled every 10 degrees, Distance sampled every 0.2 meter".

`Grid` is the nearest-point reading: a regular grid of sample points over the state box, each
state mapped to the cell of its nearest point. With the dock's bounds and (17, 16) points this
is alpha every 10 deg from -80 to 80 and distance every 0.2 m from 0 to 3; the cell around
alpha = 0 then spans exactly the goal's +-5 deg.
"""

from __future__ import annotations

import numpy as np

__all__ = ['Grid', 'GridError']


class GridError(ValueError):
    """A grid's configuration is not usable."""


class Grid:
    """A regular grid of sample points over the state box, each state mapped to its nearest."""

    def __init__(self, low: np.ndarray, high: np.ndarray, points: tuple[int, ...]) -> None:
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        self.points = np.asarray(points, dtype=np.int64)
        if self.points.shape != self.low.shape or (self.points < 2).any():
            raise GridError(f'grid points {points} must give at least 2 points for each of '
                            f'the {self.low.size} state dimensions')
        self.step = (self.high - self.low) / (self.points - 1)
        self.n_cells = int(np.prod(self.points))
        self._dims = list(zip(self.low.tolist(), self.step.tolist(),
                              (self.points - 1).tolist(), self.points.tolist()))

    def index(self, states: np.ndarray) -> np.ndarray:
        """Flat cell index of each state, the first dimension varying slowest."""
        i = np.rint((np.atleast_2d(states) - self.low) / self.step).astype(np.int64)
        i = np.clip(i, 0, self.points - 1)
        return np.ravel_multi_index(tuple(i.T), tuple(self.points))

    def index_one(self, state: np.ndarray) -> int:
        """index() of one state, in plain Python (numpy's per-call cost dominates one state)."""
        flat = 0
        for x, (low, step, top, points) in zip(state.tolist(), self._dims):
            flat = flat * points + min(max(round((x - low) / step), 0), top)
        return flat

    def centres(self) -> np.ndarray:
        """The sample point of every cell, (n_cells, d), in the order of index()."""
        axes = [self.low[j] + self.step[j] * np.arange(p) for j, p in enumerate(self.points)]
        return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing='ij')], axis=1)
