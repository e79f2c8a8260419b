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

from dock_task.grids import Grid

from dock_learning.errors import ConfigError

__all__ = [
    'BASES', 'Basis', 'GaussianRBF', 'Grid', 'PaperPolynomial', 'Polynomial', 'Tabular',
    'TileCoding', 'make_basis',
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
    """One indicator per cell of a grid: LSPI on these is exact tabular policy iteration."""

    def __init__(self, low: np.ndarray, high: np.ndarray,
                 points: tuple[int, ...] = (17, 16)) -> None:
        self.grid = Grid(low, high, points)
        self.n_features = self.grid.n_cells

    def __call__(self, states: np.ndarray) -> np.ndarray:
        idx = self.grid.index(states)
        out = np.zeros((len(idx), self.n_features))
        out[np.arange(len(idx)), idx] = 1.0
        return out


BASES = {
    'paper': PaperPolynomial,
    'poly': Polynomial,
    'rbf': GaussianRBF,
    'tiles': TileCoding,
    'tabular': Tabular,
}


def make_basis(name: str, low: np.ndarray, high: np.ndarray, **options) -> Basis:
    """Build the basis called name over the state box [low, high]."""
    if name not in BASES:
        raise ConfigError(f'unknown basis {name!r}; known: {sorted(BASES)}')
    low, high = np.asarray(low, float), np.asarray(high, float)
    if low.shape != high.shape or low.ndim != 1 or not (high > low).all():
        raise ConfigError(f'state bounds must be 1-D with high > low, got {low} and {high}')
    return BASES[name](low, high, **options)
