"""LSTDQ and LSPI against exact answers on a small chain MDP."""

from __future__ import annotations

import numpy as np
import pytest

from dock_learning.lstdq import block_features, greedy_actions, lspi, lstdq, solve

N_STATES, GAMMA = 5, 0.9


def chain_step(s: int, a: int) -> tuple[int, float, bool]:
    """Deterministic chain: action 1 moves right, 0 left; the right end pays 10 and ends."""
    s2 = min(max(s + (1 if a == 1 else -1), 0), N_STATES - 1)
    if s2 == N_STATES - 1:
        return s2, 10.0, True
    return s2, -1.0, False


def chain_samples() -> tuple[np.ndarray, ...]:
    """One sample of every non-terminal (state, action) with one-hot state features."""
    rows = [(s, a, *chain_step(s, a)) for s in range(N_STATES - 1) for a in (0, 1)]
    s, a, s2, r, term = (np.array(x) for x in zip(*rows))
    eye = np.eye(N_STATES)
    return eye[s], a.astype(np.int64), r.astype(float), eye[s2], term.astype(bool)


def exact_q(policy: np.ndarray) -> np.ndarray:
    """Q^pi by solving the Bellman equations of the chain as a linear system."""
    n = (N_STATES - 1) * 2
    A, b = np.eye(n), np.zeros(n)
    for s in range(N_STATES - 1):
        for a in (0, 1):
            s2, r, term = chain_step(s, a)
            b[2 * s + a] = r
            if not term:
                A[2 * s + a, 2 * s2 + policy[s2]] -= GAMMA
    return np.linalg.solve(A, b).reshape(N_STATES - 1, 2)


def test_block_features_put_psi_in_the_action_block() -> None:
    """phi(s, a) holds psi(s) in block a and zeros in the others."""
    psi = np.array([[1.0, 2.0], [3.0, 4.0]])
    phi = block_features(psi, np.array([1, 0]), 3)
    assert phi.tolist() == [[0, 0, 1, 2, 0, 0], [3, 4, 0, 0, 0, 0]]


@pytest.mark.parametrize('policy', [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1], [1, 0, 1, 0, 1]])
def test_lstdq_recovers_exact_q_with_tabular_features(policy: list[int]) -> None:
    """With one-hot features and every pair sampled, LSTDQ gives exactly Q^pi."""
    psi, a, r, psi2, term = chain_samples()
    pi = np.array(policy)
    next_actions = pi[psi2.argmax(axis=1)]
    w = lstdq(psi, a, r, psi2, next_actions, term, 2, GAMMA, ridge=0.0)
    q = w.reshape(2, N_STATES).T[:N_STATES - 1]
    np.testing.assert_allclose(q, exact_q(pi), atol=1e-9)


def test_absorbing_next_state_is_not_bootstrapped() -> None:
    """A terminal transition's target is its reward alone, whatever Q(s') would be."""
    psi = np.array([[1.0]])
    w = lstdq(psi, np.array([0]), np.array([5.0]), psi, np.array([0]), np.array([True]), 1,
              GAMMA, ridge=0.0)
    assert w[0] == pytest.approx(5.0)
    w = lstdq(psi, np.array([0]), np.array([5.0]), psi, np.array([0]), np.array([False]), 1,
              GAMMA, ridge=0.0)
    assert w[0] == pytest.approx(5.0 / (1 - GAMMA))


def test_lspi_converges_to_the_optimal_policy_of_the_chain() -> None:
    """From zero weights, LSPI ends at 'always right' with Q* and says it converged."""
    psi, a, r, psi2, term = chain_samples()
    result = lspi(psi, a, r, psi2, term, 2, GAMMA, np.zeros(2 * N_STATES), 1e-3, 20, 0.0)
    assert result.converged
    optimal = np.ones(N_STATES, dtype=np.int64)
    assert greedy_actions(np.eye(N_STATES)[:N_STATES - 1], result.w, 2).tolist() == [1] * 4
    q = result.w.reshape(2, N_STATES).T[:N_STATES - 1]
    np.testing.assert_allclose(q, exact_q(optimal), atol=1e-9)


def test_singular_system_gives_finite_weights() -> None:
    """A G with no samples for one action (all zero rows) still solves, to finite weights."""
    G = np.zeros((4, 4))
    G[0, 0] = 2.0
    b = np.array([4.0, 0.0, 0.0, 0.0])
    for ridge in (0.0, 1e-3):
        w = solve(G, b, ridge)
        assert np.isfinite(w).all()
        assert w[0] == pytest.approx(2.0, rel=1e-3)
        assert np.abs(w[1:]).max() == 0.0

