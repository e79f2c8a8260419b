"""LSPI+ with the learned local model: interpolation, model and planning checked exactly."""

from __future__ import annotations

import numpy as np
import pytest

from dock_learning.algorithms import load_agent, make_agent
from dock_learning.errors import ConfigError
from dock_learning.model_based import (LandingMap, local_linear_steps, multilinear,
                                       solve_small)

LOW, HIGH = np.array([0.0, 0.0]), np.array([1.0, 1.0])


def test_multilinear_is_exact_on_bilinear_functions() -> None:
    """Interpolating f = 1 + 2x + 3y + 4xy on a grid reproduces f anywhere in the box."""
    x, y = np.meshgrid(np.linspace(0, 1, 5), np.linspace(0, 1, 4), indexing='ij')
    table = 1 + 2 * x + 3 * y + 4 * x * y
    u = np.random.default_rng(0).random((50, 2))
    expected = 1 + 2 * u[:, 0] + 3 * u[:, 1] + 4 * u[:, 0] * u[:, 1]
    np.testing.assert_allclose(multilinear(table, u), expected)
    np.testing.assert_allclose(multilinear(table, np.array([[2.0, -1.0]])), [1 + 2])


def test_model_relocates_displacements_and_copies_landing_outcomes() -> None:
    """Nodes move by their nearest transitions' mean step; outcomes are the nearest landing's."""
    agent = make_agent('lspi_plus_learned', LOW, HIGH, 2, np.random.default_rng(0),
                       neighbours=2, grid_points=(3, 3), dense_trials=0, event_substeps=1)
    agent.observe(np.array([0.5, 0.5]), 0, -1.0, np.array([0.5, 0.4]), False)
    agent.observe(np.array([0.5, 0.9]), 0, -1.0, np.array([0.5, 0.7]), False)
    agent.observe(np.array([0.5, 0.2]), 1, 10.0, np.array([0.5, 0.0]), True)
    nexts, rewards, ends = agent.model()
    # Action 0: the two transitions step (0, -0.1) and (0, -0.2): every node moves (0, -0.15).
    np.testing.assert_allclose(nexts[0][:, 0], agent.nodes + [0.0, -0.15])
    # Action 1 has only a terminal transition, which then serves: step (0, -0.2).
    np.testing.assert_allclose(nexts[1][:, 0], agent.nodes + [0.0, -0.2])
    # Node (0.5, 0) under action 1 lands at (0.5, -0.2): nearest landing is the terminal one.
    centre_bottom = 3 * 1 + 0
    assert rewards[1][centre_bottom, 0] == 10.0 and ends[1][centre_bottom, 0]
    assert rewards[0][3 * 1 + 2, 0] == -1.0 and not ends[0][3 * 1 + 2, 0]


def test_planning_solves_the_models_bellman_equations() -> None:
    """A one-step corridor: from the far end, -1 then +10 gives V = -1 + 0.9 * 10."""
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0), neighbours=1,
                       grid_points=(2, 3), tol=1e-9, gamma=0.9)
    for a in (0, 1):
        agent.observe(np.array([0.0, 1.0]), a, -1.0, np.array([0.0, 0.5]), False)
        agent.observe(np.array([0.0, 0.5]), a, 10.0, np.array([0.0, 0.0]), True)
    agent.end_trial()
    v = agent.v.reshape(2, 3)
    assert v[0, 1] == pytest.approx(10.0)
    assert v[0, 2] == pytest.approx(-1 + 0.9 * 10.0)
    np.testing.assert_allclose(agent.q_values(np.array([[0.0, 1.0]])), [[8.0, 8.0]])


def test_plans_on_the_documented_schedule(monkeypatch: pytest.MonkeyPatch) -> None:
    """Planning after each of the first dense_trials, every plan_interval-th, then sparser."""
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0), dense_trials=2,
                       plan_interval=3, late_trials=6, late_interval=4, grid_points=(3, 3))
    planned = []
    monkeypatch.setattr(agent, 'plan', lambda: planned.append(agent.trials))
    for _ in range(13):
        agent.observe(np.array([0.5, 0.5]), 0, -1.0, np.array([0.5, 0.4]), True)
        agent.end_trial()
    assert planned == [1, 2, 3, 6, 8, 12]


