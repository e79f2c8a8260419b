"""Transitions (s, a, r, s') from a recorded run, for learning offline: bag_learn.

LSPI is off-policy: it can learn from transitions some other policy collected, so a bag of the
graph is training data. Two sources, the first that the bag holds:

- `dock/transition` (dock_interfaces/Transition), which learner_node publishes: every
  transition as the learner took it. The learning trials' ones are exactly the samples it
  journaled and learned from, so learning from them equals learning online.
- Otherwise (a bag of any other driver of the robot: teleoperation, another controller),
  the transitions are reconstructed from `dock/observation`, `cmd_vel` and `dock/trial`, by
  learner_node's rules (`TrialConfig`). Within a trial, a decision is an observation and the
  command that answered it, one every control period:
  * the first decision is the first moving command after the trial started, with the newest
    observation received before it;
  * each next decision is the observation received nearest one control period after the last
    one, unless the command changes within half a period of it: then the decision is the
    first changed command, with the newest observation received before that command (the
    command a decision sends follows the observation it answered, so a change pins the
    decision exactly; between changes the action is the one in force, whichever observation
    is taken). All times are the bag's receive times; the states are the observations'.
  * a decision whose observation does not see the square is no step (as in learner_node);
    the trial's end gives the last transition as learner_node's `_end` does: a trial that
    ended on an observation (docked, missed, seen outside the state space) ends in it; one
    that lost the square ends in its last state; a timed-out one is truncated at its last
    decision; an interrupted one keeps only its complete transitions.

Only learning trials are learned from. Trial events with an outcome this version does not know
are warned about and skipped.

bag_learn evaluates the learned policy in dock_sim's world, and reads bags with dock_sim.bags
(which also reads a bag whose recording was cut off); both are imported where they are used,
so importing this module needs no dock_sim, and the robot-side modules of dock_learning never
import it.
"""

from __future__ import annotations

import argparse
import bisect
import collections
import dataclasses
import math
import os
import sys
from typing import Iterable

import numpy as np

from dock_learning.agent import Agent
from dock_learning.algorithms import make_agent
from dock_learning.online import Outcome, TrialConfig
from dock_task.task import terminal_outcome

__all__ = ['BagContents', 'Transition', 'learn_from_bag', 'main', 'read_transitions',
           'transitions_from_records']

OBSERVATION, COMMAND, TRIAL, TRANSITION = ('/dock/observation', '/cmd_vel', '/dock/trial',
                                           '/dock/transition')
OUTCOMES = {int(o) for o in Outcome}
# How far apart the recorder may receive two messages the learner sent together.
_ORDER_SLACK_S = 0.05


class BagLearnError(ValueError):
    """A bag holds nothing to learn from; the message says what it holds."""


@dataclasses.dataclass(frozen=True)
class Transition:
    """One recorded decision and what followed it."""

    obs: np.ndarray
    action: int
    reward: float
    next_obs: np.ndarray
    terminated: bool
    truncated: bool


@dataclasses.dataclass
class BagContents:
    """What a bag gave: its learning transitions, where they came from, and its trials."""

    transitions: list[Transition]
    source: str
    """'dock/transition' or 'reconstruction' (from observations and commands)."""
    outcomes: dict[str, collections.Counter]
    """'learning' and 'evaluation' -> Counter of how their trials ended (outcome names)."""
    warnings: list[str]

    def describe(self) -> str:
        """One line: trials per kind and outcome, transitions and their source."""
        parts = []
        for kind in ('learning', 'evaluation'):
            counts = self.outcomes.get(kind, collections.Counter())
            per = ', '.join(f'{n} {name}' for name, n in sorted(counts.items()))
            parts.append(f'{sum(counts.values())} {kind}' + (f' ({per})' if per else ''))
        source = 'from dock/transition' if self.source == 'dock/transition' else \
            'reconstructed from dock/observation and cmd_vel'
        return (f'{" and ".join(parts)} trials; {len(self.transitions)} transitions of the '
                f'learning trials, {source}')


