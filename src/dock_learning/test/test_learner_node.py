"""learner_node in-process: every parameter declared with its limits, every bad value refused."""

from __future__ import annotations

import dataclasses
from typing import Any, Iterator

import pytest
import rclpy
from dock_ros.params import ParamError
from rclpy.context import Context
from rclpy.parameter import Parameter

from dock_learning.learner_node import LearnerNode, NODE_PARAMS, TRIAL_PARAMS
from dock_learning.online import TrialConfig


@pytest.fixture
def context() -> Iterator[Context]:
    """A context of the test's own."""
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


def learner(context: Context, **params: Any) -> LearnerNode:
    """A LearnerNode with parameter overrides."""
    overrides = [Parameter(name, value=value) for name, value in params.items()]
    return LearnerNode(context=context, parameter_overrides=overrides)


def test_every_trial_setting_is_a_described_parameter_with_limits(context: Context) -> None:
    """Each TrialConfig field (Table IV's included) is a read-only parameter with a range."""
    assert set(TRIAL_PARAMS) == {f.name for f in dataclasses.fields(TrialConfig)}
    node = learner(context)
    try:
        for field in dataclasses.fields(TrialConfig):
            descriptor = node.describe_parameter(field.name)
            assert descriptor.description and descriptor.read_only, field.name
            assert 'allowed:' in descriptor.additional_constraints, field.name
            assert node.get_parameter(field.name).value == field.default
        assert node.describe_parameter('algorithm').additional_constraints.startswith(
            "allowed: one of 'lspi_plus'")
        assert set(NODE_PARAMS) <= {name for name in node._parameters}
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, value, says', [
    ('cmd_rate_hz', 0.0, 'allowed: a finite number >= 1 <= 100'),
    ('control_period_s', 0.0, 'allowed: a finite number >= 0.01 <= 10'),
    ('control_period_s', -1.0, 'value: -1.0'),
    ('restart_delay_s', -0.5, 'allowed: a finite number >= 0 <= 600'),
    ('seed', -1, 'allowed: an integer >= 0'),
    ('seed', 1.5, 'got 1.5; allowed: an integer'),
    ('algorithm', 'bogus', "got 'bogus'; allowed: one of 'lspi_plus', 'lspi', 'q_learning'"),
    ('algorithm', '', "got ''; allowed: one of 'lspi_plus'"),
    ('obs_timeout_s', 1e9, 'allowed: a finite number > 0 <= 2'),
    ('obs_timeout_s', float('nan'), 'value: nan'),
    ('forward_speed_m_s', 5.0, 'allowed: a finite number > 0 <= 0.5'),
    ('forward_speed_m_s', 5, 'got 5.0; allowed: a finite number > 0 <= 0.5'),
    ('max_steps', 0, 'allowed: an integer >= 1'),
    ('stamped', 1, 'got 1; allowed: true or false'),
    ('reset', 'teleport', "got 'teleport'; allowed: one of 'wait', 'drive'"),
    ('goal_distance_m', 3.5, 'goal_distance_m 3.5 must be below distance_limit_m 3.0')])
def test_a_bad_value_is_refused_naming_parameter_value_and_range(context: Context, name: str,
                                                                 value: Any, says: str) -> None:
    """Each bad value raises ParamError with the parameter's name and what is allowed."""
    with pytest.raises(ParamError, match=name) as refused:
        learner(context, **{name: value})
    assert says in str(refused.value)


def test_an_integer_is_accepted_for_a_float_parameter(context: Context) -> None:
    """control_period_s:=1 (an integer) is taken as 1.0, the one typing policy."""
    node = learner(context, control_period_s=1, obs_timeout_s=1)
    try:
        assert node.config.control_period_s == 1.0 and node.config.obs_timeout_s == 1.0
        assert isinstance(node.config.control_period_s, float)
    finally:
        node.destroy_node()