def test_grid_must_match_the_state_dimension() -> None:
    """A 3-D planning grid for a 2-D state is refused."""
    with pytest.raises(ConfigError, match='one entry per state dimension'):
        make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0), grid_points=(3, 3, 3))


def test_acting_follows_a_bootstrap_model_and_greedy_the_full_one() -> None:
    """act() uses the model of a resample drawn from the agent's generator; greedy() all data."""
    agent = make_agent('lspi_plus_learned', LOW, HIGH, 2, np.random.default_rng(3),
                       grid_points=(4, 4), epsilon=0.0)
    rng = np.random.default_rng(4)
    for _ in range(12):
        s = rng.random(2)
        a = int(rng.integers(2))
        s2 = s + [0.0, -0.2]
        agent.observe(s, a, 5.0 if s2[1] < 0 else -1.0, s2, bool(s2[1] < 0))
    replay = np.random.default_rng()
    replay.bit_generator.state = agent.rng.bit_generator.state
    v0 = agent.v_act
    agent.end_trial()
    rows = replay.integers(0, 12, 12)
    _, q_expected = agent.solve(agent.model(rows), v0)
    np.testing.assert_array_equal(agent.q_act, q_expected)
    _, q_full = agent.solve(agent.model(), np.zeros(16))
    np.testing.assert_allclose(agent.q, q_full, atol=1e-2)
    obs = np.array([0.3, 0.6])
    np.testing.assert_array_equal(agent.exploration_scores(obs),
                                  agent.interpolate(agent.q_act, obs[None])[0])


def test_without_bootstrap_acting_and_greedy_share_one_model() -> None:
    """bootstrap=False: the acting values are the greedy ones."""
    agent = make_agent('lspi_plus_learned', LOW, HIGH, 2, np.random.default_rng(0),
                       grid_points=(3, 3), bootstrap=False)
    agent.observe(np.array([0.5, 0.5]), 0, -1.0, np.array([0.5, 0.4]), True)
    agent.end_trial()
    assert agent.q_act is agent.q


