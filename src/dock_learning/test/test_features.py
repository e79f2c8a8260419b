"""The bases: the paper's grid and Eq. 3, and the better bases' shapes and values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dock_learning.errors import ConfigError
from dock_learning.features import Grid, make_basis

LOW = np.array([-math.radians(80), 0.0])
HIGH = np.array([math.radians(80), 3.0])


def test_paper_grid_samples_alpha_every_10_deg_and_distance_every_02_m() -> None:
    """Table IV's grid: 17 x 16 points; the alpha = 0 cell is the goal's +-5 deg."""
    grid = Grid(LOW, HIGH, (17, 16))
    np.testing.assert_allclose(grid.step, [math.radians(10), 0.2])
    assert grid.n_cells == 272
    at = lambda deg, d: int(grid.index(np.array([math.radians(deg), d]))[0])  # noqa: E731
    assert at(4.9, 1.0) == at(-4.9, 1.0) == 8 * 16 + 5
    assert at(5.1, 1.0) == 9 * 16 + 5
    assert at(-200, 9.0) == 15  # clipped into the box
    np.testing.assert_allclose(grid.centres()[at(10, 0.4)], [math.radians(10), 0.4])


def test_paper_polynomial_is_eq3() -> None:
    """phi_0 = 1 and phi_i = phi_(i-1) * 10 s / S, s the grid index, S the grid size."""
    basis = make_basis('paper', LOW, HIGH)
    s = np.array([[math.radians(10), 0.4]])
    index = 9 * 16 + 2
    x = 10 * index / 272
    np.testing.assert_allclose(basis(s), [[1, x, x ** 2, x ** 3, x ** 4]])


@pytest.mark.parametrize('name, options, k', [
    ('poly', {}, 15), ('poly', {'degree': 2}, 6), ('rbf', {}, 64), ('tiles', {}, 8 * 63),
    ('tabular', {}, 272), ('tabular', {'reading': 'bins'}, 240), ('paper', {'order': 2}, 3),
    ('bin_levels', {}, 240 + 2),
])
def test_bases_have_the_documented_size(name: str, options: dict, k: int) -> None:
    """Feature counts per action: monomials, centres + 1, tilings x tiles, grid cells."""
    basis = make_basis(name, LOW, HIGH, **options)
    psi = basis(np.array([[0.1, 1.0], [-0.3, 2.9]]))
    assert basis.n_features == k and psi.shape == (2, k) and np.isfinite(psi).all()


def test_tile_coding_activates_one_tile_per_tiling_even_at_the_edges() -> None:
    """Every tiling has exactly one active tile, also on the box's upper corner."""
    basis = make_basis('tiles', LOW, HIGH)
    psi = basis(np.array([HIGH, LOW, [0.0, 1.5]]))
    assert (psi.sum(axis=1) == 8).all()


def test_rbf_peaks_at_its_centres() -> None:
    """The first Gaussian is 1 at the box's low corner; the constant is always 1."""
    psi = make_basis('rbf', LOW, HIGH)(LOW[None])
    assert psi[0, 0] == 1.0 and psi[0, 1] == pytest.approx(1.0)


def test_bad_bounds_are_refused() -> None:
    """A box with high <= low is a configuration error."""
    with pytest.raises(ConfigError, match='high > low'):
        make_basis('rbf', HIGH, LOW)


def test_index_one_is_index_for_a_single_state() -> None:
    """The plain-Python index of one state agrees with the batch index, edges and ties too."""
    grid = Grid(LOW, HIGH, (17, 16))
    rng = np.random.default_rng(0)
    states = np.concatenate([rng.uniform(LOW - 0.5, HIGH + 0.5, (500, 2)), grid.centres(),
                             grid.centres() + grid.step / 2])
    assert [grid.index_one(s) for s in states] == grid.index(states).tolist()


def test_tabular_bins_have_alpha_zero_as_an_edge() -> None:
    """The bin reading: bearings just either side of 0 are in different cells.

    Each cell holds the 10 deg from one multiple of 10 to the next, and 0.2 m of distance.
    """
    basis = make_basis('tabular', LOW, HIGH, reading='bins')
    cell = lambda deg, d: int(np.argmax(basis(np.array([[math.radians(deg), d]]))))  # noqa
    assert cell(-0.1, 1.0) != cell(0.1, 1.0)
    assert cell(0.1, 1.0) == cell(9.9, 1.0) != cell(10.1, 1.0)
    assert cell(0.1, 1.01) == cell(0.1, 1.19) != cell(0.1, 1.21)


def test_bin_levels_add_the_side_of_the_square() -> None:
    """One bin of each level is active; the side level is shared by a side at every distance.

    It tells the two sides apart; a side level per distance band, asked for, tells the
    distances apart too.
    """
    basis = make_basis('bin_levels', LOW, HIGH)
    psi = basis(np.radians([[3.0, 0.0], [37.0, 0.0], [3.0, 0.0], [-3.0, 0.0]])
                + [[0.0, 1.1], [0.0, 1.1], [0.0, 2.7], [0.0, 1.1]])
    assert (psi.sum(axis=1) == 2).all()
    fine, side = psi[:, :240], psi[:, 240:]
    assert (fine[0] != fine[1]).any() and (fine[0] != fine[2]).any()
    assert (side[0] == side[1]).all() and (side[0] == side[2]).all()
    assert (side[0] != side[3]).any()
    per_band = make_basis('bin_levels', LOW, HIGH, levels=((16, 15), (2, 15)))
    band = per_band(np.radians([[3.0, 0.0], [3.0, 0.0]]) + [[0.0, 1.1], [0.0, 2.7]])[:, 240:]
    assert (band[0] != band[1]).any()  # the per-band level tells the distances apart


def test_bad_grid_options_are_refused() -> None:
    """An unknown reading or an empty level is a configuration error naming it."""
    with pytest.raises(ConfigError, match="unknown grid reading 'centres'"):
        make_basis('tabular', LOW, HIGH, reading='centres')
    with pytest.raises(ConfigError, match='bin_levels basis'):
        make_basis('bin_levels', LOW, HIGH, levels=((16, 0),))
