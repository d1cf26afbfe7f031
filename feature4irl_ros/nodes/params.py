"""Typed ``declare_parameter`` with descriptors, validated at start-up and on every set.

A :class:`ParamSpec`'s default gives the parameter's type; a string array has no default value to
infer it from (``[]`` would read as a byte array), so it is declared by type,
``Parameter.Type.STRING_ARRAY``, and reads as ``[]`` until it is set.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from feature4irl_ros.errors import InputError


class ParameterError(InputError):
    """An invalid parameter value at start-up; the message names the parameter and the valid values."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, typed default (its type is the parameter's type), help text, constraints."""

    name: str
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: Sequence[str] | None = None
    # Extra rule: returns the reason a value is invalid (naming the fix), or None.
    validator: Callable[[Any], str | None] | None = None
    # Declared by type, so a value given at start-up (even one equal to the default) can be told from
    # none given: the node then takes another source (the task table) for the unset ones.
    track_given: bool = False

    @property
    def kind(self) -> str:
        """The type as a user passes it: str, int, float, bool or 'list of str'."""
        return "list of str" if self.default is Parameter.Type.STRING_ARRAY else type(self.default).__name__

    def check(self, value: Any) -> str | None:
        """Reason the value is invalid, or None."""
        if self.validator is not None:
            problem = self.validator(value)
            if problem:
                return f"'{self.name}' {problem}"
        if self.choices is not None and value not in self.choices:
            listed = ", ".join(choice or "''" for choice in self.choices)
            return f"'{self.name}' must be one of {listed}, got '{value}'"
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if self.minimum is not None and value < self.minimum:
                return f"'{self.name}' must be >= {self.minimum}, got {value}"
            if self.maximum is not None and value > self.maximum:
                return f"'{self.name}' must be <= {self.maximum}, got {value}"
            if value != value:  # NaN
                return f"'{self.name}' must be a number, got NaN"
        return None

    @property
    def example(self) -> str:
        if self.default is Parameter.Type.STRING_ARRAY:
            return "\"['a', 'b']\""
        return self.default if isinstance(self.default, str) else repr(self.default)

    def descriptor(self, read_only: bool) -> ParameterDescriptor:
        descriptor = ParameterDescriptor(description=self.description, read_only=read_only)
        if isinstance(self.default, bool):
            return descriptor
        if isinstance(self.default, int) and (self.minimum is not None or self.maximum is not None):
            low = int(self.minimum) if self.minimum is not None else -(2**62)
            high = int(self.maximum) if self.maximum is not None else 2**62
            descriptor.integer_range = [IntegerRange(from_value=low, to_value=high, step=0)]
        elif isinstance(self.default, float) and (self.minimum is not None or self.maximum is not None):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(self.minimum if self.minimum is not None else -1e300),
                to_value=float(self.maximum if self.maximum is not None else 1e300), step=0.0)]
        return descriptor


class ParamValues(dict[str, Any]):
    """The current value of every parameter; ``given``: the ``track_given`` parameters that were set,
    at start-up (``-p``) or since."""

    def __init__(self) -> None:
        super().__init__()
        self.given: set[str] = set()


_TYPES = {bool: Parameter.Type.BOOL, int: Parameter.Type.INTEGER, float: Parameter.Type.DOUBLE,
          str: Parameter.Type.STRING}


def declare_validated(node: Node, specs: Sequence[ParamSpec], *, read_only: Sequence[str] = ()) -> ParamValues:
    """Declares every spec, checks the start-up values (raises :class:`ParameterError`) and installs a
    set-callback that rejects invalid values with the reason (the node keeps running).

    Returns a dict that always holds the current value of every parameter.
    """
    values = ParamValues()
    by_name = {spec.name: spec for spec in specs}
    for spec in specs:
        tracked = spec.track_given and spec.name not in read_only
        try:
            value = node.declare_parameter(spec.name, _TYPES[type(spec.default)] if tracked else spec.default,
                                           spec.descriptor(spec.name in read_only)).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as error:
            raise ParameterError(f"invalid parameter '{spec.name}': {error}. It is a {spec.kind} ({spec.description}); "
                                 f"pass it like -p {spec.name}:={spec.example}") from error
        if tracked and value is None:  # none given: it shows and holds its default
            node.set_parameters([Parameter(spec.name, value=spec.default)])
            value = spec.default
        elif tracked:
            values.given.add(spec.name)
        if value is None:  # a string array declared by type and not set
            value = []
        problem = spec.check(value)
        if problem:
            raise ParameterError(f"invalid parameter {problem} ({spec.description})")
        values[spec.name] = value

    def on_set(params: list[Parameter]) -> SetParametersResult:
        for param in params:
            spec = by_name.get(param.name)
            if spec is None:
                continue
            problem = spec.check(param.value)
            if problem:
                node.get_logger().warning(f"rejected parameter change: {problem}")
                return SetParametersResult(successful=False, reason=problem)
        for param in params:
            if param.name in by_name:
                values[param.name] = param.value
                if by_name[param.name].track_given:
                    values.given.add(param.name)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values


# The lockstep nodes' executor (read-only): benchmarks/bench_graph.py times both; docs/graph.md has the figures.
EXECUTOR_PARAM = ParamSpec("executor", "events", "rclpy executor that spins the node: events "
                           "(rclpy.experimental.EventsExecutor) or single (SingleThreadedExecutor)",
                           choices=("events", "single"))