def _seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _end_event(outcome: int, warnings: list[str], trial: int) -> Outcome | None:
    if outcome not in OUTCOMES:
        warning = (f'trial {trial}: unknown outcome {outcome} (known: {sorted(OUTCOMES)}): '
                   'event skipped')
        if warning not in warnings:  # the trial counts and the rebuild both meet it
            warnings.append(warning)
        return None
    return Outcome(outcome)


def read_transitions(path: str | os.PathLike, config: TrialConfig | None = None) -> BagContents:
    """Every learning transition of a bag: from dock/transition if it has them, else rebuilt."""
    # dock_sim reads bags (a cut one too); an offline tool, so it is imported only here.
    from dock_sim.bags import open_bag, typestore
    store = typestore()
    bag = open_bag(path, store)
    warnings = [f'{path}: {bag.damage}'] if bag.damage else []
    wanted = [t for t in (OBSERVATION, COMMAND, TRIAL, TRANSITION) if t in bag.topics]
    if not wanted:
        raise BagLearnError(f'{path} has none of the topics {TRIAL}, {TRANSITION}, '
                            f'{OBSERVATION}, {COMMAND}; it has {sorted(bag.topics)}')
    observations, commands, events, recorded = [], [], [], []
    for m in bag.messages(wanted):
        msg = store.deserialize_cdr(m.data, m.msgtype)
        t = m.time_ns * 1e-9
        if m.topic == OBSERVATION:
            observations.append((t, msg.visible, msg.alpha, msg.distance))
        elif m.topic == COMMAND:
            twist = msg.twist if hasattr(msg, 'twist') else msg
            commands.append((t, twist.linear.x, twist.angular.z))
        elif m.topic == TRIAL:
            events.append((t, msg.trial, msg.outcome, msg.learning))
        else:
            recorded.append(msg)
    outcomes = _outcomes(events, recorded, warnings)
    if recorded:
        transitions = [Transition(np.array([r.alpha, r.distance]), int(r.action), r.reward,
                                  np.array([r.next_alpha, r.next_distance]), r.terminated,
                                  r.truncated) for r in recorded if r.learning]
        return BagContents(transitions, 'dock/transition', outcomes, warnings)
    transitions = transitions_from_records(observations, commands, events, config, warnings)
    return BagContents(transitions, 'reconstruction', outcomes, warnings)


def _outcomes(events: list, recorded: list, warnings: list[str]) -> dict:
    """How the bag's trials ended, per kind; from the transitions' trials if no events."""
    outcomes: dict[str, collections.Counter] = {'learning': collections.Counter(),
                                                'evaluation': collections.Counter()}
    seen = set()
    for _, trial, outcome, learning in sorted(events):
        if outcome == Outcome.STARTED or (trial, outcome) in seen:
            continue
        end = _end_event(outcome, warnings, trial)
        if end is not None:
            seen.add((trial, outcome))
            outcomes['learning' if learning else 'evaluation'][end.name.lower()] += 1
    if not events and recorded:
        trials = {(r.trial, r.learning) for r in recorded}
        for _, learning in trials:
            outcomes['learning' if learning else 'evaluation']['not recorded'] += 1
    return outcomes


def transitions_from_records(observations: Iterable[tuple[float, bool, float, float]],
                             commands: Iterable[tuple[float, float, float]],
                             events: Iterable[tuple[float, int, int, bool]],
                             config: TrialConfig | None = None,
                             warnings: list[str] | None = None) -> list[Transition]:
    """Learning transitions rebuilt from observations, commands and trial events.

    Each record starts with its receive time (seconds); observations are (t, visible, alpha,
    distance), commands (t, speed, turn rate), events (t, trial, outcome, learning).
    """
    c = config or TrialConfig()
    warnings = [] if warnings is None else warnings
    obs = sorted(observations)
    obs_times = [o[0] for o in obs]
    cmds = sorted(commands)
    cmd_times = [m[0] for m in cmds]
    starts: dict[int, tuple[float, bool]] = {}
    ticks = _Ticks(c.control_period_s)
    out: list[Transition] = []
    for t, trial, outcome, learning in sorted(events):
        if outcome == Outcome.STARTED:
            starts[trial] = (t, learning)
            continue
        end = _end_event(outcome, warnings, trial)
        if end is None or trial not in starts:
            continue
        start, started_learning = starts.pop(trial)
        if learning and started_learning:
            out += _trial(start, t, end, obs, obs_times, cmds, cmd_times, c, ticks)
    return out


