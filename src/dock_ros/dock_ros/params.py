"""Parameters declared with one typing policy, their limits in the descriptor, clear refusals.

Every node declares its parameters from a table of `Param`s and reads them once:

    values = declare_params(node, {
        'control_period_s': Param(1.0, 'time between decisions', low=0.0, low_open=True),
        'algorithm': Param('lspi_plus', 'the learner', choices=('lspi_plus', 'lspi')),
    })

The policy, the same in every node: a parameter's type is its default's; an integer given for
a float parameter is taken as that float (`real_time_factor:=3`); floats must be finite; ranges
and allowed values appear in the descriptor (so `ros2 param describe` shows them) and are
checked; parameters are read-only unless said otherwise, since a node reads them once. A value
that breaks a rule raises ParamError, whose message names the parameter, the value given and
what is allowed; `dock_ros.run.run_node` turns it into one FATAL line and exit code 2.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

__all__ = ['Param', 'ParamError', 'check_value', 'declare_params']


class ParamError(ValueError):
    """A parameter's value breaks its rule; the message says which, and what is allowed."""


@dataclasses.dataclass(frozen=True)
class Param:
    """One parameter: its default (which sets its type), description and limits."""

    default: Any
    """The value when none is given; its type is the parameter's type."""
    description: str
    """One line for `ros2 param describe`; put the unit in the parameter's name."""
    low: float | None = None
    """Smallest allowed value (numbers)."""
    high: float | None = None
    """Largest allowed value (numbers)."""
    low_open: bool = False
    """True: the value must be greater than `low`, not equal to it."""
    choices: tuple[Any, ...] | None = None
    """The allowed values, when they are a list."""
    read_only: bool = True
    """Read once at start: `ros2 param set` is refused rather than silently ignored."""

    def allowed(self) -> str:
        """What values are allowed, in words."""
        kind = _kind(self.default)
        if self.choices is not None:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        parts = []
        if self.low is not None:
            parts.append(f'{">" if self.low_open else ">="} {self.low:g}')
        if self.high is not None:
            parts.append(f'<= {self.high:g}')
        if kind == 'a float':
            parts.insert(0, 'a finite number')
        else:
            parts.insert(0, kind)
        return ' '.join(parts)


def _kind(default: Any) -> str:
    if isinstance(default, bool):
        return 'true or false'
    if isinstance(default, int):
        return 'an integer'
    if isinstance(default, float):
        return 'a float'
    if isinstance(default, str):
        return 'a string'
    if isinstance(default, (list, tuple)):
        return 'a list of strings'
    raise TypeError(f'unsupported parameter type {type(default).__name__}')


def check_value(name: str, spec: Param, value: Any) -> Any:
    """Return value converted to the parameter's type, or raise ParamError naming it."""
    default = spec.default

    def refuse(why: str = '') -> ParamError:
        return ParamError(f'parameter {name}: got {value!r}{why}; allowed: {spec.allowed()}')

    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise refuse()
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise refuse()
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise refuse()
        value = float(value)
        if not math.isfinite(value):
            raise refuse()
    elif isinstance(default, str):
        if not isinstance(value, str):
            raise refuse()
    else:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise refuse()
        value = list(value)
    if spec.choices is not None and value not in spec.choices:
        raise refuse()
    if spec.low is not None and (value < spec.low or (spec.low_open and value == spec.low)):
        raise refuse()
    if spec.high is not None and value > spec.high:
        raise refuse()
    return value


def _descriptor(spec: Param) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(description=spec.description, read_only=spec.read_only,
                                     dynamic_typing=True)
    constraints = [] if spec.choices is None and spec.low is None and spec.high is None \
        else [f'allowed: {spec.allowed()}']
    descriptor.additional_constraints = '; '.join(constraints)
    default = spec.default
    if spec.low is not None and spec.high is not None and not isinstance(default, bool):
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(
                from_value=int(spec.low), to_value=int(spec.high), step=0)]
        elif isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    return descriptor


def declare_params(node: Any, specs: Mapping[str, Param]) -> dict[str, Any]:
    """Declare every parameter on node, read it once, check it; return name -> value.

    Raises ParamError for the first value that breaks its rule.
    """
    values = {}
    for name, spec in specs.items():
        default = spec.default
        if isinstance(default, (list, tuple)):
            # An empty list cannot tell rclpy its element type: say it is a string array.
            default = Parameter(name, Parameter.Type.STRING_ARRAY, list(default)).value
        try:
            value = node.declare_parameter(name, default, _descriptor(spec)).value
        except InvalidParameterValueException as exc:
            raise ParamError(f'parameter {name}: {exc}; allowed: {spec.allowed()}') from None
        values[name] = check_value(name, spec, value)
    return values
