"""The optimal-policy ceiling and the oracle controller."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dock_sim.ceiling import (_interpolate, ceiling, evaluate_policy, grid_ceiling,
                              GridPolicy, random_policy, toward_square)
from dock_task.grids import make_grid
from dock_sim.world import Outcome, WorldConfig


@pytest.fixture(scope='module')
def default_ceiling():
    """The ceiling of the default task, solved once for the module."""
    return ceiling(WorldConfig(), trials=4000)


def test_interpolation_is_exact_on_a_plane() -> None:
    """Bilinear interpolation reproduces a linear function between grid points."""
    xs, ys = np.linspace(-1, 1, 5), np.linspace(0, 3, 7)
    table = 2 * xs[:, None] - 3 * ys[None, :] + 1
    x, y = np.array([-0.9, 0.13, 0.77]), np.array([0.2, 1.55, 2.9])
    np.testing.assert_allclose(_interpolate(table, xs, ys, x, y), 2 * x - 3 * y + 1)


def test_oracle_beats_turning_toward_the_square(default_ceiling) -> None:
    """The optimal policy docks more often than the obvious controller, and nearly always."""
    toward = np.mean(evaluate_policy(toward_square, trials=4000) == Outcome.DOCKED)
    assert default_ceiling.success > toward + 0.03
    assert default_ceiling.success >= 0.97


def test_model_agrees_with_the_simulator(default_ceiling) -> None:
    """The dynamic programme's predicted success matches the simulated one within 2 points."""
    assert default_ceiling.model_success == pytest.approx(default_ceiling.success, abs=0.02)
    assert 0 < default_ceiling.ci95 < 0.01


def test_head_on_starts_always_dock() -> None:
    """Noise-free starts facing the square make a ceiling of exactly 1."""
    config = dataclasses.replace(WorldConfig(), speed_noise=0.0, turn_noise=0.0,
                                 start_alpha_deg=0.0)
    assert ceiling(config, trials=500, alpha_step_deg=2.0, distance_step_m=0.05).success == 1.0


def test_grid_policy_acts_on_single_and_batched_observations(default_ceiling) -> None:
    """The oracle takes one observation or a batch, and turns toward a far square."""
    policy: GridPolicy = default_ceiling.policy
    assert policy(np.array([math.radians(40), 2.5])).tolist() == [0]
    assert policy(np.array([[math.radians(-40), 2.5], [math.radians(40), 2.5]])).tolist() == [
        1, 0]


def test_the_bin_reading_admits_a_far_better_cell_policy_than_the_nearest(
        default_ceiling) -> None:
    """Best policies constant on cells: bins reach 0.85+, nearest points stay near half.

    The nearest-point cell around alpha = 0 spans the goal's +-5 deg, so one action there
    turns half of the arrivals away from the square.
    """
    config = WorldConfig()
    found = {r: grid_ceiling(config, r, default_ceiling.policy, trials=600, rounds=1,
                             final_trials=3000) for r in ('bins', 'nearest')}
    assert found['bins'].success >= 0.85
    assert found['nearest'].success <= 0.6
    assert found['bins'].success <= default_ceiling.success + 0.01
    grid = make_grid('bins', config.observation_low, config.observation_high)
    assert found['bins'].table.shape == (grid.n_cells,)
    assert found['bins'].projected_success > 0.8


def test_a_random_policy_rarely_docks() -> None:
    """Uniformly random turns dock a few percent of the default world's trials."""
    rate = np.mean(evaluate_policy(random_policy(0), trials=4000) == Outcome.DOCKED)
    assert 0.0 < rate < 0.05


def test_a_finer_grid_has_cells_of_its_own_step_and_allows_no_less(default_ceiling) -> None:
    """grid_ceiling on 5 deg bins builds that grid, and its best policy is no worse.

    Every policy on the 10 deg bins is also one on the 5 deg bins (each 10 deg bin is two
    5 deg ones), so the finer grid's best can only be lower by the search's noise.
    """
    config = WorldConfig()
    runs = {step: grid_ceiling(config, 'bins', default_ceiling.policy, trials=600, rounds=1,
                               final_trials=3000, alpha_step_deg=step) for step in (10.0, 5.0)}
    fine = make_grid('bins', config.observation_low, config.observation_high, 5.0)
    assert runs[5.0].table.shape == (fine.n_cells,) == (2 * runs[10.0].table.size,)
    assert runs[5.0].success >= runs[10.0].success - 0.02
