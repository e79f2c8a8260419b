"""Q-learning, Dyna-Q, prioritized sweeping and directed exploration against hand computation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dock_learning.algorithms import make_agent

LOW, HIGH = np.array([0.0, 0.0]), np.array([1.0, 1.0])


def agent(name: str, **overrides):
    """A learner on a 3 x 3 grid of the unit box, cells 0..8 (first coordinate slowest)."""
    return make_agent(name, LOW, HIGH, 2, np.random.default_rng(0), grid_points=(3, 3),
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


def test_dyna_q_plans_from_its_model() -> None:
    """With one remembered pair, each planning step repeats that pair's update."""
    a = agent('dyna_q', learning_rate=0.5, gamma=0.9, planning_steps=3)
    a.observe(cell(0), 1, 4.0, cell(8), terminated=True)
    # One real update and three planned ones, each halving the gap to 4.
    assert a.q[0, 1] == pytest.approx(4.0 * (1 - 0.5 ** 4))
    assert a.model_seen.sum() == 1 and a.model_next[0, 1] == 8 and a.model_terminated[0, 1]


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
    """With one planning step only the popped pair is updated; its predecessor waits queued."""
    a = agent('dyna_q_ps', learning_rate=1.0, gamma=0.9, planning_steps=1, theta=1e-6)
    a.observe(cell(1), 1, 0.0, cell(2), terminated=False)
    a.observe(cell(2), 1, 10.0, cell(5), terminated=True)
    assert a.q[2, 1] == pytest.approx(10.0) and a.q[1, 1] == 0.0
    assert a.priority[1, 1] == pytest.approx(9.0)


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
    """The predecessor index equals a scan of the model, after updates and after a reload."""
    a = agent('dyna_q_ps')
    rng = np.random.default_rng(5)
    for _ in range(200):
        s = rng.integers(9)
        a.observe(cell(s), int(rng.integers(2)), -1.0, cell(rng.integers(9)),
                  bool(rng.random() < 0.2))

    def scan(s: int) -> list[int]:
        return np.flatnonzero(a.model_seen & (a.model_next == s)
                              & ~a.model_terminated).tolist()

    assert all(a.predecessors(s) == scan(s) for s in range(9))
    a.set_state_arrays(a.state_arrays())
    a.model_terminated[:] = False
    a.set_state_arrays(a.state_arrays())
    assert all(a.predecessors(s) == scan(s) for s in range(9))
