"""Parameter specifications, validation and parameter-file loading (no rclpy)."""

from inertia_lab.params.spec import GEARS, ParamSpec, resolve
from inertia_lab.params.yamlfile import load_node_parameters

__all__ = ['GEARS', 'ParamSpec', 'load_node_parameters', 'resolve']