def _action(turn: float) -> int:
    return 0 if turn > 0 else 1


class _Ticks:
    """Where the decision timer ticks: somewhere in (lo, hi] + k periods, for any k.

    learner_node decides on the first observation after each tick of its timer. A decision
    pinned down by its command (a trial's first, or a changed action) says a tick came
    between that observation and the one before it; the intervals of such decisions, shifted
    by whole periods, narrow the timer's phase down to less than one camera frame.
    """

    def __init__(self, period: float) -> None:
        self.period = period
        self.lo = self.hi = None

    def learn(self, before: float, at: float) -> None:
        """A tick came in (before, at]; if that disagrees with what was known, start again."""
        if self.lo is not None:
            shift = round((at - self.hi) / self.period) * self.period
            lo, hi = max(self.lo + shift, before), min(self.hi + shift, at)
            if lo < hi:
                self.lo, self.hi = lo, hi
                return
        self.lo, self.hi = before, at

    def after(self, t: float) -> tuple[float, float]:
        """The interval of the first tick after the one a decision at t followed."""
        # decisions come after their tick's interval's middle (pinned ones after its end)
        shift = math.floor((t - (self.lo + self.hi) / 2) / self.period) * self.period
        return self.lo + shift + self.period, self.hi + shift + self.period


def _decisions(start: float, end: float, stop: int, obs: list, obs_times: list, cmds: list,
               cmd_times: list, ticks: _Ticks) -> list[tuple[int, int]]:
    """(observation index, action) of each decision of a trial, in order (module docstring).

    Decisions are observations before index stop received before the trial's end at `end`.
    """
    period = ticks.period
    # The STARTED event and the first command leave the learner together; the recorder may
    # receive them in either order.
    first = bisect.bisect_left(cmd_times, start - _ORDER_SLACK_S)
    moving = next((j for j in range(first, bisect.bisect_left(cmd_times, end))
                   if cmds[j][1] > 0), None)
    if moving is None:
        return []
    decisions: list[tuple[int, int]] = []

    def pinned(j: int) -> int:
        """The decision a command answered: the newest observation received before it."""
        i = bisect.bisect_left(obs_times, cmds[j][0]) - 1
        if i >= 0:
            # some tick lies in any period: (at - period, at] holds one even with no earlier
            # observation (the bag's first, or after a gap)
            before = obs_times[i - 1] if i else -math.inf
            ticks.learn(max(before, obs_times[i] - period), obs_times[i])
        return i

    i, action = pinned(moving), _action(cmds[moving][2])
    while 0 <= i < stop and obs_times[i] < end and (not decisions or i > decisions[-1][0]):
        decisions.append((i, action))
        last_t = obs_times[i]
        lo, hi = ticks.after(last_t)
        if lo >= end:
            break
        # a changed command within half a period of the next tick pins the next decision
        first = bisect.bisect_right(cmd_times, max(last_t, lo - period / 2))
        last = bisect.bisect_left(cmd_times, min(hi + period / 2, end))
        changed = next((j for j in range(first, last)
                        if cmds[j][1] > 0 and _action(cmds[j][2]) != action), None)
        if changed is not None:
            i, action = pinned(changed), _action(cmds[changed][2])
        else:  # the first observation after the tick (its likelier place, if unsure)
            i = bisect.bisect_right(obs_times, (lo + hi) / 2)
    return decisions