def corridor_rewards(next_obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arriving at y <= 0.1 docks (+10) if |x - 0.5| <= 0.1, else -5; leaving -5; -0.1 a step."""
    x, y = np.asarray(next_obs, dtype=float).T
    outside = (x < 0) | (x > 1) | (y > 1)
    arrived = ~outside & (y <= 0.1 + 1e-9)
    docked = arrived & (np.abs(x - 0.5) <= 0.1 + 1e-9)
    terminated = outside | arrived
    return np.where(docked, 10.0, np.where(terminated, -5.0, -0.1)), terminated


def test_the_known_reward_model_plans_docking_it_never_saw() -> None:
    """With the task's reward function, steps far from the goal are enough to plan docking.

    It never saw the goal; learning the outcomes from the same samples cannot tell the nodes
    apart.
    """
    rng = np.random.default_rng(0)
    known = make_agent('lspi_plus_known_task', LOW, HIGH, 2, np.random.default_rng(0),
                       corridor_rewards,
                       grid_points=(21, 21), tol=1e-6)
    learned = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0),
                         grid_points=(21, 21), tol=1e-6)
    for _ in range(30):  # action 0 moves (-0.1, -0.1), action 1 (+0.1, -0.1)
        s = rng.uniform([0.2, 0.6], [0.8, 1.0])
        a = int(rng.integers(2))
        for agent in (known, learned):
            agent.observe(s, a, -0.1, s + [0.2 * a - 0.1, -0.1], False)
    known.end_trial()
    learned.end_trial()
    # Right of the goal, two steps above the arrival line: turn left (0), twice, to dock.
    assert known.greedy(np.array([0.7, 0.3])) == 0
    assert known.greedy(np.array([0.3, 0.3])) == 1
    # The values are the returns: a step then docking, or a step then a miss either way.
    np.testing.assert_allclose(known.q_values(np.array([[0.7, 0.3]]))[0],
                               [-0.1 + 0.9 * 10.0, -0.1 + 0.9 * -5.0], atol=1e-4)
    # The same samples without the reward function: every node looks alike.
    q_learned = learned.q_values(np.array([[0.7, 0.3], [0.3, 0.3]]))
    assert np.ptp(q_learned) < 1e-6


def test_a_step_that_arrives_part_way_is_judged_where_it_arrives() -> None:
    """A step is judged where it first crosses into a terminal state, not where it ends.

    From (0.5, 0.2) by (+0.3, -0.2) it arrives half-way, at x = 0.65: a miss there.
    """
    agent = make_agent('lspi_plus_known_task', LOW, HIGH, 2, np.random.default_rng(0),
                       corridor_rewards, grid_points=(11, 11), event_substeps=20)
    node = np.flatnonzero(np.all(np.isclose(agent.nodes, [0.5, 0.2]), axis=1))[0]
    step = np.zeros((len(agent.nodes), 1, 2))
    step[:, 0] = [0.3, -0.2]
    landing, reward, end = agent.events(step)
    assert end[node, 0] and reward[node, 0] == -5.0
    np.testing.assert_allclose(landing[node, 0], [0.65, 0.1], atol=1e-9)
    step[:, 0] = [0.1, -0.2]  # crosses at x = 0.55: docked
    landing, reward, end = agent.events(step)
    assert end[node, 0] and reward[node, 0] == 10.0


def test_local_linear_steps_recover_an_affine_field_and_the_noise() -> None:
    """Affine displacements are fitted exactly inside the data, held at its edge beyond it.

    Residuals are zero for an exact field and show the noise of a noisy one.
    """
    rng = np.random.default_rng(1)
    u = rng.uniform(0.2, 0.8, (200, 2))
    field = lambda p: np.stack([0.05 - 0.1 * p[:, 1], -0.1 + 0.02 * p[:, 0]], axis=1)  # noqa
    nodes = np.array([[0.5, 0.5], [0.3, 0.6], [1.0, 0.5]])
    fitted, residual = local_linear_steps(u, field(u), nodes, 12, 1e-9)
    np.testing.assert_allclose(fitted[:2], field(nodes[:2]), atol=1e-6)
    np.testing.assert_allclose(residual[:2], 0.0, atol=1e-6)
    edge = u[np.argsort(np.linalg.norm(u - nodes[2], axis=1))[:12]][:, 0].max()
    assert fitted[2, 1] == pytest.approx(field(np.array([[edge, 0.5]]))[0, 1], abs=2e-3)
    noisy = field(u) + rng.normal(0, 0.01, u.shape)
    _, residual = local_linear_steps(u, noisy, nodes[:1], 40, 1e-9)
    assert residual.std() == pytest.approx(0.01, rel=0.3)


def test_the_bootstrap_acting_model_is_used_only_when_learning_the_outcomes() -> None:
    """bootstrap=None: a resampled acting model without the reward function, none with it."""
    for reward_model, separate in ((None, True), (corridor_rewards, False)):
        agent = make_agent('lspi_plus_known_task', LOW, HIGH, 2, np.random.default_rng(0),
                           reward_model, grid_points=(5, 5))
        for i in range(6):
            s = np.array([0.2 + 0.1 * i, 0.8])
            agent.observe(s, i % 2, -1.0, s + [0.1 * (i % 2) - 0.05, -0.1], False)
        agent.end_trial()
        assert (agent.q_act is not agent.q) == separate


def test_interpolate_one_is_interpolate_for_a_single_state() -> None:
    """act()'s plain-Python interpolation agrees with the batch one, outside the box too."""
    agent = make_agent('lspi_plus', np.array([-1.0, 0.0]), np.array([1.0, 3.0]), 2,
                       np.random.default_rng(0), grid_points=(7, 5))
    q = np.random.default_rng(1).normal(size=(35, 2))
    states = np.random.default_rng(2).uniform([-1.5, -0.5], [1.5, 3.5], (200, 2))
    np.testing.assert_allclose(np.array([agent.interpolate_one(q, s) for s in states]),
                               agent.interpolate(q, states), atol=1e-12)


def test_the_landing_map_is_the_nearest_real_landing() -> None:
    """At its raster points the map gives exactly the nearest landing's outcome."""
    rng = np.random.default_rng(2)
    landings = rng.random((40, 2))
    rewards = rng.normal(size=40)
    ends = rng.random(40) < 0.5
    landing_map = LandingMap(landings, rewards, ends, (21, 11))
    points = np.stack(np.meshgrid(np.linspace(0, 1, 21), np.linspace(0, 1, 11),
                                  indexing='ij'), axis=-1).reshape(-1, 2)
    nearest = np.argmin(np.linalg.norm(points[:, None] - landings[None], axis=2), axis=1)
    reward, end = landing_map(points + rng.uniform(-0.02, 0.02, points.shape))
    np.testing.assert_array_equal(reward, rewards[nearest])
    np.testing.assert_array_equal(end, ends[nearest])


def test_a_blended_map_falls_from_one_ending_to_the_other_by_distance() -> None:
    """Blended, a terminal point's reward is (d2 r1 + d1 r2) / (d1 + d2).

    r1 and d1 are its nearest ending's reward and distance, r2 and d2 the nearest ending's of
    another reward; a point nearest a non-terminal landing keeps that landing's reward, and
    with one kind of ending nothing is blended.
    """
    landings = np.array([[0.2, 0.5], [0.6, 0.5], [0.4, 0.9]])
    rewards, ends = np.array([100.0, -50.0, -1.0]), np.array([True, True, False])
    blended = LandingMap(landings, rewards, ends, (11, 11), blend=True)
    plain = LandingMap(landings, rewards, ends, (11, 11))
    points = np.array([[0.3, 0.5], [0.2, 0.5], [0.6, 0.4], [0.4, 1.0]])
    reward, end = blended(points)
    far = np.hypot(0.4, 0.1)  # (0.6, 0.4) to the +100 ending; 0.1 to its own, the -50
    np.testing.assert_allclose(reward, [(0.3 * 100 + 0.1 * -50) / 0.4, 100.0,
                                        (far * -50 + 0.1 * 100) / (far + 0.1), -1.0])
    np.testing.assert_array_equal(end, [True, True, True, False])
    np.testing.assert_array_equal(end, plain(points)[1])
    np.testing.assert_array_equal(plain(points)[0], [100.0, 100.0, -50.0, -1.0])
    one_kind = LandingMap(landings, np.array([-50.0, -50.0, -1.0]), ends, (11, 11),
                          blend=True)
    np.testing.assert_array_equal(one_kind(points)[0], [-50.0, -50.0, -50.0, -1.0])


def test_learned_outcomes_judge_a_step_where_it_first_meets_a_real_ending() -> None:
    """Learned outcomes: a step is judged where it first meets a real ending, not at its end.

    Without the reward function the step is walked like a real one, to the first point whose
    nearest real landing ended a trial.
    """
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0),
                       grid_points=(11, 11), event_substeps=20)
    agent.observe(np.array([0.5, 0.9]), 0, -1.0, np.array([0.5, 0.8]), False)
    agent.observe(np.array([0.2, 0.3]), 0, 10.0, np.array([0.2, 0.1]), True)
    agent.observe(np.array([0.8, 0.3]), 0, -5.0, np.array([0.8, 0.1]), True)
    s = agent.samples
    landings = LandingMap(s.view('s_next'), s.view('r'), s.view('absorbing'), (101, 101))
    node = np.flatnonzero(np.all(np.isclose(agent.nodes, [0.1, 0.6]), axis=1))[0]
    step = np.zeros((len(agent.nodes), 1, 2))
    step[:, 0] = [0.8, -0.6]  # ends at (0.9, 0.0), nearest the -5 ending
    landing, reward, end = agent.landing_outcomes(step, landings)
    # On the way it first comes nearest the +10 ending (at about a fifth of the step).
    assert end[node, 0] and reward[node, 0] == 10.0
    assert 0.2 < landing[node, 0][0] < 0.35
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0),
                       grid_points=(11, 11), event_substeps=1)
    _, reward, end = agent.landing_outcomes(step, landings)
    assert end[node, 0] and reward[node, 0] == -5.0  # judged where the step ends


