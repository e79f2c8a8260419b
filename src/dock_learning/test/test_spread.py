"""dock_learning.spread: bootstraps of trials to 80%, the ordering, a level; reading runs.csv."""

from __future__ import annotations

import numpy as np
import pytest

from dock_learning.spread import (crossing_spread, draw_rows, FIG5_ORDER, in_order, level_share,
                                  order_shares, read_runs)

TRIALS = [0, 5, 10, 15, 20, 25]


def test_identical_runs_cross_where_each_does() -> None:
    """Every draw of identical runs has their mean: the spread is one trial count."""
    run = [0.0, 0.5, 0.85, 0.9, 0.95, 0.9]
    spread = crossing_spread(np.array([run] * 7), TRIALS, sample=5, draws=200)
    assert (spread.low, spread.median, spread.high, spread.never) == (10, 10, 10, 0.0)


def test_a_draw_crosses_only_when_its_mean_does() -> None:
    """Fast runs (1.0 from trial 5) and runs that never learn (0.0), drawn two at a time.

    A draw's mean holds 0.8 only if both runs are fast (a mean of 0.5 otherwise), which a
    quarter of the draws are: so a quarter cross at trial 5 and the rest never do.
    """
    fast, stuck = [0.0] + [1.0] * 5, [0.0] * 6
    spread = crossing_spread(np.array([fast, stuck] * 10), TRIALS, sample=2, draws=4000,
                             seed=3)
    assert spread.low == 5 and spread.median is None and spread.high is None
    assert spread.never == pytest.approx(0.75, abs=0.03)
    again = crossing_spread(np.array([fast, stuck] * 10), TRIALS, sample=2, draws=4000,
                            seed=3)
    assert again == spread


def test_the_spread_widens_with_fewer_runs_per_draw() -> None:
    """Runs that cross at different trials: draws of 2 spread wider than draws of 20."""
    trials = list(range(0, 50, 5))
    cross = np.random.default_rng(0).integers(1, 6, 40)
    success = np.array([[1.0 if i >= c else 0.0 for i in range(len(trials))] for c in cross])
    few = crossing_spread(success, trials, level=0.5, sample=2, draws=2000)
    many = crossing_spread(success, trials, level=0.5, sample=20, draws=2000)
    assert few.never == many.never == 0.0
    assert few.high - few.low > many.high - many.low >= 0


def test_a_bad_shape_is_refused() -> None:
    with pytest.raises(ValueError, match='points'):
        crossing_spread(np.zeros((3, 4)), TRIALS)


def test_in_order_keeps_the_papers_strict_and_non_strict_steps() -> None:
    """Q-learning < Dyna-Q <= Dyna-Q+PS <= Dyna-Q+PS+DE < LSPI <= LSPI+: ties only where <=."""
    assert in_order([0.1, 0.2, 0.2, 0.2, 0.3, 0.3])
    assert not in_order([0.2, 0.2, 0.2, 0.2, 0.3, 0.3])  # Q-learning level with Dyna-Q
    assert not in_order([0.1, 0.2, 0.2, 0.3, 0.3, 0.4])  # LSPI level with Dyna-Q+PS+DE
    assert not in_order([0.1, 0.3, 0.2, 0.3, 0.4, 0.5])  # Dyna-Q above Dyna-Q+PS


def test_order_shares_count_the_draws_in_order() -> None:
    """LSPI's runs dock always or never; every other learner's runs are alike.

    Drawn one seed at a time, a draw is in order exactly when its LSPI run is the one at 1.0
    (above Dyna-Q+PS+DE's 0.3 and level with LSPI+'s 1.0), half the draws; every other pair
    is in order in every draw, Dyna-Q level with Dyna-Q+PS included.
    """
    level = {'q_learning': 0.1, 'dyna_q': 0.2, 'dyna_q_ps': 0.2, 'dyna_q_ps_de': 0.3,
             'lspi_plus': 1.0}
    runs = {n: np.full(10, v) for n, v in level.items()}
    runs['lspi'] = np.array([0.0, 1.0] * 5)
    chain, pairs = order_shares(runs, sample=1, draws=4000, seed=1)
    assert chain == pytest.approx(0.5, abs=0.03)
    assert pairs[:3] == [1.0, 1.0, 1.0] and pairs[4] == 1.0
    assert pairs[3] == pytest.approx(chain)
    assert len(pairs) == len(FIG5_ORDER) - 1
    assert order_shares(runs, sample=1, draws=4000, seed=1) == (chain, pairs)


def test_order_shares_refuse_a_missing_learner() -> None:
    runs = {n: np.ones(3) for n, _ in FIG5_ORDER if n != 'dyna_q'}
    with pytest.raises(ValueError, match='no runs of dyna_q'):
        order_shares(runs)


def test_level_share_counts_the_draws_at_the_level() -> None:
    """Runs at 0 or 1, half each: one run a draw reaches 0.9 half the time, mean or median.

    Three runs a draw: the median is 1 when two or more of them are (1/2 of draws), the mean
    reaches 0.9 only when all three are (1/8); a level of 0 every draw reaches.
    """
    values = np.array([0.0, 1.0] * 50)
    assert level_share(values, 'median', 0.9, sample=1, draws=4000) == pytest.approx(0.5, abs=0.03)
    assert level_share(values, 'median', 0.9, sample=3, draws=4000) == pytest.approx(0.5, abs=0.03)
    assert level_share(values, 'mean', 0.9, sample=3, draws=4000) == pytest.approx(0.125, abs=0.02)
    assert level_share(values, 'mean', 0.0, sample=3, draws=100) == 1.0
    # The draws are order_shares': the same rows of seeds for the same arguments.
    rows = draw_rows(100, 3, 4000, 0)
    assert level_share(values, 'mean', 0.9, sample=3, draws=4000) == np.mean(
        values[rows].mean(axis=1) >= 0.9)


def test_level_share_refuses_what_it_cannot_draw() -> None:
    with pytest.raises(ValueError, match="statistic must be one of mean, median, got 'max'"):
        level_share(np.ones(3), 'max')
    with pytest.raises(ValueError, match='one figure per run'):
        level_share(np.ones((2, 3)))


def write_runs(path, rows) -> None:
    path.write_text('algorithm,seed,trials,success,reward_per_step,actions_to_goal\n'
                    + ''.join(f'{a},{s},{t},{v},-1.0,5.0\n' for a, s, t, v in rows))


def test_runs_of_two_files_are_read_as_one_set_and_a_seed_twice_is_refused(tmp_path) -> None:
    """read_runs: (trials, success by seed and trial, seeds) per learner."""
    write_runs(tmp_path / 'a.csv', [('lspi', 0, 0, 0.1), ('lspi', 0, 5, 0.6),
                                    ('lspi', 1, 0, 0.0), ('lspi', 1, 5, 0.9)])
    write_runs(tmp_path / 'b.csv', [('lspi', 20, 5, 1.0), ('lspi', 20, 0, 0.2)])
    trials, success, seeds = read_runs([tmp_path / 'a.csv', tmp_path / 'b.csv'])['lspi']
    assert trials == [0, 5] and seeds == [0, 1, 20]
    np.testing.assert_array_equal(success, [[0.1, 0.6], [0.0, 0.9], [0.2, 1.0]])
    write_runs(tmp_path / 'c.csv', [('lspi', 1, 0, 0.0), ('lspi', 1, 5, 0.9)])
    with pytest.raises(ValueError, match='seed 1 of lspi is in another file'):
        read_runs([tmp_path / 'a.csv', tmp_path / 'c.csv'])
