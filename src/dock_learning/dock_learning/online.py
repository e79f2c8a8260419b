"""Learning online, trial by trial, from a stream of perceptions: the robot's side of the task.

`OnlineTrials` is the state machine learner_node wraps. It is told every observation
(`observe`) and asked, every control period, for a decision (`decide`) and, more often, for
the command to keep sending (`command`). A trial starts when the square is seen inside the
state space; while it is not seen the robot searches, turning in 10 degree steps (Section V.B).
A trial ends at the goal, on leaving the state space (the square lost for `lost_limit` decisions
counts as leaving it), at the step limit, or interrupted when observations stop arriving.
Rewards come from the perceptions alone, as on the real robot (Table IV).

Nothing is lost: every learning transition is appended to a journal, flushed and synced, before
the agent learns from it; the agent and the trial log are written atomically after each trial
(by `update()`, which the next decision makes if the caller has not: a caller sends the stop
first, then lets the policy update run).
A learner restarted on the same checkpoint folder replays the journal's transitions the saved
agent had not yet seen, so a kill -9 at any moment loses no sample.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
import pathlib
from typing import Any

import numpy as np

from dock_learning.agent import Agent
from dock_learning.algorithms import load_agent
from dock_task.task import Control, Outcome, Search, TaskConfig, terminal_outcome

__all__ = ['Checkpoint', 'Outcome', 'OnlineTrials', 'TrialConfig', 'TrialEvent']


@dataclasses.dataclass(frozen=True)
class TrialConfig(Search, Control, TaskConfig):
    """The task as the robot perceives it (Table IV, from dock_task), and how trials are run."""

    obs_timeout_s: float = 0.5
    """Stop, and interrupt the trial, when the newest observation is older than this."""
    restart_delay_s: float = 0.5
    """After a trial ends, wait this long (for the robot to be reset) before the next starts."""
    lost_limit: int = 2
    """Decisions in a row without the square that end a trial as having left the state space."""
    max_steps: int = 60
    """Decisions before a trial is cut off (truncated)."""
    eval_every: int = 5
    """After this many learning trials, run evaluation trials (0: never)."""
    eval_trials: int = 10
    """Greedy trials per evaluation."""
    eval_first: bool = False
    """Also evaluate before the first learning trial (a learning curve's 0-trial point)."""

    def __post_init__(self) -> None:
        TaskConfig.__post_init__(self)
        Control.__post_init__(self)
        Search.__post_init__(self)


@dataclasses.dataclass(frozen=True)
class TrialEvent:
    """A trial started or ended."""

    trial: int
    outcome: Outcome
    steps: int
    total_reward: float
    learning: bool


class Checkpoint:
    """A folder holding the agent, the trial log and the journal of every sample."""

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = pathlib.Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.agent_path = self.folder / 'agent.npz'
        self.trials_path = self.folder / 'trials.json'
        self.journal_path = self.folder / 'samples.jsonl'
        self._journal = None

    def append_sample(self, sample: dict[str, Any]) -> None:
        """Append one transition to the journal and make it durable before returning."""
        if self._journal is None:
            self._journal = open(self.journal_path, 'a', encoding='utf-8')
        self._journal.write(json.dumps(sample) + '\n')
        self._journal.flush()
        os.fsync(self._journal.fileno())

    def samples(self) -> list[dict[str, Any]]:
        """Every complete journal line (a line cut by a crash is dropped)."""
        if not self.journal_path.exists():
            return []
        samples = []
        for line in self.journal_path.read_text(encoding='utf-8').splitlines():
            try:
                samples.append(json.loads(line))
            except json.JSONDecodeError:
                break
        return samples

    def write_trials(self, trials: list[dict[str, Any]]) -> None:
        """Write the trial log atomically."""
        tmp = self.trials_path.with_suffix('.json.tmp')
        with open(tmp, 'w', encoding='utf-8') as f:
            json.dump(trials, f, indent=1)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.trials_path)

    def trials(self) -> list[dict[str, Any]]:
        """The trial log, empty when there is none yet."""
        if not self.trials_path.exists():
            return []
        return json.loads(self.trials_path.read_text(encoding='utf-8'))

    def close(self) -> None:
        """Close the journal."""
        if self._journal is not None:
            self._journal.close()
            self._journal = None


class _Phase(enum.Enum):
    WAITING = 'waiting'
    SEARCHING = 'searching'
    TRIAL = 'trial'


