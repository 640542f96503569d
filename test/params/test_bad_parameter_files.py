"""Bad parameter files found by fuzzing (test/fuzz): each is a ConfigError naming the file,
never another exception, and none takes long."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml

from inertia_lab.errors import ConfigError
from inertia_lab.params import load_node_parameters, resolve
from inertia_lab.params.nodes import NODE_SPECS
from inertia_lab.params.yamlfile import safe_load
from inertia_lab.ros.runner import check_params_files

BAD = {
    'not-utf-8': (b'lab_clock:\n  ros__parameters:\n    speed_factor: 2\n\xa2\n', 'not UTF-8'),
    'float-of-dot': (b'lab_clock:\n  ros__parameters:\n    speed_factor: ._\n',
                     'not valid YAML'),                   # was ValueError from PyYAML
    'nested-too-deep': (b'lab_clock:\n  ros__parameters:\n    x: ' + b'[' * 800,
                        'not valid YAML'),                # was RecursionError
    'map-contains-itself': (b'/**:\n  ros__parameters: &a\n    x: *a\n',
                            'contains itself'),           # was RecursionError in flatten
    'alias-bomb': (b'a0: &a0 {x: 1, y: 2, z: 3}\n'
                   + b''.join(f'a{i}: &a{i} {{p: *a{i - 1}, q: *a{i - 1}, r: *a{i - 1}, '
                              f's: *a{i - 1}}}\n'.encode() for i in range(1, 12))
                   + b'/**:\n  ros__parameters:\n    big: *a11\n',
                   'more than 100000 entries'),           # 4**11 entries: minutes, GBs
}


@pytest.mark.parametrize('name', sorted(BAD))
def test_a_bad_parameter_file_is_a_config_error_naming_it(tmp_path: Path, name: str) -> None:
    data, why = BAD[name]
    path = tmp_path / f'{name}.yaml'
    path.write_bytes(data)
    start = time.monotonic()
    with pytest.raises(ConfigError, match=why) as err:
        load_node_parameters(path, 'lab_clock')
    assert str(path) in str(err.value)
    with pytest.raises(ConfigError):
        check_params_files(['lab_clock', '--ros-args', '--params-file', str(path)])
    assert time.monotonic() - start < 5.0


def test_safe_load_reports_unreadable_yaml_as_a_yaml_error() -> None:
    for text in ('x: ._', 'x: ' + '[' * 800):
        with pytest.raises(yaml.YAMLError):
            safe_load(text)


@pytest.mark.parametrize(('node', 'name', 'value'), [
    ('lab_clock', 'speed_factor', 10 ** 400),
    ('lab_clock', 'speed_factor', int('f' * 5000, 16)),
    ('gear_select', 'rise_table_s', [0.0, 10 ** 400]),
], ids=['beyond-a-double', 'too-long-to-print', 'in-a-list'])
def test_an_integer_too_large_for_a_float_parameter_is_a_config_error(
        node: str, name: str, value: object) -> None:
    with pytest.raises(ConfigError, match=f"'{name}' = .* must be"):
        resolve(NODE_SPECS[node], {name: value})             # was OverflowError


def test_an_integer_too_long_to_print_is_named_in_a_short_message() -> None:
    with pytest.raises(ConfigError, match='<int too large to show>') as err:
        resolve(NODE_SPECS['lab_clock'], {'speed_factor': int('f' * 5000, 16)})
    assert len(str(err.value)) < 200                          # was ValueError from repr()