def reference_local_linear(u, step, nodes, k, ridge):
    """local_linear_steps node by node: the k nearest by sorting, a ridge fit by LAPACK."""
    d = u.shape[1]
    fitted, residuals = [], []
    for node in nodes:
        j = np.argsort(np.linalg.norm(u - node, axis=1))[:k]
        x, y = u[j], step[j]
        xc, yc = x - x.mean(axis=0), y - y.mean(axis=0)
        a = xc.T @ xc
        a += (ridge * np.trace(a) / d + 1e-12) * np.eye(d)
        slope = np.linalg.solve(a, xc.T @ yc)
        offset = np.clip(node, x.min(axis=0), x.max(axis=0)) - x.mean(axis=0)
        fitted.append(y.mean(axis=0) + offset @ slope)
        residuals.append((yc - xc @ slope) * np.sqrt(k / (k - d - 1)))
    return np.array(fitted), np.array(residuals)


@pytest.mark.parametrize('d', [2, 3])
def test_local_linear_steps_are_the_per_node_ridge_fit(d: int) -> None:
    """The batched fit equals a plain per-node ridge fit, in 2-D (Cramer) and 3-D (LAPACK)."""
    rng = np.random.default_rng(d)
    u = rng.random((300, d))
    step = np.sin(3 * u) * 0.1 + rng.normal(0, 0.01, u.shape)
    nodes = rng.uniform(-0.2, 1.2, (50, d))  # outside the data too: the clipped offset
    fitted, residual = local_linear_steps(u, step, nodes, 12, 0.1)
    expected_fitted, expected_residual = reference_local_linear(u, step, nodes, 12, 0.1)
    np.testing.assert_allclose(fitted, expected_fitted, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(residual, expected_residual, rtol=1e-10, atol=1e-13)


def test_solve_small_is_numpys_solve() -> None:
    """The 2x2 systems by Cramer's rule give np.linalg.solve's answer."""
    rng = np.random.default_rng(5)
    m = rng.normal(size=(100, 2, 2))
    a = m @ m.transpose(0, 2, 1) + 0.01 * np.eye(2)
    b = rng.normal(size=(100, 2, 3))
    np.testing.assert_allclose(solve_small(a, b), np.linalg.solve(a, b), rtol=1e-9, atol=1e-12)


def test_solve_is_plain_value_iteration() -> None:
    """solve() on a random model equals value iteration written out node by node.

    Successors land in shared cells and outside the box, some end the trial, and the actions
    have different numbers of successors.
    """
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0),
                       grid_points=(5, 4), tol=1e-6, gamma=0.9)
    rng = np.random.default_rng(6)
    n = len(agent.nodes)
    nexts = [rng.uniform(-0.1, 1.1, (n, k, 2)) for k in (3, 1)]
    rewards = [rng.normal(size=(n, k)) for k in (3, 1)]
    ends = [rng.random((n, k)) < 0.3 for k in (3, 1)]
    v0 = rng.normal(size=n)
    v, q = agent.solve((nexts, rewards, ends), v0)
    expected_v, sweeps = v0, 0
    while True:
        sweeps += 1
        table = expected_v.reshape(5, 4)
        expected_q = np.zeros((n, 2))
        for node in range(n):
            for a in range(2):
                for s in range(nexts[a].shape[1]):
                    later = 0.0 if ends[a][node, s] else multilinear(
                        table, nexts[a][node, s][None])[0]
                    expected_q[node, a] += (rewards[a][node, s] + 0.9 * later) / len(
                        rewards[a][node])
        done = np.abs(expected_q.max(axis=1) - expected_v).max() < 1e-6
        expected_v = expected_q.max(axis=1)
        if done:
            break
    assert agent.sweeps == sweeps
    np.testing.assert_allclose(q, expected_q, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v, expected_v, rtol=1e-12, atol=1e-12)


