"""Parameter specifications, validation and parameter-file loading (no rclpy)."""

from inertia_lab.params.spec import GEARS, ParamSpec, resolve
from inertia_lab.params.yamlfile import default_params_file, load_node_parameters, node_parameters

__all__ = ['GEARS', 'ParamSpec', 'default_params_file', 'load_node_parameters',
           'node_parameters', 'resolve']
