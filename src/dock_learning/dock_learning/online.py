"""Learning online, trial by trial, from a stream of perceptions: the robot's side of the task.

`OnlineTrials` is the state machine learner_node wraps. It is told every observation
(`observe`) and asked, every control period, for a decision (`decide`) and, more often, for
the command to keep sending (`command`). A trial starts when the square is seen inside the
state space; while it is not seen the robot searches, turning in 10 degree steps (Section V.B).
A trial ends at the goal, on leaving the state space (the square lost for `lost_limit` decisions
counts as leaving it), at the step limit, on a bump (docked if it came at the goal, else missed,
a failure: see command), or interrupted when observations stop arriving or on a cliff or wheel
drop.
Rewards come from the perceptions alone, as on the real robot (Table IV).

Never uncommanded motion: an observation is fresh by its arrival time on the caller's clock
(`arrived`, compared with the `clock` given to `decide`/`command`), never by its header stamp, so
a stamp from the future cannot keep the robot driving; such a stamp is refused outright. Values
are screened before anything uses them: a non-finite bearing or distance counts as the square
not seen, a negative distance is refused.

Between trials the robot is put back at a start: by someone else (the simulator on dock/trial,
or a person; `restart_delay_s` leaves them time), or, given a `reset` (a
`dock_learning.reset.DriveReset`), by driving itself there; reset commands are never learning
steps and never journaled. `pause()` stops the robot and interrupts the running trial until
`unpause()`.

Nothing is lost, and the journal is the truth: every learning transition is appended to a
journal, flushed and synced, before the agent learns from it; the agent and the trial log are
written atomically after each trial (by `update()`, which the next decision makes if the caller
has not: a caller sends the stop first, then lets the policy update run). The saved agent is a
cache of the journal: a learner restarted on the same checkpoint folder replays the journal's
transitions the saved agent had not yet seen (so a kill -9 at any moment loses no sample), and
rebuilds the agent from the whole journal when the saved one is missing, unreadable or does not
match it. A line a crash cut short is truncated away when the journal is opened, and an
unreadable line is skipped and counted, each reported.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import logging
import math
import os
import pathlib
import tempfile
from typing import Any, Callable, NamedTuple, Protocol

import numpy as np

from dock_learning.agent import Agent
from dock_learning.algorithms import load_agent
from dock_learning.errors import DockLearningError, SampleError
from dock_task.task import (Control, contact_state, Outcome, Search, TaskConfig,
                            terminal_outcome)

__all__ = ['Checkpoint', 'CheckpointError', 'Outcome', 'OnlineTrials', 'Reporter',
           'TrialConfig', 'TrialEvent', 'Transition']

Reporter = Callable[[str, str], None]
"""report(kind, message): something was refused or repaired; kind names what, for throttling."""

_LOG = logging.getLogger(__name__)


def _log_report(kind: str, message: str) -> None:
    _LOG.warning(message)


@dataclasses.dataclass(frozen=True)
class TrialConfig(Search, Control, TaskConfig):
    """The task as the robot perceives it (Table IV, from dock_task), and how trials are run."""

    obs_timeout_s: float = 0.5
    """Stop, and interrupt the trial, when the newest observation arrived longer ago than this."""
    future_stamp_tolerance_s: float = 0.25
    """Refuse an observation stamped more than this ahead of the receiver's clock."""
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
    """A trial started or ended (or the reset after it gave up: the reason says why)."""

    trial: int
    outcome: Outcome
    steps: int
    total_reward: float
    learning: bool
    reason: str = ''


@dataclasses.dataclass(frozen=True)
class Transition:
    """One step of a trial as it was acted on; in a learning trial, one journaled sample."""

    t: float
    """Stamp of the observation that ended the step."""
    trial: int
    step: int
    """Steps of the trial up to and including this one (from 1)."""
    learning: bool
    obs: tuple[float, float]
    action: int
    reward: float
    next_obs: tuple[float, float]
    terminated: bool
    truncated: bool


