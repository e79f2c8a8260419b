"""A tiny Gymnasium-style env that is not dock_sim, for the experiment's --env tests.

The robot starts 1 m away with a lateral offset; each decision moves it 0.1 m closer and
shifts the offset by -0.1 (action 0) or +0.1 (action 1). It docks when it arrives with
|offset| <= 0.15 (+10), fails when |offset| exceeds 0.5 or it arrives off target (-5).
"""

from __future__ import annotations

import numpy as np


class ToyEnv:
    """Single env; `bounds=False` hides the state box so --state-low/--state-high are needed."""

    n_actions = 2

    def __init__(self, bounds: bool = True, seed: int | None = None,
                 rewards: bool = False) -> None:
        if bounds:
            self.observation_low = np.array([-0.5, 0.0])
            self.observation_high = np.array([0.5, 1.0])
        if rewards:
            self.reward_model = reward_model
        self.rng = np.random.default_rng(seed)
        self.state = np.zeros(2)

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.state = np.array([self.rng.uniform(-0.3, 0.3), 1.0])
        return self.state.copy(), {}

    def step(self, action):
        offset = self.state[0] + (-0.1 if action == 0 else 0.1)
        distance = round(self.state[1] - 0.1, 6)
        self.state = np.array([offset, distance])
        if abs(offset) > 0.5:
            return self.state.copy(), -5.0, True, False, {'docked': False, 'outcome': 'left'}
        if distance <= 0:
            docked = abs(offset) <= 0.15
            return self.state.copy(), 10.0 if docked else -5.0, True, False, {
                'docked': docked, 'outcome': 'docked' if docked else 'missed'}
        return self.state.copy(), -0.1, False, False, {'docked': False, 'outcome': 'running'}


CALLS: list[int] = []
"""How many states each call of reward_model judged (tests check the runner passes it on)."""


def reward_model(next_obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The toy task's reward function, as `rewards=True` declares it: (reward, terminated)."""
    offset, distance = np.asarray(next_obs, dtype=float).reshape(-1, 2).T
    CALLS.append(len(offset))
    left = np.abs(offset) > 0.5
    arrived = ~left & (distance <= 1e-9)
    docked = arrived & (np.abs(offset) <= 0.15)
    terminated = left | arrived
    return np.where(docked, 10.0, np.where(terminated, -5.0, -0.1)), terminated


def make_env(**kwargs) -> ToyEnv:
    """Return the toy env (no batch(): the experiment evaluates it trial by trial)."""
    return ToyEnv(**kwargs)
