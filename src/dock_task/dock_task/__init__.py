"""The docking task of the paper's Table IV, defined once, in pure Python (no rclpy).

- `dock_task.task`: the state space's bounds, the goal, the rewards (`TaskConfig`), the
  outcomes of a trial (`Outcome`, numbered as dock_interfaces/TrialEvent), the outcome and
  reward of arriving at a state (`terminal_outcome`, `task_reward`), the control variables
  (`Control`) and the search for a square not in view (`Search`).
- `dock_task.starts`: the start distributions of the simulated worlds' presets.
- `dock_task.grids`: the readings of Table IV's "sampled every 10 degrees / 0.2 m".
- `dock_task.robot`: the robot's geometry (body, wheels, where the camera sits).

The simulator, the learner and perception import these; none of them defines its own.
"""

from dock_task.task import Control, Outcome, Search, TaskConfig, task_reward, terminal_outcome

__all__ = ['Control', 'Outcome', 'Search', 'TaskConfig', 'task_reward', 'terminal_outcome']