class ResetStatus(Protocol):
    """What a drive reset's step returns (dock_learning.reset.ResetStatus)."""

    command: tuple[float, float]
    done: bool
    failed: str | None


class DriveResetLike(Protocol):
    """The drive reset's interface (dock_learning.reset.DriveReset)."""

    def begin(self, t: float, outcome: Outcome) -> None: ...

    def step(self, t: float, obs: tuple[bool, float, float] | None,
             odom: tuple[float, float, float] | None, hazard: str | None) -> ResetStatus: ...

    def locate(self, alpha: float, distance: float, odom: tuple[float, float, float]) -> None:
        ...


class CheckpointError(DockLearningError, OSError):
    """The checkpoint folder cannot be written, or its trial log cannot be read."""


_SAMPLE_KEYS = ('trial', 'obs', 'action', 'reward', 'next_obs', 'terminated', 'truncated')


def _valid_sample(sample: Any) -> bool:
    """True when a parsed journal line has the shape append_sample writes, values finite."""
    if not isinstance(sample, dict) or any(k not in sample for k in _SAMPLE_KEYS):
        return False
    try:
        obs = np.asarray(sample['obs'], dtype=float)
        next_obs = np.asarray(sample['next_obs'], dtype=float)
        reward = float(sample['reward'])
    except (TypeError, ValueError):
        return False
    return (obs.shape == (2,) and next_obs.shape == (2,) and bool(np.isfinite(obs).all())
            and bool(np.isfinite(next_obs).all()) and math.isfinite(reward)
            and isinstance(sample['action'], int) and not isinstance(sample['action'], bool)
            and isinstance(sample['trial'], int))


class Checkpoint:
    """A folder holding the agent, the trial log and the journal of every sample.

    Opening it makes sure it can be written (raising CheckpointError, so a learner refuses to
    start rather than finding out after the robot drove) and repairs a last line a crash cut.
    """

    def __init__(self, folder: str | os.PathLike, report: Reporter | None = None) -> None:
        self.folder = pathlib.Path(folder)
        self.report = _log_report if report is None else report
        self.agent_path = self.folder / 'agent.npz'
        self.trials_path = self.folder / 'trials.json'
        self.journal_path = self.folder / 'samples.jsonl'
        self.skipped_lines: list[int] = []
        """Numbers (from 1) of the journal lines the last read could not use."""
        self._reported_lines: list[int] = []
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            fd, probe = tempfile.mkstemp(dir=self.folder, prefix='.write_test')
            os.close(fd)
            os.unlink(probe)
            self._repair_cut_line()
            self._journal = open(self.journal_path, 'a', encoding='utf-8')
        except OSError as exc:
            raise CheckpointError(
                f'checkpoint folder {self.folder} cannot be written ({exc.strerror or exc}); '
                'give checkpoint_dir a folder this user can write to') from None

    def _repair_cut_line(self) -> None:
        """Truncate a last line that has no newline (a write a crash cut short)."""
        if not self.journal_path.exists():
            return
        with open(self.journal_path, 'rb+') as f:
            data = f.read()
            if not data or data.endswith(b'\n'):
                return
            keep = data.rfind(b'\n') + 1
            f.truncate(keep)
            f.flush()
            os.fsync(f.fileno())
        self.report('journal_cut', f'{self.journal_path}: its last line was cut short (a write '
                                   f'interrupted by a crash); truncated {len(data) - keep} '
                                   'bytes away')

    def append_sample(self, sample: dict[str, Any]) -> None:
        """Append one transition to the journal and make it durable before returning."""
        self._journal.write(json.dumps(sample) + '\n')
        self._journal.flush()
        os.fsync(self._journal.fileno())

    def samples(self) -> list[dict[str, Any]]:
        """Every usable journal line, in order; unusable ones are skipped, counted, reported."""
        if not self.journal_path.exists():
            return []
        samples = []
        self.skipped_lines = []
        text = self.journal_path.read_bytes().decode('utf-8', errors='replace')
        for number, line in enumerate(text.splitlines(), start=1):
            try:
                sample = json.loads(line)
            except json.JSONDecodeError:
                sample = None
            if _valid_sample(sample):
                samples.append(sample)
            else:
                self.skipped_lines.append(number)
        if self.skipped_lines and self.skipped_lines != self._reported_lines:
            self._reported_lines = list(self.skipped_lines)
            shown = ', '.join(str(n) for n in self.skipped_lines[:10])
            self.report('journal_bad_lines',
                        f'{self.journal_path}: skipped {len(self.skipped_lines)} unreadable '
                        f'line(s) (line {shown}{", ..." if len(self.skipped_lines) > 10 else ""}'
                        f'); {len(samples)} samples read')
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
        try:
            return json.loads(self.trials_path.read_text(encoding='utf-8'))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise CheckpointError(f'trial log {self.trials_path} cannot be read ({exc}); move '
                                  'it away to start the trial count again') from None

    def close(self) -> None:
        """Close the journal."""
        if not self._journal.closed:
            self._journal.close()