def _trial(start: float, end: float, outcome: Outcome, obs: list, obs_times: list,
           cmds: list, cmd_times: list, c: TrialConfig, ticks: _Ticks) -> list[Transition]:
    # A trial that ended on an observation (docked, missed, or seen outside the state space)
    # ended on the newest one before its end event, before any decision could use it.
    final = bisect.bisect_left(obs_times, end) - 1
    seen_end = final >= 0 and obs[final][1] and terminal_outcome(
        obs[final][2], obs[final][3], c) == outcome
    stop = final if seen_end else len(obs)
    decisions = _decisions(start, end, stop, obs, obs_times, cmds, cmd_times, ticks)
    states = [(np.array(obs[i][2:], dtype=float), a) for i, a in decisions if obs[i][1]]
    transitions = [Transition(s, a, c.step_reward, s2, False, False)
                   for (s, a), (s2, _) in zip(states, states[1:])]
    if not states:
        return []
    last_state, last_action = states[-1]
    if seen_end:
        reward = c.goal_reward if outcome == Outcome.DOCKED else c.fail_reward
        transitions.append(Transition(last_state, last_action, reward,
                                      np.array(obs[final][2:], dtype=float), True, False))
    elif outcome == Outcome.LEFT_STATE_SPACE:  # the square lost for lost_limit decisions
        transitions.append(Transition(last_state, last_action, c.fail_reward, last_state,
                                      True, False))
    elif outcome == Outcome.TIMED_OUT and transitions:
        # learner_node's last decision is one more step, cut off: the last one found
        transitions[-1] = dataclasses.replace(transitions[-1], truncated=True)
    return [t for t in transitions if np.isfinite(t.obs).all()
            and np.isfinite(t.next_obs).all() and not math.isnan(t.reward)]


def learn_from_bag(path: str | os.PathLike, algorithm: str = 'lspi', seed: int = 0,
                   config: TrialConfig | None = None) -> tuple[Agent, BagContents]:
    """A learner taught every learning transition of a bag, with one policy update."""
    c = config or TrialConfig()
    contents = read_transitions(path, c)
    if not contents.transitions:
        learning = sum(contents.outcomes['learning'].values())
        evaluation = sum(contents.outcomes['evaluation'].values())
        if not learning and evaluation:
            why = (f'it holds only evaluation trials ({evaluation}, learning=false): there is '
                   'nothing to learn from')
        elif not learning:
            why = f'it holds no trial (no trial ends on {TRIAL} or {TRANSITION})'
        else:
            why = (f'its {learning} learning trials gave no transition (are '
                   f'{OBSERVATION} and {COMMAND} recorded?)')
        raise BagLearnError(f'{path} holds no learning transition: {why}')
    low = np.array([-math.radians(c.alpha_limit_deg), 0.0])
    high = np.array([math.radians(c.alpha_limit_deg), c.distance_limit_m])
    agent = make_agent(algorithm, low, high, 2, np.random.default_rng(seed), c.reward_model)
    for t in contents.transitions:
        agent.observe(t.obs, t.action, t.reward, t.next_obs, t.terminated, t.truncated)
    agent.end_trial()
    return agent, contents


def main(argv: list[str] | None = None) -> int:
    """bag_learn: learn offline from a bag, evaluate the greedy policy in dock_sim."""
    # The bag reader and the evaluation world are dock_sim's: this offline tool needs it.
    from dock_sim import make_env
    from dock_sim.bags import BagError
    from dock_learning.algorithms import ALGORITHMS
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument('--bag', required=True, help='bag folder (or .mcap file) with '
                        'dock/transition, or dock/observation, cmd_vel and dock/trial')
    parser.add_argument('--algorithm', default='lspi', choices=sorted(ALGORITHMS),
                        help='an off-policy learner (default: lspi)')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--eval-trials', type=int, default=1000)
    parser.add_argument('--out', help='write the agent here (.npz)')
    args = parser.parse_args(argv)
    if args.eval_trials < 1:
        parser.error(f'--eval-trials must be at least 1, got {args.eval_trials}')
    try:
        agent, contents = learn_from_bag(args.bag, args.algorithm, args.seed)
    except (BagError, BagLearnError) as error:
        parser.exit(2, f'bag_learn: error: {error}\n')
    for warning in contents.warnings:
        print(f'warning: {warning}', file=sys.stderr)
    print(f'{args.bag}: {contents.describe()}')
    env = make_env(seed=args.seed).batch(args.eval_trials, seed=args.seed + 1)
    obs, _ = env.reset()
    while not env.done.all():
        obs, *_ = env.step(agent.greedy_batch(obs))
    success = float(np.mean(env.outcome == int(Outcome.DOCKED)))
    print(f'{args.algorithm} learned from {len(contents.transitions)} transitions: greedy '
          f'success {success:.3f} over {args.eval_trials} dock_sim trials')
    if args.out:
        agent.save(args.out)
    return 0
