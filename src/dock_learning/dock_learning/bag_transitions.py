"""Transitions (s, a, r, s') from a recorded run, for learning offline: bag_learn.

LSPI is off-policy: it can learn from transitions some other policy collected, so a bag of the
graph is training data. Two sources, the first that the bag holds:

- `dock/transition` (dock_interfaces/Transition), which learner_node publishes: every
  transition as the learner took it. The learning trials' ones are exactly the samples it
  journaled and learned from, so learning from them equals learning online.
- Otherwise (a bag of any other driver of the robot: teleoperation, another controller),
  the transitions are reconstructed from `dock/observation`, `cmd_vel` and `dock/trial`, by
  learner_node's rules (`TrialConfig`). Messages are taken in the order the recorder received
  them (receive times on a simulated clock come in its ticks, and a busy perception delivers
  observations in bursts, so times alone do not order them). Within a trial, a decision is an
  observation and the command that answered it, one every control period:
  * a command that changes the action pins its decision exactly: the decision is the newest
    observation received before it (learner_node sends a decision's command right after the
    observation it answered); so is the trial's first moving command;
  * a decision that kept the action sends nothing new, so it is placed by time: the
    observation whose stamp is nearest a whole number of control periods after the last
    pinned decision's. Its action is the one in force, so only its state can be off, by
    about a camera frame.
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
# An unpinned decision is an observation within this many periods of where one is due. In a
# demo bag (10 learning trials) the learner's decision stamps were mostly 0.8-1.2 s apart
# (control period 1 s); wider windows take an observation just before a trial's end for a
# decision, narrower ones miss decisions.
_PLACE_WINDOW = 0.35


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
    # t: the message's place in the bag (its arrival order; ties in time kept in file order)
    for t, m in enumerate(bag.messages(wanted)):
        msg = store.deserialize_cdr(m.data, m.msgtype)
        if m.topic == OBSERVATION:
            observations.append((t, _seconds(msg.header.stamp), msg.visible, msg.alpha,
                                 msg.distance))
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


def transitions_from_records(observations: Iterable[tuple[float, float, bool, float, float]],
                             commands: Iterable[tuple[float, float, float]],
                             events: Iterable[tuple[float, int, int, bool]],
                             config: TrialConfig | None = None,
                             warnings: list[str] | None = None) -> list[Transition]:
    """Learning transitions rebuilt from observations, commands and trial events.

    Each record starts with when it was received (any increasing measure: a time, or its
    place in the bag); observations are (received, stamp in seconds, visible, alpha,
    distance), commands (received, speed, turn rate), events (received, trial, outcome,
    learning).
    """
    c = config or TrialConfig()
    warnings = [] if warnings is None else warnings
    obs = sorted(observations, key=lambda o: o[0])
    cmds = sorted(commands, key=lambda m: m[0])
    stream = _Stream(obs, cmds, c.control_period_s)
    starts: dict[int, tuple[float, bool]] = {}
    out: list[Transition] = []
    for t, trial, outcome, learning in sorted(events, key=lambda e: e[0]):
        if outcome == Outcome.STARTED:
            starts[trial] = (t, learning)
            continue
        end = _end_event(outcome, warnings, trial)
        if end is None or trial not in starts:
            continue
        start, started_learning = starts.pop(trial)
        if learning and started_learning:
            out += stream.trial(start, t, end, c)
    return out


def _action(turn: float) -> int:
    return 0 if turn > 0 else 1


class _Stream:
    """Observations and commands in arrival order, and the decisions of a trial among them."""

    def __init__(self, obs: list, cmds: list, period: float) -> None:
        self.obs, self.cmds, self.period = obs, cmds, period
        self.obs_at = [o[0] for o in obs]
        self.cmd_at = [m[0] for m in cmds]

    def answered(self, j: int) -> int:
        """The observation command j answered: the newest received before it (-1: none)."""
        return bisect.bisect_left(self.obs_at, self.cmd_at[j]) - 1

    def decisions(self, start: float, end: float, stop: int) -> list[tuple[int, int]]:
        """(observation index, action) of each decision between start and end, before stop."""
        lo = bisect.bisect_left(self.cmd_at, start)
        # The STARTED event and the trial's first command leave the learner together; the
        # recorder may receive the command first (then no observation came between them).
        before = bisect.bisect_left(self.obs_at, start)
        if lo and (not before or self.cmd_at[lo - 1] > self.obs_at[before - 1]):
            lo -= 1
        hi = bisect.bisect_left(self.cmd_at, end)
        moving = [j for j in range(lo, hi) if self.cmds[j][1] > 0]
        if not moving:
            return []
        action = _action(self.cmds[moving[0]][2])
        decisions = [(self.answered(moving[0]), action)]
        changes = [j for j in moving[1:] if _action(self.cmds[j][2]) != _action(
            self.cmds[j - 1][2]) or self.cmds[j - 1][1] <= 0]
        # Unpinned decisions are counted in whole periods from the last pinned one, so an
        # observation taken a frame early or late does not shift the ones after it.
        anchor, since = decisions[0][0], 0
        k = 0
        while decisions[-1][0] >= 0:
            last = decisions[-1][0]
            target = self.obs[anchor][1] + (since + 1) * self.period
            while k < len(changes) and self.answered(changes[k]) <= last:
                k += 1
            pinned = self.answered(changes[k]) if k < len(changes) else None
            if pinned is not None and self.obs[pinned][1] < target + self.period / 2:
                action = _action(self.cmds[changes[k]][2])
                decisions.append((pinned, action))
                anchor, since = pinned, 0
                continue
            limit = min(stop, pinned if pinned is not None else stop,
                        bisect.bisect_left(self.obs_at, end))
            later = [i for i in range(last + 1, limit)
                     if abs(self.obs[i][1] - target) < _PLACE_WINDOW * self.period]
            if not later:
                break
            decisions.append((min(later, key=lambda i: abs(self.obs[i][1] - target)), action))
            since += 1
        return [(i, a) for i, a in decisions if 0 <= i < stop]

    def trial(self, start: float, end: float, outcome: Outcome,
              c: TrialConfig) -> list[Transition]:
        """The transitions of one trial, ended at `end` with outcome."""
        obs = self.obs
        # A trial that ended on an observation (docked, missed, or seen outside the state
        # space) ended on the newest one before its end event, before any decision used it.
        final = bisect.bisect_left(self.obs_at, end) - 1
        seen_end = final >= 0 and obs[final][2] and terminal_outcome(
            obs[final][3], obs[final][4], c) == outcome
        decisions = self.decisions(start, end, final if seen_end else final + 1)
        states = [(np.array(obs[i][3:], dtype=float), a) for i, a in decisions if obs[i][2]]
        transitions = [Transition(s, a, c.step_reward, s2, False, False)
                       for (s, a), (s2, _) in zip(states, states[1:])]
        if not states:
            return []
        last_state, last_action = states[-1]
        if seen_end:
            reward = c.goal_reward if outcome == Outcome.DOCKED else c.fail_reward
            transitions.append(Transition(last_state, last_action, reward,
                                          np.array(obs[final][3:], dtype=float), True, False))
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
