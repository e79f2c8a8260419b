"""Transitions (s, a, r, s') recovered from a recorded run, for learning offline.

LSPI is off-policy: it can learn from transitions some other policy collected, so a bag of the
graph (`dock/observation`, `cmd_vel`, `dock/trial`) is training data. Within each trial, one
decision every control period from its first command: the state is the newest observation at
that time, the action the sign of the turn commanded just after it, the reward and the end as
learner_node's own rules give them (`TrialConfig`), and the last transition ends as the trial
did (docked and failed trials terminate; timed-out ones are truncated; interrupted ones keep
only their complete transitions).
"""

from __future__ import annotations

import argparse
import bisect
import dataclasses
import math
import os
from typing import Iterable

import numpy as np

from dock_learning.agent import Agent
from dock_learning.algorithms import make_agent
from dock_learning.online import Outcome, TrialConfig
from dock_sim import make_env
from dock_sim.bags import read_bag, typestore

__all__ = ['Transition', 'learn_from_bag', 'main', 'transitions_from_bag',
           'transitions_from_records']

OBSERVATION, COMMAND, TRIAL = '/dock/observation', '/cmd_vel', '/dock/trial'


@dataclasses.dataclass(frozen=True)
class Transition:
    """One recorded decision and what followed it."""

    obs: np.ndarray
    action: int
    reward: float
    next_obs: np.ndarray
    terminated: bool
    truncated: bool


def transitions_from_bag(path: str | os.PathLike,
                         config: TrialConfig | None = None) -> list[Transition]:
    """Every learning transition of the trials recorded in a bag."""
    store = typestore()
    observations, commands, events = [], [], []
    for m in read_bag(path, [OBSERVATION, COMMAND, TRIAL], store=store):
        msg = store.deserialize_cdr(m.data, m.msgtype)
        if m.topic == OBSERVATION:
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            observations.append((stamp, msg.visible, msg.alpha, msg.distance))
        elif m.topic == COMMAND:
            twist = msg.twist if hasattr(msg, 'twist') else msg
            commands.append((m.time_ns * 1e-9, twist.linear.x, twist.angular.z))
        else:
            events.append((m.time_ns * 1e-9, msg.trial, msg.outcome, msg.learning))
    return transitions_from_records(observations, commands, events, config)


def transitions_from_records(observations: Iterable[tuple[float, bool, float, float]],
                             commands: Iterable[tuple[float, float, float]],
                             events: Iterable[tuple[float, int, int, bool]],
                             config: TrialConfig | None = None) -> list[Transition]:
    """Transitions from time-sorted observations, commands and trial events."""
    c = config or TrialConfig()
    obs = sorted(o for o in observations if o[1])
    obs_times = [o[0] for o in obs]
    cmds = sorted(commands)
    starts: dict[int, float] = {}
    out: list[Transition] = []
    for t, trial, outcome, learning in sorted(events):
        if outcome == Outcome.STARTED:
            starts[trial] = t
            continue
        if trial not in starts or not learning:
            continue
        out += _trial(starts.pop(trial), t, Outcome(outcome), obs, obs_times, cmds, c)
    return out


def _trial(start: float, end: float, outcome: Outcome, obs: list, obs_times: list,
           cmds: list, c: TrialConfig) -> list[Transition]:
    moving = [(t, turn) for t, speed, turn in cmds if start <= t <= end and speed > 0]
    if not moving:
        return []
    move_times = [m[0] for m in moving]
    decisions = np.arange(move_times[0], end, c.control_period_s)
    states, actions = [], []
    for t in decisions:
        i = bisect.bisect_right(obs_times, t) - 1
        j = bisect.bisect_left(move_times, t)
        if i < 0 or j >= len(moving) or obs_times[i] < start:
            continue
        states.append(np.array(obs[i][2:], dtype=float))
        actions.append(0 if moving[j][1] > 0 else 1)
    final = bisect.bisect_right(obs_times, end) - 1
    transitions = []
    for k in range(len(states) - 1):
        transitions.append(Transition(states[k], actions[k], c.step_reward, states[k + 1],
                                      False, False))
    if not states or outcome == Outcome.INTERRUPTED:
        return transitions
    last_obs = np.array(obs[final][2:], dtype=float) if final >= 0 else states[-1]
    if outcome == Outcome.DOCKED:
        transitions.append(Transition(states[-1], actions[-1], c.goal_reward, last_obs, True,
                                      False))
    elif outcome in (Outcome.MISSED, Outcome.LEFT_STATE_SPACE):
        transitions.append(Transition(states[-1], actions[-1], c.fail_reward, last_obs, True,
                                      False))
    elif transitions:
        last = transitions[-1]
        transitions[-1] = dataclasses.replace(last, truncated=True)
    return [t for t in transitions if np.isfinite(t.obs).all()
            and np.isfinite(t.next_obs).all() and not math.isnan(t.reward)]


def learn_from_bag(path: str | os.PathLike, algorithm: str = 'lspi', seed: int = 0,
                   config: TrialConfig | None = None) -> tuple[Agent, int]:
    """A learner taught every transition of a bag, with one policy update; (agent, count)."""
    c = config or TrialConfig()
    transitions = transitions_from_bag(path, c)
    if not transitions:
        raise ValueError(f'{path} holds no learning trial with transitions (it needs '
                         f'{OBSERVATION}, {COMMAND} and {TRIAL})')
    low = np.array([-math.radians(c.alpha_limit_deg), 0.0])
    high = np.array([math.radians(c.alpha_limit_deg), c.distance_limit_m])
    agent = make_agent(algorithm, low, high, 2, np.random.default_rng(seed), c.reward_model)
    for t in transitions:
        agent.observe(t.obs, t.action, t.reward, t.next_obs, t.terminated, t.truncated)
    agent.end_trial()
    return agent, len(transitions)


def main(argv: list[str] | None = None) -> int:
    """bag_learn: learn offline from a bag, evaluate the greedy policy in dock_sim."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument('--bag', required=True, help='bag folder with dock/observation, '
                        'cmd_vel and dock/trial')
    parser.add_argument('--algorithm', default='lspi', help='an off-policy learner: lspi, '
                        'lspi_plus, ...')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--eval-trials', type=int, default=1000)
    parser.add_argument('--out', help='write the agent here (.npz)')
    args = parser.parse_args(argv)
    agent, count = learn_from_bag(args.bag, args.algorithm, args.seed)
    env = make_env(seed=args.seed).batch(args.eval_trials, seed=args.seed + 1)
    obs, _ = env.reset()
    while not env.done.all():
        obs, *_ = env.step(agent.greedy_batch(obs))
    success = float(np.mean(env.outcome == int(Outcome.DOCKED)))
    print(f'{args.algorithm} learned from {count} transitions of {args.bag}: greedy success '
          f'{success:.3f} over {args.eval_trials} dock_sim trials')
    if args.out:
        agent.save(args.out)
    return 0
