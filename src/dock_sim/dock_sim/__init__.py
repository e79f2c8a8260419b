"""The paper's docking world: kinematics, task, camera renderer and the sim node.

`dock_sim:make_env` is the Gymnasium-style environment that `experiment --env` uses by default.
"""

from dock_sim.world import BatchDockEnv, DockEnv, make_env, Outcome, WorldConfig

__all__ = ['BatchDockEnv', 'DockEnv', 'Outcome', 'WorldConfig', 'make_env']
