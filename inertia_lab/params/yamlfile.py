"""Read the ``node_name: ros__parameters:`` files the nodes use, safely and without rclpy."""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any, cast

import yaml

from inertia_lab.errors import ConfigError
from inertia_lab.params.spec import ParamSpec, resolve

__all__ = ['dump_parameters', 'flatten', 'load_node_parameters', 'safe_load']


class _RosYamlLoader(yaml.SafeLoader):  # type: ignore[misc]  # PyYAML has no type hints
    """SafeLoader that also reads ``1.2e6`` as a float, as the ROS 2 parameter parser does
    (YAML 1.1 would keep it a string)."""


_RosYamlLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X),
    list('-+0123456789.'))


#: Most entries (maps and values) :func:`flatten` walks: YAML aliases let a small file
#: describe an exponentially large tree.
MAX_ENTRIES = 100_000
#: Deepest nesting of maps :func:`flatten` follows.
MAX_DEPTH = 100


def safe_load(text: str) -> Any:
    """Parse YAML safely (no object construction), with ROS's reading of floats.

    Raises:
        yaml.YAMLError: Not YAML, an unsafe tag, or nested too deeply to read.
    """
    try:
        return yaml.load(text, Loader=_RosYamlLoader)  # noqa: S506 - a SafeLoader subclass
    except RecursionError:
        raise yaml.YAMLError('YAML nested too deeply to read') from None
    except ValueError as err:     # PyYAML's float() of a scalar its resolver took, e.g. '._'
        raise yaml.YAMLError(f'unreadable scalar ({err})') from None


def flatten(tree: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten nested maps to dotted names, as ROS 2 does with parameter files.

    Raises:
        ConfigError: A map contains itself (a YAML alias), is nested deeper than
            :data:`MAX_DEPTH`, or holds more than :data:`MAX_ENTRIES` entries in all.
    """
    flat: dict[str, Any] = {}
    walked = [0]

    def walk(tree: dict[str, Any], prefix: str, parents: tuple[int, ...]) -> None:
        if id(tree) in parents:
            raise ConfigError(f"map '{prefix.rstrip('.')}' contains itself (a YAML alias)")
        if len(parents) >= MAX_DEPTH:
            raise ConfigError(f'maps nested deeper than {MAX_DEPTH} levels')
        for key, value in tree.items():
            walked[0] += 1
            if walked[0] > MAX_ENTRIES:
                raise ConfigError(f'more than {MAX_ENTRIES} entries (YAML aliases?)')
            name = f'{prefix}{key}'
            if isinstance(value, dict):
                walk(value, name + '.', (*parents, id(tree)))
            else:
                flat[name] = value
    walk(tree, prefix, ())
    return flat


def load_node_parameters(path: str | Path, node: str) -> dict[str, Any]:
    """Return the flattened parameters of ``node`` in a ROS 2 parameter file.

    Sections named ``/**``, ``node`` and ``/node`` apply, in that order (later wins), the way
    ``--params-file`` applies them. A file without a matching section gives ``{}``.

    Raises:
        ConfigError: The file is missing, is not YAML, or is not in the ROS 2 layout.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as err:
        raise ConfigError(f'cannot read parameter file {path}: {err.strerror}') from err
    except UnicodeDecodeError as err:
        raise ConfigError(f'parameter file {path} is not UTF-8 text (byte {err.start}: '
                          f'{err.reason})') from None
    try:
        doc = safe_load(text)
    except yaml.YAMLError as err:
        raise ConfigError(f'parameter file {path} is not valid YAML: {err}') from err
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ConfigError(f'parameter file {path}: top level must map node names to sections')
    params: dict[str, Any] = {}
    for key in ('/**', node, '/' + node):
        section = doc.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            raise ConfigError(
                f"parameter file {path}: section '{key}' needs a 'ros__parameters:' map")
        try:
            params.update(flatten(section['ros__parameters']))
        except ConfigError as err:
            raise ConfigError(f"parameter file {path}: section '{key}': {err}") from None
    return params


class _QuotingDumper(yaml.SafeDumper):  # type: ignore[misc]  # PyYAML has no type hints
    """Quotes every string: rcl's parameter parser reads a bare ``N`` in a list as a bool."""


_QuotingDumper.add_representer(
    str, lambda dumper, value: dumper.represent_scalar('tag:yaml.org,2002:str', value,
                                                       style='"'))


def dump_parameters(doc: dict[str, Any]) -> str:
    """YAML text of a parameter-file document that both rcl and :func:`safe_load` read back
    to the same values."""
    return cast(str, yaml.dump(doc, Dumper=_QuotingDumper, sort_keys=False, allow_unicode=True))


#: The lab's parameter file, relative to the directory a command runs in.
LOCAL_PARAMS = Path('config/lab.yaml')


def default_params_file() -> Path:
    """The lab's default parameter file: ``config/lab.yaml`` in the current directory if
    there is one (a checkout), else the installed package's share copy, else the source
    tree's."""
    if LOCAL_PARAMS.is_file():
        return LOCAL_PARAMS
    try:
        # ament_index here, not at the top: the params room is imported without ROS
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory('inertia_lab')) / 'config' / 'lab.yaml'
        if share.is_file():
            return share
    except Exception:  # noqa: BLE001 - not installed as an ament package: the source tree
        pass
    return Path(__file__).resolve().parents[2] / 'config' / 'lab.yaml'


def node_parameters(specs: Iterable[ParamSpec], path: str | Path | None,
                    node: str) -> dict[str, Any]:
    """The resolved parameters of ``node`` (its section of the file at ``path``, default
    :func:`default_params_file`) against ``specs``, ``use_sim_time`` ignored: what the node
    itself would run with.

    Raises:
        ConfigError: the file cannot be read, or a value is outside its allowed range.
    """
    file = Path(path) if path is not None else default_params_file()
    return dict(resolve(specs, load_node_parameters(file, node), node=node,
                        ignore=('use_sim_time',)))
