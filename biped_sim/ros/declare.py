"""Declaring a node's parameters from `ParamSpec`s and validating them (the rclpy side)."""

import difflib
from functools import lru_cache
from typing import Any, Dict, FrozenSet, Iterable, List

from biped_sim.model.description import config_path
from biped_sim.ros.param_specs import ParameterError, ParamSpec
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node


def declare_validated(node: Node, specs: Iterable[ParamSpec]) -> Dict[str, Any]:
    """Declare every spec on `node`, read the values and validate them.

    Types are dynamic at declaration so that `-p slope_sagittal_deg:=3` (an integer) is accepted
    as 3.0; the spec decides what is allowed. Every parameter is read-only: `ros2 param set`
    is refused (the nodes read their parameters once, at start).

    Raises:
        ParameterError: naming the first bad parameter and its allowed range.
    """
    values = {}
    for spec in specs:
        # Read-only: every node reads its parameters once at start, so a runtime set would
        # be answered successful and never take effect; rclpy refuses it with a reason instead.
        descriptor = ParameterDescriptor(
            name=spec.name, description=spec.description + ' (read-only: set at start)',
            additional_constraints=f'{spec.allowed()}', dynamic_typing=True, read_only=True)
        _add_range(descriptor, spec)
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor)
        except InvalidParameterValueException as err:
            # Outside the descriptor's range: the spec names the parameter and its range.
            given = node._parameter_overrides.get(spec.name)
            spec.validate(spec.default if given is None else given.value)
            raise ParameterError(f"parameter '{spec.name}': {err}") from None
        value = param.value
        if spec.kind.endswith('_list') and (isinstance(value, (list, tuple))
                                            or hasattr(value, 'tolist')):
            value = list(value)      # rclpy gives array.array for numeric arrays
        values[spec.name] = spec.validate(value)
    for warning in unknown_override_warnings(set(node._parameters),
                                             set(getattr(node, '_parameter_overrides', {}))):
        node.get_logger().warning(warning)
    return values


def _add_range(descriptor: ParameterDescriptor, spec: ParamSpec) -> None:
    """Give the descriptor the spec's range, for `ros2 param describe` (both bounds only)."""
    if spec.low is None or spec.high is None:
        return
    if spec.kind == 'float':
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    elif spec.kind == 'int':
        descriptor.integer_range = [IntegerRange(
            from_value=int(spec.low), to_value=int(spec.high), step=1)]


@lru_cache(maxsize=1)
def package_parameter_names() -> FrozenSet[str]:
    """Return every key of the package's config/biped.yaml (the graph's parameters).

    Those are other nodes' keys when a node does not declare them: one file feeds all nodes.
    An unreadable file gives the empty set (every undeclared override is then reported).
    """
    import yaml
    try:
        config = yaml.safe_load(config_path('biped.yaml').read_text(encoding='utf-8'))
        return frozenset(k for section in config.values()
                         for k in (section or {}).get('ros__parameters', {}))
    except (OSError, ValueError, AttributeError, yaml.YAMLError):
        return frozenset()


def unknown_override_warnings(declared: set, overrides: set) -> List[str]:
    """Return one warning per override no node of the package declares (a misspelling).

    `declared` are the node's parameter names, `overrides` the names given to it by params
    files and `-p`. Another node's key is silent: the same file serves every node.
    """
    known = declared | package_parameter_names()
    out = []
    for name in sorted(overrides - known):
        if name.startswith('qos_overrides.'):
            continue
        close = difflib.get_close_matches(name, sorted(known), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ''
        out.append(f"parameter '{name}' is not a parameter of this node or of any node of "
                   f'the graph: ignored{hint}')
    return out


__all__ = ['ParameterError', 'declare_validated', 'unknown_override_warnings']
