"""The common agent interface: every learner acts, learns, saves and loads the same way."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dock_learning.algorithms import ALGORITHMS, load_agent, make_agent
from dock_learning.errors import ConfigError, SampleError

LOW, HIGH = np.array([-1.4, 0.0]), np.array([1.4, 3.0])


def run_trials(agent, rng: np.random.Generator, trials: int) -> list[int]:
    """Feed the agent random-walk trials; return the actions it chose."""
    actions = []
    for _ in range(trials):
        s = np.array([rng.uniform(-0.5, 0.5), rng.uniform(1.0, 2.5)])
        for step in range(8):
            a = agent.act(s)
            actions.append(a)
            s2 = s + np.array([0.17 if a == 0 else -0.17, -0.2])
            done = abs(s2[0]) > 1.4 or s2[1] < 0.2
            reward = (100.0 if abs(s2[0]) < 0.1 else -50.0) if done else -1.0
            agent.observe(s, a, reward, s2, done, step == 7 and not done)
            s = s2
            if done:
                break
        agent.end_trial()
    return actions


@pytest.mark.parametrize('name', sorted(ALGORITHMS))
def test_save_load_round_trip_is_exact(name: str, tmp_path) -> None:
    """A loaded agent has the same learned arrays and then behaves identically."""
    agent = make_agent(name, LOW, HIGH, 2, np.random.default_rng(1))
    run_trials(agent, np.random.default_rng(2), 4)
    path = tmp_path / 'agent.npz'
    agent.save(path)
    loaded = load_agent(path)
    assert type(loaded) is type(agent) and loaded.algorithm == name
    assert loaded.config == agent.config
    before, after = agent.state_arrays(), loaded.state_arrays()
    assert before.keys() == after.keys()
    for key in before:
        np.testing.assert_array_equal(before[key], after[key])
    assert run_trials(loaded, np.random.default_rng(3), 3) == run_trials(
        agent, np.random.default_rng(3), 3)
    np.testing.assert_array_equal(loaded.q_values(np.array([[0.1, 1.0]])),
                                  agent.q_values(np.array([[0.1, 1.0]])))
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


def test_save_replaces_the_file_atomically(tmp_path) -> None:
    """Saving over an existing file leaves a complete new file and no temporary."""
    path = tmp_path / 'agent.npz'
    agent = make_agent('q_learning', LOW, HIGH, 2, np.random.default_rng(0))
    agent.save(path)
    agent.q[3, 1] = 7.0
    agent.save(path)
    assert load_agent(path).q[3, 1] == 7.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ['agent.npz']


def test_unknown_algorithm_is_a_clear_error() -> None:
    """A misspelt algorithm names the known ones."""
    with pytest.raises(ConfigError, match=r"unknown algorithm 'lspi_pluss'.*lspi_plus"):
        make_agent('lspi_pluss', LOW, HIGH, 2, np.random.default_rng(0))


def test_unknown_hyperparameter_is_a_clear_error() -> None:
    """An override of a field the learner does not have is refused by name."""
    with pytest.raises(ConfigError, match=r'has no hyperparameter.*planning_steps'):
        make_agent('lspi', LOW, HIGH, 2, np.random.default_rng(0), planning_steps=3)


@pytest.mark.parametrize('field, value, message', [
    ('gamma', 1.5, 'gamma'), ('epsilon', -0.1, 'epsilon'), ('basis', 'fourier', 'unknown basis'),
    ('temperature', 0.0, 'temperature must be > 0'),
])
def test_bad_hyperparameters_are_refused(field: str, value, message: str) -> None:
    """Values out of range fail when the agent is made, naming the problem."""
    with pytest.raises(ConfigError, match=message):
        make_agent('lspi', LOW, HIGH, 2, np.random.default_rng(0), **{field: value})


@pytest.mark.parametrize('name', ['q_learning', 'lspi', 'lspi_plus'])
def test_bad_transitions_are_refused(name: str) -> None:
    """Wrong observation shapes, NaN rewards or observations and bad actions raise."""
    agent = make_agent(name, LOW, HIGH, 2, np.random.default_rng(0))
    s = np.array([0.1, 1.0])
    with pytest.raises(SampleError, match=r'shape \(2,\)'):
        agent.act(np.array([0.1, 1.0, 2.0]))
    with pytest.raises(SampleError, match=r'shape \(2,\)'):
        agent.observe(np.array([0.1]), 0, -1.0, s, False)
    with pytest.raises(SampleError, match='reward must be finite'):
        agent.observe(s, 0, math.nan, s, False)
    with pytest.raises(SampleError, match='observation must be finite'):
        agent.observe(s, 0, -1.0, np.array([np.nan, 1.0]), False)
    with pytest.raises(SampleError, match=r'action must be an int in \[0, 2\)'):
        agent.observe(s, 2, -1.0, s, False)
    with pytest.raises(SampleError, match=r'shape \(n, 2\)'):
        agent.greedy_batch(s)
    assert agent.steps == 0


def test_boltzmann_exploration_tries_actions_by_their_values() -> None:
    """With a temperature, act() takes a with probability exp(Q(a) / T) / sum, else the best."""
    obs, draws = np.array([0.1, 1.0]), 4000

    def share_of_action_1(temperature, gap):
        agent = make_agent('lspi', LOW, HIGH, 2, np.random.default_rng(0), epsilon=0.0,
                           temperature=temperature)
        psi = agent.basis(obs[None])[0]
        agent.w[agent.k:] = gap * psi / (psi @ psi)  # Q(obs, 1) - Q(obs, 0) = gap
        assert np.diff(agent.q_values(obs[None])[0])[0] == pytest.approx(gap)
        return sum(agent.act(obs) for _ in range(draws)) / draws

    # A gap of T ln 3 makes the better action 3 times as likely: 0.75.
    assert share_of_action_1(4.0, 4.0 * math.log(3.0)) == pytest.approx(
        0.75, abs=4 * math.sqrt(0.75 * 0.25 / draws))
    # A docking's +100 against a failure's -50 is followed all but always.
    assert share_of_action_1(4.0, 150.0) == 1.0
    assert share_of_action_1(None, 1.0) == 1.0


def test_lspi_updates_on_its_schedule(monkeypatch) -> None:
    """LSPI improves after every dense trial, every update_interval-th, then every late one."""
    agent = make_agent('lspi', LOW, HIGH, 2, np.random.default_rng(0), dense_trials=2,
                       update_interval=3, late_trials=6, late_interval=4)
    improved = []
    monkeypatch.setattr(agent, 'improve', lambda: improved.append(agent.trials))
    for _ in range(13):
        agent.observe(LOW, 0, -1.0, HIGH, True)
        agent.end_trial()
    assert improved == [1, 2, 3, 6, 8, 12]
    assert make_agent('lspi_paper', LOW, HIGH, 2, np.random.default_rng(0)).config \
        .late_trials is None


def test_load_agent_takes_the_reward_function_again(tmp_path) -> None:
    """A reward function is not saved; load_agent gives it back to the learner."""
    def rewards(next_obs):
        return -np.ones(len(next_obs)), np.zeros(len(next_obs), dtype=bool)

    agent = make_agent('lspi_plus_known_task', LOW, HIGH, 2, np.random.default_rng(0),
                       rewards, grid_points=(5, 5))
    agent.save(tmp_path / 'a.npz')
    assert load_agent(tmp_path / 'a.npz').reward_model is None
    assert load_agent(tmp_path / 'a.npz', rewards).reward_model is rewards


def test_only_the_known_task_variant_is_given_the_reward_function() -> None:
    """Only lspi_plus_known_task, a name of its own, plans with an offered reward function.

    lspi_plus learns the rewards, as the paper's model does, even when the env declares them.
    """
    def rewards(next_obs):
        return -np.ones(len(next_obs)), np.zeros(len(next_obs), dtype=bool)

    assert {'lspi_plus', 'lspi_plus_known_task'} <= set(ALGORITHMS)
    learned = make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0), rewards,
                         grid_points=(5, 5))
    known = make_agent('lspi_plus_known_task', LOW, HIGH, 2, np.random.default_rng(0),
                       rewards, grid_points=(5, 5))
    assert learned.reward_model is None and not learned.config.known_rewards
    assert known.reward_model is rewards
    # The configuration decides: lspi_plus overridden to known rewards is given it.
    assert make_agent('lspi_plus', LOW, HIGH, 2, np.random.default_rng(0), rewards,
                      known_rewards=True, grid_points=(5, 5)).reward_model is rewards
    cls = ALGORITHMS['lspi_plus'][0]
    assert cls.takes_reward_model(ALGORITHMS['lspi_plus_known_task'][1])
    assert not cls.takes_reward_model(ALGORITHMS['lspi_plus'][1])