def test_the_walk_to_a_steps_first_ending_judges_every_sample_in_order() -> None:
    """landing_outcomes equals judging all event_substeps samples of each terminal step.

    The reference takes the first terminal sample, or the first sample should none be.
    """
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0),
                       grid_points=(9, 9), event_substeps=7)
    rng = np.random.default_rng(7)
    landings = LandingMap(rng.random((30, 2)), rng.normal(size=30), rng.random(30) < 0.4,
                          (41, 41))
    step = rng.normal(0, 0.3, (len(agent.nodes), 3, 2))
    points, reward, end = agent.landing_outcomes(step, landings)
    starts = np.repeat(agent.nodes, 3, axis=0)
    ends = starts + step.reshape(-1, 2)
    expected_reward, expected_end = landings(ends)
    expected_points = ends.copy()
    for i in np.flatnonzero(expected_end):
        walk = starts[i] + (np.arange(1, 8) / 7)[:, None] * (ends[i] - starts[i])
        r, e = landings(walk)
        first = int(np.argmax(e))
        expected_points[i], expected_reward[i] = walk[first], r[first]
    assert expected_end.sum() > 20
    np.testing.assert_array_equal(end.reshape(-1), expected_end)
    np.testing.assert_array_equal(reward.reshape(-1), expected_reward)
    np.testing.assert_array_equal(points.reshape(-1, 2), expected_points)


