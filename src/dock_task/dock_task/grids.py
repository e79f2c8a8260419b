"""Readings of Table IV's "Alpha sampled every 10 degrees, Distance sampled every 0.2 meter".

Two readings, each a way to map a state to a cell:
- `BinGrid`, the bin reading: cells are the intervals between the multiples of the sampling
  step, so with the dock's bounds and (16, 15) bins the edges are alpha = -80, -70, ..., 80 deg
  (0 an edge) and distance = 0, 0.2, ..., 3 m. The goal's +-5 deg is half of the two cells
  beside alpha = 0, which tell a left from a right bearing.
- `Grid`, the nearest-point reading: each state goes to the nearest of the sample points
  alpha = -80, -70, ..., 80, distance = 0, 0.2, ..., 3 ((17, 16) points); the cell around
  alpha = 0 then spans exactly the goal's +-5 deg, so a policy constant on a cell cannot turn
  toward the square where docking is decided.

`make_grid(reading, low, high)` builds either over a state box with Table IV's spacing.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ['BinGrid', 'GRID_READINGS', 'Grid', 'GridError', 'make_grid']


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


class BinGrid:
    """Equal bins over the state box, edges on low + k * step; each state in its bin."""

    def __init__(self, low: np.ndarray, high: np.ndarray, bins: tuple[int, ...]) -> None:
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        self.points = np.asarray(bins, dtype=np.int64)
        if self.points.shape != self.low.shape or (self.points < 1).any():
            raise GridError(f'grid bins {bins} must give at least 1 bin for each of the '
                            f'{self.low.size} state dimensions')
        self.step = (self.high - self.low) / self.points
        self.n_cells = int(np.prod(self.points))
        self._dims = list(zip(self.low.tolist(), self.step.tolist(),
                              (self.points - 1).tolist(), self.points.tolist()))

    def index(self, states: np.ndarray) -> np.ndarray:
        """Flat cell index of each state, the first dimension varying slowest."""
        i = np.floor((np.atleast_2d(states) - self.low) / self.step).astype(np.int64)
        i = np.clip(i, 0, self.points - 1)
        return np.ravel_multi_index(tuple(i.T), tuple(self.points))

    def index_one(self, state: np.ndarray) -> int:
        """index() of one state, in plain Python (numpy's per-call cost dominates one state)."""
        flat = 0
        for x, (low, step, top, points) in zip(state.tolist(), self._dims):
            flat = flat * points + min(max(math.floor((x - low) / step), 0), top)
        return flat

    def centres(self) -> np.ndarray:
        """The centre of every cell, (n_cells, d), in the order of index()."""
        axes = [self.low[j] + self.step[j] * (np.arange(p) + 0.5)
                for j, p in enumerate(self.points)]
        return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing='ij')], axis=1)


GRID_READINGS = ('bins', 'nearest')
"""The readings make_grid knows: Table IV's sampling as bins, or as nearest sample points."""


def make_grid(reading: str, low: np.ndarray, high: np.ndarray,
              alpha_step_deg: float = 10.0, distance_step_m: float = 0.2) -> BinGrid | Grid:
    """The grid of a reading over the (alpha, distance) box [low, high], Table IV's spacing."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    spans = [(high[0] - low[0]) / math.radians(alpha_step_deg),
             (high[1] - low[1]) / distance_step_m]
    counts = tuple(int(round(s)) for s in spans)
    if any(abs(s - c) > 1e-6 for s, c in zip(spans, counts)):
        raise GridError(f'the box {low} .. {high} is not a whole number of '
                        f'{alpha_step_deg} deg x {distance_step_m} m cells')
    if reading == 'bins':
        return BinGrid(low, high, counts)
    if reading == 'nearest':
        return Grid(low, high, tuple(c + 1 for c in counts))
    raise GridError(f'unknown grid reading {reading!r}; known: {", ".join(GRID_READINGS)}')
