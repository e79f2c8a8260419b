"""State features for the linear Q-functions of LSPI and LSPI+ (Eq. 1).

A basis maps a batch of states, shape (n, d), to features psi, shape (n, k). The state-action
features of Eq. 1 are psi(s) placed in the block of action a of a vector of length |A| k, the
usual LSPI construction, so every basis here is k features "per action".

States are first scaled to the unit box [0, 1]^d by the state-space bounds and clipped there,
which keeps polynomials well conditioned (Section IV.A: the instability of polynomial bases
"can be solved by scaling the values of phi").
"""

from __future__ import annotations

import itertools
from typing import Protocol

import numpy as np

from dock_task.grids import BinGrid, Grid, GridError

from dock_learning.errors import ConfigError

__all__ = [
    'BASES', 'Basis', 'BinLevels', 'GaussianRBF', 'Grid', 'PaperPolynomial', 'Polynomial',
    'Tabular', 'TileCoding', 'make_basis',
]


class Basis(Protocol):
    """What LSPI needs of a basis."""

    n_features: int
    """k, the number of features per action."""

    def __call__(self, states: np.ndarray) -> np.ndarray:
        """Return the features psi(s) of states (n, d) as an (n, k) array."""


def _unit(states: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    return np.clip((np.atleast_2d(states) - low) / (high - low), 0.0, 1.0)


class PaperPolynomial:
    """Eq. 3 literally: phi_0 = 1, phi_i = phi_(i-1) * 10 s / S, i = 1..k-1.

    s is read as the index of the state on the paper's grid (alpha slowest, so the index
    mostly follows alpha) and S as the number of grid states; see docs/algorithms.md.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, order: int = 4,
                 points: tuple[int, ...] = (17, 16)) -> None:
        self.grid = Grid(low, high, points)
        self.n_features = order + 1

    def __call__(self, states: np.ndarray) -> np.ndarray:
        x = 10.0 * self.grid.index(states) / self.grid.n_cells
        return x[:, None] ** np.arange(self.n_features)


class Polynomial:
    """Every monomial of the scaled state (in [-1, 1]) of total degree <= degree."""

    def __init__(self, low: np.ndarray, high: np.ndarray, degree: int = 4) -> None:
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        d = self.low.size
        self.powers = np.array([p for p in itertools.product(range(degree + 1), repeat=d)
                                if sum(p) <= degree])
        self.n_features = len(self.powers)

    def __call__(self, states: np.ndarray) -> np.ndarray:
        x = 2.0 * _unit(states, self.low, self.high) - 1.0
        return np.prod(x[:, None, :] ** self.powers[None], axis=2)


class GaussianRBF:
    """A constant plus Gaussians on a regular grid of centres; width in grid spacings."""

    def __init__(self, low: np.ndarray, high: np.ndarray, centres: tuple[int, ...] = (9, 7),
                 width: float = 1.0) -> None:
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        axes = [np.linspace(0.0, 1.0, c) for c in centres]
        self.centres = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing='ij')], axis=1)
        self.inv_width = np.array([(c - 1) / width for c in centres])
        self.n_features = len(self.centres) + 1

    def __call__(self, states: np.ndarray) -> np.ndarray:
        x = _unit(states, self.low, self.high)
        z = (x[:, None, :] - self.centres[None]) * self.inv_width
        rbf = np.exp(-0.5 * np.sum(z * z, axis=2))
        return np.concatenate([np.ones((len(x), 1)), rbf], axis=1)


class TileCoding:
    """Binary tile coding: `tilings` grids of `tiles` tiles, offset diagonally."""

    def __init__(self, low: np.ndarray, high: np.ndarray, tiles: tuple[int, ...] = (8, 6),
                 tilings: int = 8) -> None:
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.tiles = np.asarray(tiles, dtype=np.int64)
        self.tilings = tilings
        # One extra tile per dimension so every offset tiling still covers the box.
        self.shape = tuple(self.tiles + 1)
        self.per_tiling = int(np.prod(self.shape))
        self.offsets = np.arange(tilings)[:, None] / tilings * np.ones(self.low.size)
        self.n_features = tilings * self.per_tiling

    def __call__(self, states: np.ndarray) -> np.ndarray:
        x = _unit(states, self.low, self.high) * self.tiles
        n = len(x)
        out = np.zeros((n, self.n_features))
        for t in range(self.tilings):
            i = np.minimum(np.floor(x + self.offsets[t]).astype(np.int64), self.tiles)
            flat = np.ravel_multi_index(tuple(i.T), self.shape)
            out[np.arange(n), t * self.per_tiling + flat] = 1.0
        return out


class Tabular:
    """One indicator per cell of a grid: LSPI on these is exact tabular policy iteration.

    reading is one of dock_task.grids': 'nearest' (each state to the nearest of `cells` sample
    points per dimension) or 'bins' (`cells` equal bins per dimension, edges on the multiples
    of the spacing). The defaults are Table IV's 10 deg x 0.2 m on the dock's box: 17 x 16
    points, or 16 x 15 bins with alpha = 0 an edge; another box gets a grid of the same shape.
    """

    CELLS = {'nearest': (17, 16), 'bins': (16, 15)}

    def __init__(self, low: np.ndarray, high: np.ndarray, reading: str = 'nearest',
                 cells: tuple[int, ...] | None = None) -> None:
        if reading not in self.CELLS:
            raise ConfigError(f'unknown grid reading {reading!r}; known: {sorted(self.CELLS)}')
        cells = self.CELLS[reading] if cells is None else tuple(cells)
        try:
            self.grid = (BinGrid if reading == 'bins' else Grid)(low, high, cells)
        except GridError as e:
            raise ConfigError(f'tabular basis: {e}') from e
        self.n_features = self.grid.n_cells

    def __call__(self, states: np.ndarray) -> np.ndarray:
        idx = self.grid.index(states)
        out = np.zeros((len(idx), self.n_features))
        out[np.arange(len(idx)), idx] = 1.0
        return out


class BinLevels:
    """Indicators of equal bins at several resolutions, summed: coarse levels generalise.

    Each level is a BinGrid of the given bins per dimension over the box; an even count on a
    box symmetric about alpha = 0 (as the dock's) makes 0 an edge of every level, so no
    feature mixes a square on the left with one on the right. The finest level resolves what
    the data resolve; a cell no sample visited gets the value of the coarser bins around it.
    The default levels on the dock's box: Table IV's bins (10 deg x 0.2 m) and the side the
    square is on (alpha < 0 or > 0) at any distance, what the policy mostly depends on.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray,
                 levels: tuple[tuple[int, ...], ...] = ((16, 15), (2, 1))) -> None:
        try:
            self.grids = [BinGrid(low, high, tuple(level)) for level in levels]
        except GridError as e:
            raise ConfigError(f'bin_levels basis: {e}') from e
        self.offsets = np.cumsum([0] + [g.n_cells for g in self.grids])
        self.n_features = int(self.offsets[-1])

    def __call__(self, states: np.ndarray) -> np.ndarray:
        states = np.atleast_2d(states)
        out = np.zeros((len(states), self.n_features))
        rows = np.arange(len(states))
        for grid, offset in zip(self.grids, self.offsets):
            out[rows, offset + grid.index(states)] = 1.0
        return out


BASES = {
    'paper': PaperPolynomial,
    'poly': Polynomial,
    'rbf': GaussianRBF,
    'tiles': TileCoding,
    'tabular': Tabular,
    'bin_levels': BinLevels,
}


def make_basis(name: str, low: np.ndarray, high: np.ndarray, **options) -> Basis:
    """Build the basis called name over the state box [low, high]."""
    if name not in BASES:
        raise ConfigError(f'unknown basis {name!r}; known: {sorted(BASES)}')
    low, high = np.asarray(low, float), np.asarray(high, float)
    if low.shape != high.shape or low.ndim != 1 or not (high > low).all():
        raise ConfigError(f'state bounds must be 1-D with high > low, got {low} and {high}')
    return BASES[name](low, high, **options)