@pytest.mark.parametrize('blend', [False, True])
def test_a_resampled_landing_map_is_the_map_of_the_resample(blend: bool) -> None:
    """LandingMap.resample(rows) equals the map made from the selected landings."""
    rng = np.random.default_rng(8)
    landings = rng.uniform(-0.1, 1.1, (60, 2))
    # Three kinds of ending, so that a blend depends on which endings the resample kept.
    rewards, ends = rng.choice([100.0, -50.0, -20.0], 60), rng.random(60) < 0.5
    full = LandingMap(landings, rewards, ends, (31, 21), blend)
    rows = rng.integers(0, 60, 60)
    resampled = full.resample(rows)
    direct = LandingMap(landings[rows], rewards[rows], ends[rows], (31, 21), blend)
    assert not np.array_equal(resampled.reward, full.reward)
    np.testing.assert_array_equal(resampled.reward, direct.reward)
    np.testing.assert_array_equal(resampled.end, direct.end)


def corridor_trial(agent, rng: np.random.Generator, fail_all: bool = False) -> list[int]:
    """One trial of the corridor (corridor_rewards) from a random x at y = 0.85; its actions.

    fail_all: every ending is -5, as in a world where the robot has not docked yet.
    """
    s = np.array([rng.uniform(0.2, 0.8), 0.85])
    actions = []
    for _ in range(12):
        a = agent.act(s)
        actions.append(a)
        s2 = s + [0.1 if a else -0.1, -0.1] + rng.normal(0.0, 0.01, 2)
        reward, ended = (x.item() for x in corridor_rewards(s2[None]))
        if fail_all and ended:
            reward = -5.0
        agent.observe(s, a, reward, s2, ended)
        s = s2
        if ended:
            break
    agent.end_trial()
    return actions


def test_before_a_second_kind_of_ending_every_other_trial_follows_lspi() -> None:
    """With only failures seen, odd trials follow LSPI, even ones the bootstrap model.

    Trials 1, 3, 5 ... act on model-free LSPI over the same samples, trials 2, 4 ... on the
    bootstrap model; greedy() is the model's throughout.
    """
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(5), grid_points=(6, 6))
    assert agent.lsq is not None and agent.explorer_on()
    rng = np.random.default_rng(6)
    for _ in range(6):
        corridor_trial(agent, rng, fail_all=True)
    assert agent.explorer_on() and agent.ending_rewards == {-5.0}
    assert agent.lsq.samples.n == agent.samples.n
    states = np.stack(np.meshgrid(np.linspace(0.05, 0.95, 10), np.linspace(0.15, 0.85, 8)),
                      axis=-1).reshape(-1, 2)
    lsq = np.array([agent.lsq.exploration_scores(s) for s in states])
    model = np.array([agent.exploration_scores(s) for s in states])
    # States where both choices are strict and differ tell the two policies apart.
    strict = (np.abs(lsq[:, 0] - lsq[:, 1]) > 1e-9) & (np.abs(model[:, 0] - model[:, 1]) > 1e-9)
    differ = strict & (lsq.argmax(axis=1) != model.argmax(axis=1))
    assert differ.any()
    for trials, expected in ((6, lsq), (7, model)):
        agent.trials = trials
        assert [agent.act(s) for s in states[differ]] == list(expected[differ].argmax(axis=1))
    np.testing.assert_array_equal(agent.greedy_batch(states),
                                  agent.interpolate(agent.q, states).argmax(axis=1))


