"""Q-learning, Dyna-Q, prioritized sweeping and directed exploration against hand computation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dock_learning.algorithms import make_agent

LOW, HIGH = np.array([0.0, 0.0]), np.array([1.0, 1.0])


def agent(name: str, **overrides):
    """A learner on 3 x 3 bins of the unit box, cells 0..8 (first coordinate slowest)."""
    return make_agent(name, LOW, HIGH, 2, np.random.default_rng(0), grid_cells=(3, 3),
                      **overrides)


def cell(i: int) -> np.ndarray:
    """The centre of flat cell i of the 3 x 3 grid."""
    return np.array(divmod(i, 3)) / 2.0


def test_grid_cell_helper_matches_the_agents_grid() -> None:
    """The test's cell(i) is what the agent maps to cell i."""
    a = agent('q_learning')
    assert [a.cell(cell(i)) for i in range(9)] == list(range(9))


def test_q_learning_update_matches_hand_computation() -> None:
    """Q(s,a) += lr (r + gamma max Q(s') - Q(s,a)), and no bootstrap when terminated."""
    a = agent('q_learning', learning_rate=0.5, gamma=0.9)
    a.q[4] = [2.0, 6.0]
    a.observe(cell(0), 1, -1.0, cell(4), terminated=False)
    assert a.q[0, 1] == pytest.approx(0.5 * (-1 + 0.9 * 6.0))
    a.observe(cell(1), 0, 10.0, cell(4), terminated=True)
    assert a.q[1, 0] == pytest.approx(5.0)


def test_truncation_still_bootstraps() -> None:
    """A time limit is not an absorbing state: the target keeps gamma max Q(s')."""
    a = agent('q_learning', learning_rate=1.0, gamma=0.9)
    a.q[4] = [2.0, 6.0]
    a.observe(cell(0), 0, -1.0, cell(4), terminated=False, truncated=True)
    assert a.q[0, 0] == pytest.approx(-1 + 0.9 * 6.0)


def test_dyna_q_plans_with_expected_updates_from_its_model() -> None:
    """With one remembered pair, a planning step sets Q to the model's target outright."""
    a = agent('dyna_q', learning_rate=0.5, gamma=0.9, planning_steps=3)
    a.observe(cell(0), 1, 4.0, cell(8), terminated=True)
    # The real step moves Q halfway; the expected update puts it on the model's mean, 4.
    assert a.q[0, 1] == pytest.approx(4.0)
    assert a.visits.sum() == 1 and a.successors[1] == {}


def test_the_count_models_expected_update_is_the_empirical_mean() -> None:
    """The model's target is the mean of r + gamma max Q(s') over the pair's samples."""
    a = agent('dyna_q', learning_rate=0.1, gamma=0.9, planning_steps=0)
    rng = np.random.default_rng(3)
    samples = [(float(rng.normal(-1, 3)), int(rng.choice([4, 5, 7])), bool(rng.random() < 0.3))
               for _ in range(40)]
    for reward, nxt, terminated in samples:
        a.observe(cell(0), 1, reward, cell(nxt), terminated)
    for c, values in ((4, [2.0, -3.0]), (5, [-7.0, -8.0]), (7, [0.5, 11.0])):
        for action, value in enumerate(values):
            a.set_q(c, action, value)
    mean = np.mean([r + (0.0 if t else 0.9 * a.q[n].max()) for r, n, t in samples])
    assert a.expected_target(0, 1) == pytest.approx(mean)
    a.model_update(0, 1)
    assert a.q[0, 1] == pytest.approx(mean)


def test_prioritized_sweeping_propagates_to_predecessors() -> None:
    """A reward reaching cell 2 sweeps back to its known predecessor, cell 1, then cell 0."""
    a = agent('dyna_q_ps', learning_rate=1.0, gamma=0.9, planning_steps=10, theta=1e-6)
    a.observe(cell(0), 1, 0.0, cell(1), terminated=False)
    a.observe(cell(1), 1, 0.0, cell(2), terminated=False)
    assert not a.q.any()  # zero TD errors: nothing queued, nothing changed
    a.observe(cell(2), 1, 10.0, cell(5), terminated=True)
    assert a.q[2, 1] == pytest.approx(10.0)
    assert a.q[1, 1] == pytest.approx(9.0)
    assert a.q[0, 1] == pytest.approx(8.1)
    assert not a.priority.any()


def test_prioritized_sweeping_respects_the_step_budget() -> None:
    """With one planning step only the first predecessor is updated; the next waits queued."""
    a = agent('dyna_q_ps', learning_rate=1.0, gamma=0.9, planning_steps=1, theta=1e-6)
    a.observe(cell(0), 1, 0.0, cell(1), terminated=False)
    a.observe(cell(1), 1, 0.0, cell(2), terminated=False)
    a.observe(cell(2), 1, 10.0, cell(5), terminated=True)
    assert a.q[2, 1] == pytest.approx(10.0) and a.q[1, 1] == pytest.approx(9.0)
    assert a.q[0, 1] == 0.0 and a.priority[0, 1] == pytest.approx(8.1)


