"""Declare a node's parameters from its specs and validate them at start."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from inertia_lab.params.spec import ParamSpec, ParamValue, resolve

__all__ = ['declare_and_resolve']

#: Parameters every rclpy node has, which no spec describes.
ROS_BUILTIN = ('use_sim_time', 'start_type_description_service')


def declare_and_resolve(node: Node, specs: Iterable[ParamSpec]) -> dict[str, ParamValue]:
    """Declare every spec'd parameter on ``node`` and return the validated values.

    Parameters are declared with dynamic typing so that a wrongly typed value in a parameter
    file reaches the spec's check and gets its message (name, value, allowed range) instead of
    an rclpy type exception. Overrides naming no declared parameter are rejected too, so a typo
    in a parameter file does not pass silently.

    Raises:
        ConfigError: A value is invalid or a parameter is unknown.
    """
    specs = tuple(specs)
    values: dict[str, Any] = {}
    for spec in specs:
        descriptor = ParameterDescriptor(
            description=f'{spec.description} [{spec.unit or "-"}], allowed {spec.allowed()}',
            dynamic_typing=True)
        param = node.declare_parameter(spec.name, spec.default, descriptor)
        values[spec.name] = param.value
    # only what was given (a parameter file, -p): a required one left out is 'missing',
    # not its placeholder default 'out of range'
    overrides = getattr(node, '_parameter_overrides', {})
    given = {name: values.get(name) for name in overrides}
    return resolve(specs, given, node=node.get_name(), ignore=ROS_BUILTIN)
