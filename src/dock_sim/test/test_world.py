"""The docking task: kinematics, Table IV's rewards and ends, seeding, the batched twin."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dock_sim import make_env
from dock_task.starts import START_PRESETS
from dock_sim.world import (arc_poses, BatchDockEnv, DockEnv, LEFT, Outcome, RIGHT,
                            state_of, WorldConfig)

QUIET = WorldConfig(speed_noise=0.0, turn_noise=0.0)


def pose_at(alpha_deg: float, distance: float) -> tuple[float, float, float]:
    """A pose on the wall's normal that sees the square at alpha and distance."""
    return distance, 0.0, math.pi - math.radians(alpha_deg)


def test_arc_matches_the_closed_form_circle() -> None:
    """Sampled arcs lie on the circle of radius v / omega around the turning centre."""
    x0, y0, th0, v, w = 1.0, -0.5, 0.3, 0.1, math.radians(5.0)
    t = np.linspace(0.0, 10.0, 11)
    x, y, th = arc_poses(x0, y0, th0, v, w, t)
    radius = v / w
    cx, cy = x0 - radius * math.sin(th0), y0 + radius * math.cos(th0)
    np.testing.assert_allclose(np.hypot(x - cx, y - cy), radius, rtol=1e-12)
    np.testing.assert_allclose(th, th0 + w * t, rtol=1e-12)
    np.testing.assert_allclose(x, cx + radius * np.sin(th), atol=1e-12)
    np.testing.assert_allclose(y, cy - radius * np.cos(th), atol=1e-12)


def test_arc_with_zero_turn_is_a_straight_line() -> None:
    """With omega = 0 the robot drives straight along its heading, with no division by zero."""
    x, y, th = arc_poses(0.0, 0.0, math.pi / 4, 0.2, 0.0, 2.0)
    assert (x, y) == pytest.approx((0.4 / math.sqrt(2), 0.4 / math.sqrt(2)))
    assert th == pytest.approx(math.pi / 4)


def test_left_turns_counter_clockwise_and_shrinks_a_positive_alpha() -> None:
    """Action 0 turns left (heading grows, REP-103), which brings a square on the left ahead."""
    env = DockEnv(QUIET)
    env.reset(options={'pose': pose_at(20.0, 2.0)})
    heading = env.pose[2]
    obs, *_ = env.step(LEFT)
    assert env.pose[2] - heading == pytest.approx(math.radians(5.0))
    assert obs[0] < math.radians(20.0)
    env.reset(options={'pose': pose_at(20.0, 2.0)})
    obs_right, *_ = env.step(RIGHT)
    assert obs_right[0] > math.radians(20.0)


def test_state_is_bearing_and_range_of_the_square() -> None:
    """A robot at (1, 1) facing -x sees the square 45 deg to its left at sqrt(2) m."""
    alpha, distance = state_of(np.array(1.0), np.array(1.0), np.array(math.pi))
    assert math.degrees(float(alpha)) == pytest.approx(45.0)
    alpha, distance = state_of(np.array(1.0), np.array(-1.0), np.array(math.pi))
    assert math.degrees(float(alpha)) == pytest.approx(-45.0)
    assert float(distance) == pytest.approx(math.sqrt(2))


def test_docking_straight_ahead_gives_the_goal_reward() -> None:
    """Heading straight at the square ends the trial docked with +100 (Table IV)."""
    env = DockEnv(QUIET)
    env.reset(options={'pose': (0.25, 0.0, math.pi)})
    rewards, infos = [], []
    while True:
        _, reward, terminated, truncated, info = env.step(LEFT if len(rewards) % 2 else RIGHT)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    assert infos[-1]['docked'] and infos[-1]['outcome'] == 'docked'
    assert rewards[-1] == 100.0
    assert terminated and not truncated
    assert all(r == -1.0 for r in rewards[:-1])


def test_arriving_with_a_large_alpha_is_a_miss() -> None:
    """Reaching 0.18 m with |alpha| > 5 deg fails with -50 instead of docking."""
    env = DockEnv(QUIET)
    env.reset(options={'pose': pose_at(15.0, 0.2)})
    _, reward, terminated, _, info = env.step(RIGHT)
    assert terminated and not info['docked']
    assert info['outcome'] == 'missed'
    assert reward == -50.0
    assert info['state'][1] == pytest.approx(0.18, abs=0.006)


@pytest.mark.parametrize('pose, limit', [
    (pose_at(78.0, 2.0), 'alpha'),
    (pose_at(-78.0, 2.0), 'alpha'),
    ((2.99, 0.0, 0.0), 'distance'),
])
def test_leaving_the_state_space_ends_with_minus_50(pose, limit: str) -> None:
    """Crossing |alpha| = 80 deg or distance = 3 m terminates with -50 (Table IV)."""
    env = DockEnv(QUIET)
    env.reset(options={'pose': pose})
    action = RIGHT if pose[2] < math.pi else LEFT
    _, reward, terminated, truncated, info = env.step(action)
    assert terminated and not truncated
    assert info['outcome'] == 'left_state_space'
    assert reward == -50.0
    alpha, distance = info['state']
    if limit == 'alpha':
        assert abs(math.degrees(alpha)) == pytest.approx(80.0, abs=0.5)
    else:
        assert distance == pytest.approx(3.0, abs=0.01)


