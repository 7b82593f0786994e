"""Declaring a node's parameters from `ParamSpec`s and validating them (the rclpy side)."""

from typing import Any, Dict, Iterable

from biped_sim.params import ParameterError, ParamSpec
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter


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
        default = spec.default
        if isinstance(default, list) and not default:
            # An empty list carries no element type; declare the array type explicitly.
            kind = (Parameter.Type.DOUBLE_ARRAY if spec.kind == 'float_list'
                    else Parameter.Type.STRING_ARRAY)
            descriptor.dynamic_typing = False
            param = node.declare_parameter(spec.name, kind, descriptor)
        else:
            param = node.declare_parameter(spec.name, default, descriptor)
        value = param.value
        if value is None:
            value = []
        elif spec.kind.endswith('_list'):
            value = list(value)
        values[spec.name] = spec.validate(value)
    return values


__all__ = ['ParameterError', 'declare_validated']
