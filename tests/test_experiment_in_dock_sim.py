"""The experiment runner's evaluation on dock_sim's world.

It lives beside the graph tests because the robot-side packages' own tests need no simulator.
"""

from __future__ import annotations

import dock_sim
import numpy as np
from dock_learning.experiment import evaluate, evaluate_agents
from dock_sim.ceiling import toward_square


def test_grouped_evaluation_keeps_each_agents_metrics_apart() -> None:
    """Agents evaluated in one batch get their own success; a group of one is evaluate()."""
    class Fixed:
        def __init__(self, policy):
            self.greedy_batch = policy

    env = dock_sim.make_env()
    toward = Fixed(toward_square)
    left = Fixed(lambda obs: np.zeros(len(obs), dtype=np.int64))
    (s_toward, _, steps), (s_left, _, _) = evaluate_agents(env, [toward, left], 200, [7], 100)
    assert s_toward > 0.8 and s_left < 0.2 and 10 < steps < 30
    assert evaluate_agents(env, [toward], 50, [3], 100)[0] == evaluate(env, toward, 50, 3, 100)