def test_step_limit_truncates_without_terminating() -> None:
    """The step limit ends a trial as truncated (a time limit), not terminated."""
    env = DockEnv(dataclasses.replace(QUIET, max_steps=3))
    env.reset(options={'pose': pose_at(0.0, 2.5)})
    results = [env.step(i % 2) for i in range(3)]
    _, reward, terminated, truncated, info = results[-1]
    assert truncated and not terminated
    assert info['outcome'] == 'timed_out' and reward == -1.0
    assert not any(r[3] for r in results[:-1])
    with pytest.raises(RuntimeError, match='reset'):
        env.step(LEFT)


def test_seed_reproduces_episodes() -> None:
    """The same seed gives the same starts, noise and observations; another seed does not."""
    def episode(seed: int) -> list[np.ndarray]:
        env = make_env(seed=seed, alpha_noise_deg=1.0, distance_noise=0.02)
        obs, _ = env.reset()
        trace = [obs]
        for i in range(10):
            obs, _, terminated, truncated, _ = env.step(i % 2)
            trace.append(obs)
            if terminated or truncated:
                break
        return trace

    assert all(np.array_equal(a, b) for a, b in zip(episode(3), episode(3)))
    assert not np.array_equal(episode(3)[0], episode(4)[0])


def test_reset_seed_restarts_the_generator() -> None:
    """reset(seed=s) gives the same start whatever happened before."""
    env = make_env()
    first, _ = env.reset(seed=11)
    env.step(LEFT)
    again, _ = env.reset(seed=11)
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize('noise', [
    {},
    {'alpha_noise_deg': 1.0, 'alpha_bias_deg': 0.5, 'distance_noise': 0.02,
     'distance_bias_m': 0.01, 'dropout': 0.2},
    {'step_reward_reading': 'steps_to_go'},
])
def test_batch_of_one_matches_the_single_env_step_for_step(noise: dict) -> None:
    """With one generator seed, the batched twin reproduces the single env exactly."""
    config = WorldConfig(**noise)
    single = DockEnv(config, np.random.default_rng(5))
    batch = BatchDockEnv(1, config, np.random.default_rng(5))
    policy_rng = np.random.default_rng(0)
    for _ in range(100):
        obs, _ = single.reset()
        batch_obs, _ = batch.reset()
        np.testing.assert_allclose(batch_obs[0], obs, atol=1e-12)
        done = False
        while not done:
            action = int(policy_rng.integers(2))
            obs, reward, terminated, truncated, info = single.step(action)
            b_obs, b_reward, b_term, b_trunc, b_info = batch.step(np.array([action]))
            np.testing.assert_allclose(b_obs[0], obs, atol=1e-12)
            # The reading 'steps_to_go' rewards the distance, which numpy and math may round
            # one ulp apart.
            assert b_reward[0] == pytest.approx(reward, abs=1e-12)
            assert (b_term[0], b_trunc[0]) == (terminated, truncated)
            assert Outcome(b_info['outcome'][0]).name.lower() == info['outcome']
            done = terminated or truncated


def test_batch_matches_single_envs_robot_by_robot() -> None:
    """Noise-free, each robot of a batch follows the single env from the same start."""
    starts = BatchDockEnv(64, QUIET, np.random.default_rng(2)).sample_poses(64)
    batch = BatchDockEnv(64, QUIET)
    obs, _ = batch.reset(options={'poses': starts})
    actions = np.random.default_rng(1).integers(0, 2, size=(60, 64))
    trace = [obs]
    for row in actions:
        obs, *_ = batch.step(row)
        trace.append(obs)
    for i in range(64):
        env = DockEnv(QUIET)
        obs, _ = env.reset(options={'pose': starts[:, i]})
        for t, row in enumerate(actions):
            np.testing.assert_allclose(trace[t][i], obs, atol=1e-9)
            obs, _, terminated, truncated, _ = env.step(int(row[i]))
            if terminated or truncated:
                np.testing.assert_allclose(trace[t + 1][i], obs, atol=1e-9)
                np.testing.assert_allclose(trace[-1][i], obs, atol=1e-9)
                break