class OnlineTrials:
    """Run docking trials for an agent from observations and clock ticks."""

    def __init__(self, agent: Agent, config: TrialConfig | None = None,
                 checkpoint: Checkpoint | None = None) -> None:
        self.agent = agent
        self.config = config or TrialConfig()
        self.checkpoint = checkpoint
        self.log: list[dict[str, Any]] = checkpoint.trials() if checkpoint else []
        self.trial = len(self.log)
        self.learning_trials = sum(1 for t in self.log if t['learning'])
        self._evaluations_left = 0
        self._phase = _Phase.WAITING
        self._obs: tuple[float, bool, float, float] | None = None
        self._ended_t = -math.inf
        self._search_t = 0.0
        self._command = (0.0, 0.0)
        self._state: np.ndarray | None = None
        self._action = 0
        self._steps = 0
        self._return = 0.0
        self._lost = 0
        self._learning = True
        self._update_pending = False
        self._checkpoint_pending = False
        if checkpoint is not None:
            self._replay_journal()

    @classmethod
    def resume(cls, checkpoint: Checkpoint, fresh_agent: Agent,
               config: TrialConfig | None = None) -> OnlineTrials:
        """Continue from a checkpoint folder, or start with fresh_agent if it holds none."""
        config = config or TrialConfig()
        agent = load_agent(checkpoint.agent_path, config.reward_model) \
            if checkpoint.agent_path.exists() else fresh_agent
        return cls(agent, config, checkpoint)

    @property
    def in_trial(self) -> bool:
        """True while a trial runs."""
        return self._phase == _Phase.TRIAL

    @property
    def learning(self) -> bool:
        """True when the current (or next) trial learns; False for evaluation trials."""
        return self._learning

    def _replay_journal(self) -> None:
        """Teach the agent the journal's samples it had not seen when it was saved.

        They belong to the trial that was running when the learner stopped: it is closed here
        as interrupted, and its policy update made.
        """
        unseen = self.checkpoint.samples()[self.agent.steps:]
        if not unseen:
            return
        for s in unseen:
            self.agent.observe(np.array(s['obs']), s['action'], s['reward'],
                               np.array(s['next_obs']), s['terminated'], s['truncated'])
        self.agent.end_trial()
        self.trial = unseen[-1]['trial']
        self.learning_trials += 1
        self.log.append({'trial': self.trial, 'outcome': Outcome.INTERRUPTED.name.lower(),
                         'steps': len(unseen), 'return': sum(s['reward'] for s in unseen),
                         'learning': True, 'end_time_s': None})
        self.agent.save(self.checkpoint.agent_path)
        self.checkpoint.write_trials(self.log)

    def observe(self, t: float, visible: bool, alpha: float, distance: float) -> list[TrialEvent]:
        """Take an observation stamped t; may end the trial at the goal or the state's edge."""
        self._obs = (t, bool(visible), float(alpha), float(distance))
        if self._phase != _Phase.TRIAL or not visible:
            return []
        outcome = terminal_outcome(alpha, distance, self.config)
        if outcome is None:
            return []
        c = self.config
        reward = c.goal_reward if outcome == Outcome.DOCKED else c.fail_reward
        return self._end(t, outcome, reward, np.array([alpha, distance]), terminated=True)

    def decide(self, t: float) -> list[TrialEvent]:
        """Make the decision of the control period that starts at t."""
        self.update()
        c = self.config
        events: list[TrialEvent] = []
        fresh = self._fresh(t)
        if self._phase == _Phase.TRIAL:
            if not fresh:
                return self._end(t, Outcome.INTERRUPTED, 0.0, None, terminated=False)
            _, visible, alpha, distance = self._obs
            if not visible:
                self._lost += 1
                if self._lost >= c.lost_limit:
                    return self._end(t, Outcome.LEFT_STATE_SPACE, c.fail_reward, self._state,
                                     terminated=True)
                return events
            self._lost = 0
            obs = np.array([alpha, distance])
            self._steps += 1
            self._learn(obs, c.step_reward, False, self._steps >= c.max_steps)
            self._return += c.step_reward
            if self._steps >= c.max_steps:
                return self._end(t, Outcome.TIMED_OUT, None, obs, terminated=False)
            self._act(obs)
            return events
        if not fresh or self._obs[0] <= self._ended_t + c.restart_delay_s:
            self._phase, self._command = _Phase.WAITING, (0.0, 0.0)
            return events
        _, visible, alpha, distance = self._obs
        if visible and terminal_outcome(alpha, distance, self.config) is None:
            return self._start(t, np.array([alpha, distance]))
        if self._phase != _Phase.SEARCHING:
            self._phase, self._search_t = _Phase.SEARCHING, t
        return events

    def command(self, t: float) -> tuple[tuple[float, float], list[TrialEvent]]:
        """The (speed, turn rate) to send at t; stops, and interrupts a trial, on stale data."""
        if not self._fresh(t):
            events = self._end(t, Outcome.INTERRUPTED, 0.0, None, terminated=False) \
                if self._phase == _Phase.TRIAL else []
            self._phase, self._command = _Phase.WAITING, (0.0, 0.0)
            return (0.0, 0.0), events
        if self._phase == _Phase.SEARCHING:
            return self._search_command(t), []
        return self._command, []

    def _search_command(self, t: float) -> tuple[float, float]:
        """Turn in place by one search step, then hold still for a control period to look."""
        c = self.config
        turn_s = c.search_step_deg / c.search_turn_rate_deg_s
        phase = (t - self._search_t) % (turn_s + c.control_period_s)
        return (0.0, math.radians(c.search_turn_rate_deg_s)) if phase < turn_s else (0.0, 0.0)

    def _fresh(self, t: float) -> bool:
        return self._obs is not None and t - self._obs[0] <= self.config.obs_timeout_s

    def _start(self, t: float, obs: np.ndarray) -> list[TrialEvent]:
        c = self.config
        due = c.eval_every and (self.learning_trials % c.eval_every == 0 if self.learning_trials
                                else c.eval_first and not self.log)
        if self._evaluations_left == 0 and due and (not self.log or self.log[-1]['learning']):
            self._evaluations_left = c.eval_trials
        self._learning = self._evaluations_left == 0
        self.trial += 1
        self._phase, self._steps, self._return, self._lost = _Phase.TRIAL, 0, 0.0, 0
        self._act(obs)
        return [TrialEvent(self.trial, Outcome.STARTED, 0, 0.0, self._learning)]

    def _act(self, obs: np.ndarray) -> None:
        c = self.config
        self._state = obs
        self._action = self.agent.act(obs) if self._learning else self.agent.greedy(obs)
        turn = math.radians(c.turn_rate_deg_s) * (1.0 if self._action == 0 else -1.0)
        self._command = (c.forward_speed_m_s, turn)

    def _learn(self, next_obs: np.ndarray, reward: float, terminated: bool,
               truncated: bool) -> None:
        if not self._learning or self._state is None:
            return
        if self.checkpoint is not None:
            self.checkpoint.append_sample({
                'trial': self.trial, 'obs': self._state.tolist(), 'action': self._action,
                'reward': reward, 'next_obs': next_obs.tolist(), 'terminated': terminated,
                'truncated': truncated})
        self.agent.observe(self._state, self._action, reward, next_obs, terminated, truncated)

    def _end(self, t: float, outcome: Outcome, reward: float | None,
             next_obs: np.ndarray | None, terminated: bool) -> list[TrialEvent]:
        """Close the trial: the last transition (if any) and the log; the robot stops.

        The policy update and the checkpoint wait for update(), so a caller can send the stop
        first: the update can take longer than a control period.
        """
        if reward is not None and next_obs is not None and outcome != Outcome.INTERRUPTED:
            self._steps += 1
            self._learn(next_obs, reward, terminated, not terminated)
            self._return += reward
        if self._learning:
            self._update_pending = bool(self._steps)
            self.learning_trials += 1
        elif self._evaluations_left:
            self._evaluations_left -= 1
        event = TrialEvent(self.trial, outcome, self._steps, self._return, self._learning)
        self.log.append({'trial': self.trial, 'outcome': outcome.name.lower(),
                         'steps': self._steps, 'return': self._return,
                         'learning': self._learning, 'end_time_s': t})
        self._checkpoint_pending = True
        self._phase, self._command, self._ended_t = _Phase.WAITING, (0.0, 0.0), t
        self._state = None
        return [event]

    def update(self) -> None:
        """Make the policy update of the trial that ended, and write the checkpoint."""
        if self._update_pending:
            self.agent.end_trial()
        if self._checkpoint_pending and self.checkpoint is not None:
            if self._update_pending:
                self.agent.save(self.checkpoint.agent_path)
            self.checkpoint.write_trials(self.log)
        self._update_pending = self._checkpoint_pending = False
