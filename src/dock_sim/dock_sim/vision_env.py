"""Vision mode: the docking environment observed through the camera and the estimator.

It lives with the simulator (it renders the world) and uses the robot's own perception
(dock_perception), so the robot-side packages need no simulator. `make_env(**overrides)` wraps
dock_sim's environment: after every reset and step it renders
the robot's camera frame (noise, lighting and all), finds the square in it and estimates
alpha and distance with the geometric estimator, and that estimate is the observation; when
no square is found the previous observation is repeated and `info['visible']` is False. The
task's rewards and ends stay the world's. Use it as `experiment --env
dock_sim.vision_env:make_env`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dock_perception.camera_model import camera_from_info
from dock_perception.estimators import GeometricEstimator
from dock_perception.square_detector import SquareDetector

from dock_sim.render import Renderer, Scene
from dock_sim.world import make_env as make_state_env

__all__ = ['VisionDockEnv', 'make_env']


class VisionDockEnv:
    """A dock_sim environment whose observations come from rendered frames."""

    def __init__(self, env: Any, scene: Scene | None = None, seed: int | None = None) -> None:
        self.env = env
        self.config = env.config
        """The world's configuration (its ceiling bounds what vision mode can reach)."""
        self.renderer = Renderer(scene=scene or Scene(), rng=np.random.default_rng(seed))
        camera = camera_from_info(self.renderer.camera.camera_info())
        self.detector = SquareDetector(camera=camera)
        self.estimator = GeometricEstimator(camera, self.renderer.scene.square_size_m,
                                            self.renderer.camera.forward_m)
        self.n_actions = env.n_actions
        self.observation_low = env.observation_low
        self.observation_high = env.observation_high
        self.reward_model = env.reward_model
        self._obs = np.zeros(2)

    def _perceive(self, fallback: np.ndarray) -> tuple[np.ndarray, bool]:
        detection = self.detector.detect(self.renderer.render(self.env.pose))
        estimate = self.estimator.estimate(detection) if detection is not None else None
        if estimate is None:
            return fallback, False
        return np.array([estimate.alpha_rad, estimate.distance_m]), True

    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a trial; the first observation is what the camera sees of the start."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs, info['visible'] = self._perceive(obs)
        return self._obs.copy(), info

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One decision; the observation is perception's estimate after it."""
        _, reward, terminated, truncated, info = self.env.step(action)
        self._obs, info['visible'] = self._perceive(self._obs)
        return self._obs.copy(), reward, terminated, truncated, info


def make_env(**overrides: Any) -> VisionDockEnv:
    """dock_sim's environment in vision mode; keyword arguments as dock_sim.make_env's."""
    return VisionDockEnv(make_state_env(**overrides), seed=overrides.get('seed'))
