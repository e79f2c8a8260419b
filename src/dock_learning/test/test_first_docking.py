"""dock_learning.first_docking: first-docking rate, learning after it, and their recombination."""

from __future__ import annotations

import numpy as np
import pytest

from dock_learning.first_docking import (after_first, before_first, docking_rate,
                                         expected_mean, first_docked, known_until,
                                         rate_needed)


def test_first_docked_is_the_first_docking_trial() -> None:
    assert first_docked([False, False, True, True]) == 3
    assert first_docked([True]) == 1
    assert first_docked([False, False]) is None


def test_the_rate_counts_the_trials_spent_before_each_first_docking() -> None:
    """Docked in trial 2 and in trial 4, one never in 10: 2 dockings in 2 + 4 + 10 trials."""
    assert docking_rate([2, 4, None], 10) == pytest.approx(2 / 16)
    assert docking_rate([None, None], 5) == 0.0
    with pytest.raises(ValueError, match='at least one seed'):
        docking_rate([], 5)


def test_the_rate_of_geometric_first_dockings_is_recovered() -> None:
    """First dockings drawn at a known rate, censored at 15 trials, give that rate back."""
    rng = np.random.default_rng(1)
    draws = rng.geometric(0.12, 20000)
    first = [int(k) if k <= 15 else None for k in draws]
    assert docking_rate(first, 15) == pytest.approx(0.12, rel=0.03)


def test_learning_after_the_first_docking_is_aligned_on_it() -> None:
    """Two seeds that learn alike from their first docking give that curve, shifted back."""
    curve = [0.5, 0.8, 0.9]
    success = np.array([[0.0, *curve, 0.9],     # first docks in trial 2
                        [0.1, 0.0, 0.0, *curve[:2]],  # in trial 4, seen 2 trials on
                        [0.0] * 5])             # never
    g = after_first([2, 4, None], success)
    np.testing.assert_allclose(g[:3], curve)
    assert g[3] == 0.9 and np.isnan(g[4])  # only the first seed is seen 3 trials on
    # Before: the first seed's trial 1, the second's trials 1-3, all five of the third's.
    assert before_first([2, 4, None], success) == pytest.approx(0.1 / 9)


def test_a_first_docking_outside_the_trials_is_refused() -> None:
    with pytest.raises(ValueError, match='trials 1-3'):
        after_first([4], np.zeros((1, 3)))
    with pytest.raises(ValueError, match='one row per first docking'):
        before_first([1, 2], np.zeros((1, 3)))


def test_expected_mean_is_the_mixture_over_first_docking_trials() -> None:
    """At trial 2 with rate p: docked in trial 1 (p), in trial 2 (p(1-p)), not yet ((1-p)^2)."""
    g = np.array([0.4, 0.9, 1.0])
    p = 0.3
    assert expected_mean(p, g, 0.05, 2) == pytest.approx(
        p * 0.9 + p * (1 - p) * 0.4 + (1 - p) ** 2 * 0.05)
    assert expected_mean(1.0, g, 0.05, 2) == pytest.approx(0.9)
    assert expected_mean(0.0, g, 0.05, 2) == pytest.approx(0.05)
    # Every seed docked in trial 1, so no success before a first docking was ever measured.
    assert expected_mean(1.0, g, float('nan'), 2) == pytest.approx(0.9)
    with pytest.raises(ValueError, match='known for 0..2'):
        expected_mean(0.5, np.array([0.4, np.nan, 1.0]), 0.0, 3)
    assert known_until(np.array([0.4, np.nan, 1.0]), 1)
    assert not known_until(np.array([0.4, np.nan, 1.0]), 2)
    assert not known_until(g, 4)  # past the trials g covers


def test_rate_needed_is_where_the_expected_mean_first_reaches_the_target() -> None:
    g = np.array([0.5, 0.8, 0.95, 0.95, 0.95])
    rate = rate_needed(g, 0.0, 5, 0.9)
    assert expected_mean(rate, g, 0.0, 5) >= 0.9
    assert expected_mean(rate - 0.001, g, 0.0, 5) < 0.9
    # Even docking in the first trial leaves the mean at g[at - 1] = 0.8 at trial 2.
    assert rate_needed(g, 0.0, 2, 0.9) is None