def chain_mdp() -> tuple[dict, np.ndarray]:
    """A stochastic chain on cells 0, 1, 2 and its Q by value iteration.

    Action 0 moves one cell on with probability 3/4 and stays with 1/4; from cell 2 moving on
    ends the trial with +10. Action 1 goes back a cell (stays at 0) with probability 1/2 and
    stays otherwise. Every non-terminal step costs 1. Outcomes: (probability, reward, next
    cell or None for the end).
    """
    outcomes = {}
    for s in range(3):
        on = (0.75, 10.0, None) if s == 2 else (0.75, -1.0, s + 1)
        outcomes[s, 0] = [on, (0.25, -1.0, s)]
        outcomes[s, 1] = [(0.5, -1.0, max(s - 1, 0)), (0.5, -1.0, s)]
    q = np.zeros((3, 2))
    for _ in range(2000):
        v = q.max(axis=1)
        q = np.array([[sum(p * (r + (0.0 if n is None else 0.9 * v[n]))
                           for p, r, n in outcomes[s, a]) for a in range(2)] for s in range(3)])
    return outcomes, q


def test_prioritized_sweeping_converges_to_value_iterations_q() -> None:
    """Fed outcomes in their exact proportions, in random order, PS ends at the MDP's Q."""
    outcomes, q_star = chain_mdp()
    a = agent('dyna_q_ps', learning_rate=0.3, gamma=0.9, planning_steps=100_000,
              theta=1e-10)
    samples = [(s, act, r, n) for (s, act), outs in outcomes.items()
               for p, r, n in outs for _ in range(round(4 * p))] * 5
    for i in np.random.default_rng(0).permutation(len(samples)):
        s, act, r, n = samples[i]
        a.observe(cell(s), act, r, cell(8 if n is None else n), terminated=n is None)
    np.testing.assert_allclose(a.q[:3], q_star, atol=1e-6)
    assert not a.priority.any()


def test_q_learning_alone_is_not_at_value_iterations_q() -> None:
    """The same samples without a model leave Q-learning away from Q*: the test can fail."""
    outcomes, q_star = chain_mdp()
    a = agent('q_learning', learning_rate=0.3, gamma=0.9)
    samples = [(s, act, r, n) for (s, act), outs in outcomes.items()
               for p, r, n in outs for _ in range(round(4 * p))] * 5
    for i in np.random.default_rng(0).permutation(len(samples)):
        s, act, r, n = samples[i]
        a.observe(cell(s), act, r, cell(8 if n is None else n), terminated=n is None)
    assert np.abs(a.q[:3] - q_star).max() > 0.1


def test_the_grid_reading_is_bins_by_default_nearest_by_name() -> None:
    """On Table IV's box, +-1 deg are two bins apart at 0 but one nearest-point cell."""
    low, high = np.array([-np.radians(80), 0.0]), np.array([np.radians(80), 3.0])
    plus, minus = np.array([np.radians(1), 1.0]), np.array([np.radians(-1), 1.0])
    bins = make_agent('q_learning', low, high, 2, np.random.default_rng(0))
    nearest = make_agent('q_learning', low, high, 2, np.random.default_rng(0), grid='nearest')
    assert bins.grid.n_cells == 16 * 15 and nearest.grid.n_cells == 17 * 16
    assert bins.cell(plus) != bins.cell(minus)
    assert nearest.cell(plus) == nearest.cell(minus)


def test_directed_exploration_bonus_is_eq2() -> None:
    """Eq. 2: bonus = eps sqrt(m / n), m steps since first tried, n tries (untried: n = 1)."""
    a = agent('dyna_q_ps_de', bonus=2.0, epsilon=0.0)
    a.act(cell(0))  # first visit of cell 0 at step 0
    a.observe(cell(0), 0, -1.0, cell(1), terminated=False)  # step 0: action 0 tried
    for _ in range(3):
        a.act(cell(1))
        a.observe(cell(1), 1, -1.0, cell(1), terminated=False)
    a.act(cell(0))
    a.observe(cell(0), 0, -1.0, cell(1), terminated=False)  # step 4: action 0 again
    # Now step 5: action 0 first tried at 0, twice; action 1 untried, cell first seen at 0.
    np.testing.assert_allclose(a.bonus(0), [2.0 * math.sqrt(5 / 2), 2.0 * math.sqrt(5 / 1)])
    assert a.act(cell(0)) == 1  # equal Q: the untried action's larger bonus wins


def test_greedy_ignores_the_exploration_bonus() -> None:
    """greedy() follows Q alone even where the bonus favours the other action."""
    a = agent('dyna_q_ps_de', bonus=100.0, epsilon=0.0)
    a.q[0] = [1.0, 0.0]
    for _ in range(2):
        a.act(cell(0))
        a.observe(cell(0), 0, 1.0, cell(8), terminated=True)
    assert a.greedy(cell(0)) == 0
    assert a.act(cell(0)) == 1


def test_prioritized_sweeping_predecessors_are_the_models_own() -> None:
    """The predecessor index equals a scan of the counts, after updates and after a reload."""
    a = agent('dyna_q_ps')
    rng = np.random.default_rng(5)
    for _ in range(200):
        s = rng.integers(9)
        a.observe(cell(s), int(rng.integers(2)), -1.0, cell(rng.integers(9)),
                  bool(rng.random() < 0.2))

    def scan(s: int) -> list[int]:
        return [f for f, row in enumerate(a.successors) if s in row]

    assert all(a.predecessors(s) == scan(s) for s in range(9))
    targets = [a.expected_target(*divmod(f, 2)) for f in a.seen]
    a.set_state_arrays({k: v.copy() for k, v in a.state_arrays().items()})
    assert all(a.predecessors(s) == scan(s) for s in range(9))
    assert [a.expected_target(*divmod(f, 2)) for f in a.seen] == targets