class _Phase(enum.Enum):
    WAITING = 'waiting'
    SEARCHING = 'searching'
    TRIAL = 'trial'
    RESETTING = 'resetting'
    PAUSED = 'paused'
    STOPPED = 'stopped'


class _Obs(NamedTuple):
    t: float
    arrived: float
    visible: bool
    alpha: float
    distance: float
    latency: float
    """How long after its stamp it arrived (the receiver's time on the stamp's clock less the
    stamp), 0 where unknown or beyond obs_timeout_s (clocks apart): the robot moved meanwhile."""


Event = TrialEvent | Transition


class OnlineTrials:
    """Run docking trials for an agent from observations and clock ticks."""

    def __init__(self, agent: Agent, config: TrialConfig | None = None,
                 checkpoint: Checkpoint | None = None, reset: DriveResetLike | None = None,
                 report: Reporter | None = None) -> None:
        self.agent = agent
        self.config = config or TrialConfig()
        self.checkpoint = checkpoint
        self.reset = reset
        self.report = _log_report if report is None else report
        self.log: list[dict[str, Any]] = checkpoint.trials() if checkpoint else []
        self.trial = len(self.log)
        self.learning_trials = sum(1 for t in self.log if t['learning'])
        self._evaluations_left = 0
        self._phase = _Phase.WAITING
        self._obs: _Obs | None = None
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
               config: TrialConfig | None = None, reset: DriveResetLike | None = None,
               report: Reporter | None = None) -> OnlineTrials:
        """Continue from a checkpoint folder, or start with fresh_agent if it holds none.

        The journal is the truth: when the saved agent is missing, cannot be read, or has
        learned more samples than the journal holds or the journal has unreadable lines (so
        the two cannot be lined up), fresh_agent is taught the whole journal instead.
        """
        config = config or TrialConfig()
        report = checkpoint.report if report is None else report
        samples = checkpoint.samples()
        agent, why = None, None
        if checkpoint.agent_path.exists():
            try:
                agent = load_agent(checkpoint.agent_path, config.reward_model)
            # Whatever the damage (zip, npy, JSON, CRC), the journal can rebuild the cache.
            except Exception as exc:  # noqa: BLE001
                why = f'{checkpoint.agent_path} cannot be read ({type(exc).__name__}: {exc})'
            else:
                if agent.steps > len(samples):
                    why = (f'{checkpoint.agent_path} has learned {agent.steps} samples but the '
                           f'journal holds {len(samples)}')
                elif checkpoint.skipped_lines:
                    why = (f'the journal has unreadable lines, so {checkpoint.agent_path} '
                           'cannot be lined up with it')
        elif samples:
            why = f'{checkpoint.agent_path} is missing'
        if why is not None:
            agent = fresh_agent
            trials = teach(agent, samples, {t['trial'] for t in checkpoint.trials()})
            report('agent_rebuilt', f'{why}: rebuilt the agent from the journal '
                                    f'{checkpoint.journal_path} ({agent.steps} samples of '
                                    f'{trials} trials)')
            agent.save(checkpoint.agent_path)
        return cls(agent or fresh_agent, config, checkpoint, reset, report)

    @property
    def in_trial(self) -> bool:
        """True while a trial runs."""
        return self._phase == _Phase.TRIAL

    @property
    def paused(self) -> bool:
        """True between pause() and unpause()."""
        return self._phase == _Phase.PAUSED

    @property
    def stopped(self) -> bool:
        """True when the drive reset gave up: the robot stays still until unpause()."""
        return self._phase == _Phase.STOPPED

    @property
    def resetting(self) -> bool:
        """True while the drive reset brings the robot to a new start."""
        return self._phase == _Phase.RESETTING

    @property
    def observation_t(self) -> float | None:
        """The stamp of the newest observation taken (refused ones are not), or None."""
        return None if self._obs is None else self._obs.t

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
        self.trial = max(self.trial, unseen[-1]['trial'])
        self.learning_trials += 1
        self.log.append({'trial': self.trial, 'outcome': Outcome.INTERRUPTED.name.lower(),
                         'steps': len(unseen), 'return': sum(s['reward'] for s in unseen),
                         'learning': True, 'end_time_s': None})
        self.agent.save(self.checkpoint.agent_path)
        self.checkpoint.write_trials(self.log)

    def observe(self, t: float, visible: bool, alpha: float, distance: float,
                arrived: float | None = None, now: float | None = None) -> list[Event]:
        """Take an observation stamped t; may end the trial at the goal or the state's edge.

        arrived: when it arrived, on the clock later given to decide() and command() (default
        t); now: the receiver's time on the stamp's clock, to refuse a stamp from the future.
        """
        c = self.config
        if now is not None and t - now > c.future_stamp_tolerance_s:
            self.report('future_stamp', f'refused an observation stamped {t - now:.3f} s in '
                                        f'the future (more than {c.future_stamp_tolerance_s} '
                                        's ahead of this clock)')
            return []
        visible = bool(visible)
        alpha, distance = float(alpha), float(distance)
        if visible and not (math.isfinite(alpha) and math.isfinite(distance)):
            self.report('non_finite', f'observation visible with alpha {alpha} and distance '
                                      f'{distance}: not finite, taken as the square not seen')
            visible = False
        if visible and distance < 0.0:
            self.report('negative_distance', f'refused an observation with distance '
                                             f'{distance} m (a distance cannot be negative)')
            return []
        if visible:
            # A bearing is an angle: 2 pi + 0.02 rad is 0.02 rad.
            alpha = math.remainder(alpha, 2.0 * math.pi)
        latency = 0.0 if now is None or not 0.0 <= now - t <= c.obs_timeout_s else now - t
        self._obs = _Obs(t, t if arrived is None else arrived, visible, alpha, distance, latency)
        if self._phase != _Phase.TRIAL or not visible:
            return []
        outcome = terminal_outcome(alpha, distance, c)
        if outcome is None:
            return []
        reward = c.goal_reward if outcome == Outcome.DOCKED else c.fail_reward
        return self._end(t, outcome, reward, np.array([alpha, distance]), terminated=True)

    def decide(self, t: float, clock: float | None = None) -> list[Event]:
        """Make the decision of the control period that starts at t (clock: see observe)."""
        self.update()
        c = self.config
        events: list[Event] = []
        if self._phase in (_Phase.RESETTING, _Phase.PAUSED, _Phase.STOPPED):
            return events
        fresh = self._fresh(t if clock is None else clock)
        if self._phase == _Phase.TRIAL:
            if not fresh:
                return self._end(t, Outcome.INTERRUPTED, 0.0, None, terminated=False,
                                 reason=self._stale_reason())
            if not self._obs.visible:
                self._lost += 1
                if self._lost >= c.lost_limit:
                    return self._end(t, Outcome.LEFT_STATE_SPACE, c.fail_reward, self._state,
                                     terminated=True)
                return events
            self._lost = 0
            obs = np.array([self._obs.alpha, self._obs.distance])
            self._steps += 1
            reward = c.step_reward_at(self._obs.distance)
            events += self._learn(t, obs, reward, False, self._steps >= c.max_steps)
            self._return += reward
            if self._steps >= c.max_steps:
                return events + self._end(t, Outcome.TIMED_OUT, None, obs, terminated=False)
            self._act(obs)
            return events
        if not fresh or self._obs.t <= self._ended_t + c.restart_delay_s:
            self._phase, self._command = _Phase.WAITING, (0.0, 0.0)
            return events
        if self._obs.visible and terminal_outcome(self._obs.alpha, self._obs.distance,
                                                  c) is None:
            return self._start(t, np.array([self._obs.alpha, self._obs.distance]))
        if self._phase != _Phase.SEARCHING:
            self._phase, self._search_t = _Phase.SEARCHING, t
        return events

    def command(self, t: float, clock: float | None = None,
                odom: tuple[float, float, float] | None = None,
                hazard: str | None = None) -> tuple[tuple[float, float], list[Event]]:
        """The (speed, turn rate) to send at t; stops, and interrupts a trial, on stale data.

        clock: see observe; odom (x, y, yaw) goes to the drive reset while it runs (and, in a
        trial, with the square in view, to its locate until it knows the wall), and so does
        hazard (an active one's name: 'bumper', 'cliff', 'wheel_drop'). A hazard ends a
        trial at once, the robot stopped: a bump at the state dead-reckoned from the newest
        sight (dock_task's contact_state), docked if that is at the goal (the bumper came
        before a camera frame showed it), else a failure (the robot met the wall or something
        else before the goal: the fail reward, terminated); a cliff or a wheel drop
        interrupted (no sample of the step: the agent did not cause it).
        """
        fresh = self._fresh(t if clock is None else clock)
        if self._phase in (_Phase.PAUSED, _Phase.STOPPED):
            return (0.0, 0.0), []
        if self._phase == _Phase.RESETTING:
            return self._reset_command(t, fresh, odom, hazard)
        if self._phase == _Phase.TRIAL and hazard is not None:
            return (0.0, 0.0), self._end_on_hazard(t, t if clock is None else clock, fresh,
                                                   hazard)
        if not fresh:
            events = self._end(t, Outcome.INTERRUPTED, 0.0, None, terminated=False,
                               reason=self._stale_reason()) \
                if self._phase == _Phase.TRIAL else []
            if self._phase != _Phase.RESETTING:
                self._phase, self._command = _Phase.WAITING, (0.0, 0.0)
            return (0.0, 0.0), events
        if self._phase == _Phase.SEARCHING:
            return self._search_command(t), []
        if self._phase == _Phase.TRIAL and self.reset is not None and odom is not None \
                and self._obs.visible:
            # The reset after the trial starts from its last sighting; the session's first
            # start, in front of the square, gives the wall's normal (dock_learning.reset).
            self.reset.locate(self._obs.alpha, self._obs.distance, odom)
        return self._command, []

    def _end_on_hazard(self, t: float, clock: float, fresh: bool, hazard: str) -> list[Event]:
        c = self.config
        if hazard != 'bumper':
            return self._end(t, Outcome.INTERRUPTED, 0.0, None, terminated=False,
                             reason=f'{hazard.replace("_", " ")} during the trial')
        if fresh and self._obs.visible:
            speed, turn_rate = self._command
            # From the moment of the sight's frame: perception's latency is motion too.
            next_obs = np.array(contact_state(self._obs.alpha, self._obs.distance, speed,
                                              turn_rate,
                                              clock - self._obs.arrived + self._obs.latency))
        else:
            next_obs = self._state
        if next_obs is not None and terminal_outcome(*next_obs, c) == Outcome.DOCKED:
            return self._end(t, Outcome.DOCKED, c.goal_reward, next_obs, terminated=True,
                             reason=f'touched the dock at the goal (bumper): alpha '
                                    f'{math.degrees(next_obs[0]):.1f} deg, distance '
                                    f'{next_obs[1]:.3f} m, dead-reckoned from the last sight')
        return self._end(t, Outcome.MISSED, c.fail_reward, next_obs, terminated=True,
                         reason='bumped into something before the goal (bumper)')

    def _reset_command(self, t: float, fresh: bool, odom: tuple[float, float, float] | None,
                       hazard: str | None) -> tuple[tuple[float, float], list[Event]]:
        obs = (self._obs.visible, self._obs.alpha, self._obs.distance) if fresh else None
        status = self.reset.step(t, obs, odom, hazard)
        if status.failed is not None:
            self._phase, self._command = _Phase.STOPPED, (0.0, 0.0)
            return (0.0, 0.0), [TrialEvent(self.trial, Outcome.RESET_FAILED, 0, 0.0,
                                           self._learning, reason=status.failed)]
        if status.done:
            # The reset brought the robot to a start: the next fresh sight begins a trial.
            self._phase, self._command, self._ended_t = _Phase.WAITING, (0.0, 0.0), -math.inf
            return (0.0, 0.0), []
        return (float(status.command[0]), float(status.command[1])), []

    def pause(self, t: float, reason: str = 'paused') -> list[Event]:
        """Stop the robot and interrupt the running trial; no trial starts until unpause()."""
        events = self._end(t, Outcome.INTERRUPTED, 0.0, None, terminated=False, reason=reason,
                           then_reset=False) if self._phase == _Phase.TRIAL else []
        self._phase, self._command = _Phase.PAUSED, (0.0, 0.0)
        return events

    def unpause(self, t: float) -> bool:
        """Go on after pause() (or after a reset that gave up) with the next trial.

        With a drive reset the robot first drives itself to a start. False when there was
        nothing to resume.
        """
        if self._phase not in (_Phase.PAUSED, _Phase.STOPPED):
            return False
        if self.reset is not None:
            self.reset.begin(t, Outcome.INTERRUPTED)
            self._phase = _Phase.RESETTING
        else:
            self._phase, self._ended_t = _Phase.WAITING, self._stamp_t(t)
        return True

    def clock_reset(self, t: float) -> list[Event]:
        """The clock went back to t (a restarted simulator, a bag played again).

        Times on the old clock mean nothing on the new one: the trial running is interrupted
        (a restarted simulator puts the robot at a new start, so no sample may span the
        jump), the newest observation is forgotten, and the restart delay counts from t, not
        from a trial end the new clock would take as long to reach as the old one ran.
        """
        events = self._end(t, Outcome.INTERRUPTED, 0.0, None, terminated=False,
                           reason='the clock went back') \
            if self._phase == _Phase.TRIAL else []
        self._obs = None
        if self._phase == _Phase.SEARCHING:
            self._phase = _Phase.WAITING
        if self._phase == _Phase.WAITING:
            self._ended_t = t
        return events

    def _search_command(self, t: float) -> tuple[float, float]:
        """Turn in place by one search step, then hold still for a control period to look."""
        c = self.config
        turn_s = c.search_step_deg / c.search_turn_rate_deg_s
        phase = (t - self._search_t) % (turn_s + c.control_period_s)
        return (0.0, math.radians(c.search_turn_rate_deg_s)) if phase < turn_s else (0.0, 0.0)

    def _fresh(self, clock: float) -> bool:
        """The newest observation arrived at most obs_timeout_s ago (and not in the future)."""
        if self._obs is None:
            return False
        age = clock - self._obs.arrived
        return 0.0 <= age <= self.config.obs_timeout_s

    def _stamp_t(self, t: float) -> float:
        """Time t on the observations' stamp clock: the newest observation's stamp, if any.

        The restart delay compares stamps with the end; a trial ended on a command tick (or a
        resume) has t on the receiver's clock, which a sender's stamps may lag by seconds.
        """
        return t if self._obs is None else self._obs.t

    def _stale_reason(self) -> str:
        return f'no observation for {self.config.obs_timeout_s} s'

    def _start(self, t: float, obs: np.ndarray) -> list[Event]:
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

    def _learn(self, t: float, next_obs: np.ndarray, reward: float, terminated: bool,
               truncated: bool) -> list[Event]:
        """The step that ended at next_obs: journaled and learned in a learning trial."""
        if self._state is None:
            return []
        if self._learning:
            # Checked before it is journaled: a sample the agent refuses never reaches the disk.
            self.agent.check_obs(self._state)
            self.agent.check_obs(next_obs)
            if not math.isfinite(reward):
                raise SampleError(f'reward must be finite, got {reward}')
            if self.checkpoint is not None:
                self.checkpoint.append_sample({
                    'trial': self.trial, 'obs': self._state.tolist(), 'action': self._action,
                    'reward': reward, 'next_obs': next_obs.tolist(), 'terminated': terminated,
                    'truncated': truncated})
            self.agent.observe(self._state, self._action, reward, next_obs, terminated,
                               truncated)
        return [Transition(t, self.trial, self._steps, self._learning,
                           (float(self._state[0]), float(self._state[1])), self._action,
                           float(reward), (float(next_obs[0]), float(next_obs[1])),
                           terminated, truncated)]

    def _end(self, t: float, outcome: Outcome, reward: float | None,
             next_obs: np.ndarray | None, terminated: bool, reason: str = '',
             then_reset: bool = True) -> list[Event]:
        """Close the trial: the last transition (if any) and the log; the robot stops.

        The policy update and the checkpoint wait for update(), so a caller can send the stop
        first: the update can take longer than a control period. With a drive reset, the
        reset begins (then_reset: not when the trial was paused).
        """
        events: list[Event] = []
        if reward is not None and next_obs is not None and outcome != Outcome.INTERRUPTED:
            self._steps += 1
            events += self._learn(t, next_obs, reward, terminated, not terminated)
            self._return += reward
        if self._learning:
            self._update_pending = bool(self._steps)
            self.learning_trials += 1
        elif self._evaluations_left:
            self._evaluations_left -= 1
        events.append(TrialEvent(self.trial, outcome, self._steps, self._return,
                                 self._learning, reason))
        self.log.append({'trial': self.trial, 'outcome': outcome.name.lower(),
                         'steps': self._steps, 'return': self._return,
                         'learning': self._learning, 'end_time_s': t})
        self._checkpoint_pending = True
        self._phase, self._command, self._ended_t = _Phase.WAITING, (0.0, 0.0), self._stamp_t(t)
        self._state = None
        if self.reset is not None and then_reset:
            self.reset.begin(t, outcome)
            self._phase = _Phase.RESETTING
        return events

    @property
    def update_due(self) -> bool:
        """update() has a policy update or a checkpoint to write (it may take seconds)."""
        return self._update_pending or self._checkpoint_pending

    def update(self) -> None:
        """Make the policy update of the trial that ended, and write the checkpoint."""
        if self._update_pending:
            self.agent.end_trial()
        if self._checkpoint_pending and self.checkpoint is not None:
            if self._update_pending:
                self.agent.save(self.checkpoint.agent_path)
            self.checkpoint.write_trials(self.log)
        self._update_pending = self._checkpoint_pending = False


def teach(agent: Agent, samples: list[dict[str, Any]], ended: set[int]) -> int:
    """Teach agent the samples of the trials that ended, trial by trial, as it first learned.

    The samples of a trial the log does not hold (the one running at a crash) are left for
    the replay that closes it. Returns the number of trials taught.
    """
    trials = 0
    current = None
    for s in samples:
        if s['trial'] not in ended:
            break
        if current is not None and s['trial'] != current:
            agent.end_trial()
            trials += 1
        current = s['trial']
        agent.observe(np.array(s['obs']), s['action'], s['reward'], np.array(s['next_obs']),
                      s['terminated'], s['truncated'])
    if current is not None:
        agent.end_trial()
        trials += 1
    return trials
