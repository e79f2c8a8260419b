"""LSTDQ (Eqs. 7-8) and least-squares policy iteration over a batch of samples.

The state-action features are block features: phi(s, a) holds psi(s) in the block of action a
(see features.py). With psi precomputed for every sample, one LSTDQ iteration is two dense
matrix products; LSPI computes the policy-independent part once per run of policy
iteration, so an iteration is one product: about 2 ms for 10,000 samples and 30 features.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ['LspiResult', 'block_features', 'greedy_actions', 'lspi', 'lstdq', 'solve']


def block_features(psi: np.ndarray, actions: np.ndarray, n_actions: int) -> np.ndarray:
    """phi(s, a) of Eq. 1 for every row: psi in the block of its action, zeros elsewhere."""
    n, k = psi.shape
    phi = np.zeros((n, n_actions, k))
    phi[np.arange(n), actions] = psi
    return phi.reshape(n, n_actions * k)


def greedy_actions(psi: np.ndarray, w: np.ndarray, n_actions: int) -> np.ndarray:
    """argmax_a psi(s) . w_a for every row; ties go to the lowest action."""
    return np.argmax(psi @ w.reshape(n_actions, -1).T, axis=1)


def solve(G: np.ndarray, b: np.ndarray, ridge: float) -> np.ndarray:
    """Solve G w = b, regularised by ridge * I; SVD least squares if that is still singular.

    Section IV.B: a singular system is solved by SVD, dropping the directions of the smallest
    singular values. The ridge keeps features no sample touched at weight zero.
    """
    A = G + ridge * np.eye(len(G))
    try:
        w = np.linalg.solve(A, b)
        if np.isfinite(w).all():
            return w
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(A, b, rcond=1e-10)[0]


def _next_features(psi_next: np.ndarray, next_actions: np.ndarray, absorbing: np.ndarray,
                   n_actions: int) -> np.ndarray:
    """phi(s', pi(s')), zero where s' is absorbing."""
    phi_next = block_features(psi_next, next_actions, n_actions)
    phi_next[absorbing] = 0.0
    return phi_next


def lstdq(psi: np.ndarray, actions: np.ndarray, rewards: np.ndarray, psi_next: np.ndarray,
          next_actions: np.ndarray, absorbing: np.ndarray, n_actions: int, gamma: float,
          ridge: float, weights: np.ndarray | None = None) -> np.ndarray:
    """Weights of Q^pi from samples (s, a, r, s'), pi(s') given as next_actions.

    G = sum phi(s,a) (phi(s,a) - gamma phi(s', pi(s')))^T (Eq. 7), b = sum phi(s,a) r (Eq. 8).
    At an absorbing s' (the task terminated, not a time limit) the next features are zero.
    `weights` counts each sample that many times (the model-based LSQ uses cell counts).
    """
    phi = block_features(psi, actions, n_actions)
    lhs_t = (phi if weights is None else phi * weights[:, None]).T
    phi_next = _next_features(psi_next, next_actions, absorbing, n_actions)
    G = lhs_t @ (phi - gamma * phi_next)  # Eq. 7
    b = lhs_t @ rewards  # Eq. 8
    return solve(G, b, ridge)


@dataclasses.dataclass
class LspiResult:
    """The outcome of one run of policy iteration."""

    w: np.ndarray
    """Final weights, length n_actions * k."""
    iterations: int
    """LSTDQ solves done."""
    converged: bool
    """Whether ||w_(i+1) - w_i|| fell below the tolerance before the cap."""


def lspi(psi: np.ndarray, actions: np.ndarray, rewards: np.ndarray, psi_next: np.ndarray,
         absorbing: np.ndarray, n_actions: int, gamma: float, w0: np.ndarray, tol: float,
         max_iterations: int, ridge: float, weights: np.ndarray | None = None) -> LspiResult:
    """Policy iteration (Lagoudakis & Parr 2003): LSTDQ, then greedy improvement, repeated.

    A state feature that is zero in every psi and psi_next (a cell no sample touched, with
    indicator features) has a zero row and column in G, so its weights solve ridge * w = 0:
    they are left out of the solves and returned as zero, which changes nothing but the cost.
    """
    used = np.flatnonzero((psi != 0).any(axis=0) | (psi_next != 0).any(axis=0))
    if used.size < psi.shape[1]:
        k = psi.shape[1]
        w0 = np.asarray(w0).reshape(n_actions, k)[:, used].ravel()
        result = lspi(psi[:, used], actions, rewards, psi_next[:, used], absorbing, n_actions,
                      gamma, w0, tol, max_iterations, ridge, weights)
        w = np.zeros((n_actions, k))
        w[:, used] = result.w.reshape(n_actions, used.size)
        return LspiResult(w.ravel(), result.iterations, result.converged)
    w = w0
    n_features = psi.shape[1]
    # Only phi(s', pi(s')) changes with the policy: the rest of Eqs. 7-8 is computed once.
    phi = block_features(psi, actions, n_actions)
    lhs_t = np.ascontiguousarray((phi if weights is None else phi * weights[:, None]).T)
    G0, b = lhs_t @ phi, lhs_t @ rewards
    # The block (a, a') of sum phi(s,a) phi(s',pi(s'))^T sums psi(s) psi(s')^T over the samples
    # with action a and pi(s') = a': one k x k product per block, not a (|A|k)^2 one.
    lhs = psi if weights is None else psi * weights[:, None]
    live = ~np.asarray(absorbing, dtype=bool)
    by_action = [np.flatnonzero((actions == a) & live) for a in range(n_actions)]
    lhs_a = [np.ascontiguousarray(lhs[i].T) for i in by_action]
    next_a = [psi_next[i] for i in by_action]
    for i in range(1, max_iterations + 1):
        G = G0.copy()
        for a in range(n_actions):
            pi = greedy_actions(next_a[a], w, n_actions)
            for a2 in range(n_actions):
                sel = pi == a2
                G[a * n_features:(a + 1) * n_features, a2 * n_features:(a2 + 1) * n_features] \
                    -= gamma * (lhs_a[a][:, sel] @ next_a[a][sel])
        w_new = solve(G, b, ridge)
        converged = np.linalg.norm(w_new - w) < tol
        w = w_new
        if converged:
            return LspiResult(w, i, True)
    return LspiResult(w, max_iterations, False)