def test_ended_robots_stay_ended_until_reset_done() -> None:
    """A finished robot earns nothing more; reset_done restarts exactly the finished ones."""
    batch = BatchDockEnv(2, QUIET)
    batch.reset(options={'poses': np.array([pose_at(15.0, 0.2), pose_at(0.0, 2.0)]).T})
    _, reward, terminated, _, _ = batch.step(np.array([RIGHT, LEFT]))
    assert terminated.tolist() == [True, False]
    _, reward, terminated, _, _ = batch.step(np.array([RIGHT, LEFT]))
    assert reward[0] == 0.0 and not terminated[0]
    assert batch.reset_done().tolist() == [0]
    assert not batch.done.any()


def test_start_distribution_matches_its_documentation() -> None:
    """Starts are drawn in the documented ranges of distance, position and alpha."""
    config = WorldConfig()
    batch = BatchDockEnv(5000, config, np.random.default_rng(0))
    _, info = batch.reset()
    alpha, distance = info['state'].T
    assert distance.min() >= config.start_distance_m[0]
    assert distance.max() <= config.start_distance_m[1]
    assert np.degrees(np.abs(alpha)).max() <= config.start_alpha_deg + 1e-9
    assert np.degrees(np.abs(alpha)).max() > config.start_alpha_deg - 0.5
    position = np.degrees(np.arctan2(batch.pose[1], batch.pose[0]))
    assert np.abs(position).max() <= config.start_position_deg + 1e-9


def test_observation_noise_has_the_configured_statistics() -> None:
    """Observed alpha and distance differ from the truth by the configured bias and spread."""
    config = WorldConfig(alpha_noise_deg=2.0, alpha_bias_deg=1.0, distance_noise=0.05)
    batch = BatchDockEnv(20000, config, np.random.default_rng(0))
    obs, info = batch.reset()
    error_deg = np.degrees(obs[:, 0] - info['state'][:, 0])
    assert error_deg.mean() == pytest.approx(1.0, abs=0.05)
    assert error_deg.std() == pytest.approx(2.0, abs=0.05)
    ratio = obs[:, 1] / info['state'][:, 1]
    assert ratio.std() == pytest.approx(0.05, abs=0.002)


def test_dropout_repeats_the_previous_observation() -> None:
    """With dropout, some decisions see exactly the observation before."""
    env = make_env(seed=0, dropout=0.5)
    obs, _ = env.reset(options={'pose': pose_at(0.0, 2.5)})
    repeats = 0
    for i in range(10):
        new, *_ = env.step(i % 2)
        repeats += np.array_equal(new, obs)
        obs = new
    assert 2 <= repeats <= 8


@pytest.mark.parametrize('kwargs, message', [
    ({'forward_speed_m_s': 0.0}, 'forward_speed_m_s must be a positive number'),
    ({'start_distance_m': (0.1, 2.0)}, 'start_distance_m'),
    ({'dropout': 1.0}, 'dropout'),
])
def test_bad_configuration_is_refused_clearly(kwargs: dict, message: str) -> None:
    """Impossible constants raise ValueError naming the field."""
    with pytest.raises(ValueError, match=message):
        WorldConfig(**kwargs)


def test_make_env_refuses_unknown_overrides() -> None:
    """A misspelt override names itself and the known fields."""
    with pytest.raises(TypeError, match='speed_ms'):
        make_env(speed_ms=0.2)


def test_bad_actions_are_refused() -> None:
    """Actions other than 0 and 1 raise ValueError, in both envs."""
    env = make_env(seed=0)
    env.reset()
    with pytest.raises(ValueError, match='0 \\(left\\) or 1 \\(right\\)'):
        env.step(2)
    batch = env.batch(3, seed=0)
    batch.reset()
    with pytest.raises(ValueError, match='0 \\(left\\) or 1 \\(right\\)'):
        batch.step(np.array([0, 1, 5]))
    with pytest.raises(ValueError, match='shape'):
        batch.step(np.array([0, 1]))


@pytest.mark.parametrize('reading', ['constant', 'steps_to_go'])
def test_reward_model_agrees_with_the_steps_taken(reading: str) -> None:
    """The env's declared reward model gives the reward and ending of every simulated step."""
    env = make_env(seed=0, step_reward_reading=reading)
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(200):
        env.reset()
        done = False
        while not done:
            _, reward, terminated, truncated, info = env.step(int(rng.integers(2)))
            model_reward, model_terminated = env.reward_model(info['state'][None])
            assert model_terminated[0] == terminated
            assert model_reward[0] == reward
            checked += 1
            done = terminated or truncated
    assert checked > 1000


def test_make_env_takes_a_start_preset() -> None:
    """preset= picks a start distribution of dock_task; a field given beside it still wins."""
    env = make_env(preset='vicinity', start_alpha_deg=5.0, seed=3)
    assert env.config.start_distance_m == START_PRESETS['vicinity'].start_distance_m
    assert env.config.start_alpha_deg == 5.0
    for _ in range(50):
        _, info = env.reset()
        low, high = env.config.start_distance_m
        assert low <= info['state'][1] <= high
    with pytest.raises(TypeError, match='unknown preset'):
        make_env(preset='moon')