def test_after_a_second_kind_of_ending_every_trial_follows_the_model() -> None:
    """A docking ends the LSPI trials: act() is the bootstrap model's, and LSPI learns no more."""
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(5), grid_points=(6, 6))
    rng = np.random.default_rng(7)
    for _ in range(3):
        corridor_trial(agent, rng, fail_all=True)
    agent.observe(np.array([0.5, 0.15]), 0, 10.0, np.array([0.45, 0.05]), True)
    agent.end_trial()
    assert not agent.explorer_on() and agent.ending_rewards == {-5.0, 10.0}
    fed = agent.lsq.samples.n
    corridor_trial(agent, rng)
    assert agent.lsq.samples.n == fed < agent.samples.n
    agent.trials = 10
    s = np.array([0.3, 0.5])
    assert agent.act(s) == int(np.argmax(agent.interpolate_one(agent.q_act, s)))


def test_only_lspi_plus_explores_with_lspi() -> None:
    """Neither the known-task variant nor lspi_plus_learned has the LSPI explorer.

    The first has the reward function to aim with; the second is the earlier learner unchanged.
    """
    known = make_agent('lspi_plus_known_task', LOW, HIGH, 2, np.random.default_rng(0),
                       corridor_rewards, grid_points=(4, 4))
    learned = make_agent('lspi_plus_learned', LOW, HIGH, 2, np.random.default_rng(0),
                         grid_points=(4, 4))
    for agent in (known, learned):
        assert agent.lsq is None and not agent.explorer_on()


def test_a_saved_lspi_plus_keeps_its_lspi_explorer(tmp_path) -> None:
    """Saved and loaded before its first docking, LSPI+ keeps its LSPI explorer exactly.

    The loaded learner has the same LSPI weights and samples and acts as the original does.
    """
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(5), grid_points=(6, 6))
    rng = np.random.default_rng(8)
    for _ in range(4):
        corridor_trial(agent, rng, fail_all=True)
    agent.save(tmp_path / 'a.npz')
    loaded = load_agent(tmp_path / 'a.npz')
    assert loaded.explorer_on() and loaded.ending_rewards == agent.ending_rewards
    np.testing.assert_array_equal(loaded.lsq.w, agent.lsq.w)
    for name in ('s', 'a', 'r', 's_next', 'absorbing', 'psi', 'psi_next'):
        np.testing.assert_array_equal(loaded.lsq.samples.view(name), agent.lsq.samples.view(name))
    assert ([corridor_trial(loaded, np.random.default_rng(9), True) for _ in range(3)]
            == [corridor_trial(agent, np.random.default_rng(9), True) for _ in range(3)])


def test_the_lspi_explorer_stops_after_lsq_trials_without_a_docking() -> None:
    """Past lsq_trials learning trials the explorer neither acts nor learns, docked or not."""
    agent = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(5), grid_points=(6, 6),
                       lsq_trials=4)
    rng = np.random.default_rng(10)
    for _ in range(4):
        assert agent.explorer_on()
        corridor_trial(agent, rng, fail_all=True)
    assert not agent.explorer_on() and agent.ending_rewards == {-5.0}
    fed = agent.lsq.samples.n
    assert fed == agent.samples.n
    corridor_trial(agent, rng, fail_all=True)
    assert agent.lsq.samples.n == fed < agent.samples.n
    s = np.array([0.3, 0.5])
    agent.trials = 6
    assert agent.act(s) == int(np.argmax(agent.interpolate_one(agent.q_act, s)))
