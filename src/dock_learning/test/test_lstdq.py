"""LSTDQ and LSPI against exact answers on a small chain MDP."""

from __future__ import annotations

import numpy as np
import pytest

from dock_learning.algorithms import make_agent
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



def tabular_policy_iteration(cells: np.ndarray, actions: np.ndarray, rewards: np.ndarray,
                             next_cells: np.ndarray, absorbing: np.ndarray, n_cells: int,
                             gamma: float) -> np.ndarray:
    """Policy iteration on the count model of the samples, written out independently.

    Per visited pair: P(s' | s, a) = C / n and R = u / n; an unvisited pair's Q is 0 (what
    zero weights give), ties go to the lowest action; evaluation solves the Bellman equations
    of the pairs exactly, improvement is greedy, until the policy no longer changes.
    """
    n = np.zeros((n_cells, 2))
    u = np.zeros((n_cells, 2))
    C = np.zeros((n_cells, 2, n_cells))
    for s, a, r, s2, end in zip(cells, actions, rewards, next_cells, absorbing):
        n[s, a] += 1
        u[s, a] += r
        if not end:
            C[s, a, s2] += 1
    seen = n > 0
    pairs = np.argwhere(seen)
    q = np.zeros((n_cells, 2))
    policy = np.zeros(n_cells, dtype=np.int64)
    for _ in range(100):
        A = np.eye(len(pairs))
        b = np.array([u[s, a] / n[s, a] for s, a in pairs])
        index = {(s, a): i for i, (s, a) in enumerate(pairs)}
        for i, (s, a) in enumerate(pairs):
            for s2 in np.flatnonzero(C[s, a]):
                j = index.get((s2, policy[s2]))
                if j is not None:
                    A[i, j] -= gamma * C[s, a, s2] / n[s, a]
        q = np.zeros((n_cells, 2))
        q[tuple(pairs.T)] = np.linalg.solve(A, b)
        improved = np.argmax(q, axis=1)
        if (improved == policy).all():
            break
        policy = improved
    return q


def test_lspi_with_indicator_features_is_tabular_policy_iteration() -> None:
    """Indicators of the bins as LSPI's basis: the weights are Q* of the samples' count model.

    Random transitions on a 4 x 3 bin grid, some terminal; LSPI's greedy policy and Q on every
    visited pair equal those of policy iteration on the counts.
    """
    rng = np.random.default_rng(5)
    low, high = np.array([-1.0, 0.0]), np.array([1.0, 3.0])
    agent = make_agent('lspi', low, high, 2, np.random.default_rng(0), basis='tabular',
                       basis_options=(('reading', 'bins'), ('cells', (4, 3))), ridge=1e-9,
                       max_iterations=100, tol=1e-9, dense_trials=0, update_interval=10 ** 6)
    grid = agent.basis.grid
    for _ in range(120):
        s = rng.uniform(low, high)
        a = int(rng.integers(2))
        s2 = np.clip(s + rng.normal([0.4 * a - 0.2, -0.3], 0.3), low, high)
        end = bool(s2[1] < 0.5 or rng.random() < 0.05)
        r = (10.0 if s2[0] > 0 else -5.0) if end else float(rng.normal(-1.0, 0.5))
        agent.observe(s, a, r, s2, end)
    agent.improve()
    smp = agent.samples
    q = tabular_policy_iteration(grid.index(smp.view('s')), smp.view('a'), smp.view('r'),
                                 grid.index(smp.view('s_next')), smp.view('absorbing'),
                                 grid.n_cells, agent.config.gamma)
    q_lspi = agent.q_values(grid.centres())
    seen = np.zeros_like(q, dtype=bool)
    seen[grid.index(smp.view('s')), smp.view('a')] = True
    assert seen.sum() > 12, 'the samples must visit most pairs for the test to mean something'
    np.testing.assert_allclose(q_lspi[seen], q[seen], atol=1e-6)
    assert (q_lspi[~seen] == 0).all()
    np.testing.assert_array_equal(agent.greedy_batch(grid.centres()), np.argmax(q, axis=1))
