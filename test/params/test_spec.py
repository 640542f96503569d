"""The one parameter mechanism: ranges, types, unknown names, parameter files."""

from __future__ import annotations

from pathlib import Path

import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.params import ParamSpec, load_node_parameters, resolve
from inertia_lab.params.nodes import NODE_SPECS

ROOT = Path(__file__).resolve().parents[2]


def test_open_and_closed_bounds_are_enforced_and_named() -> None:
    spec = ParamSpec('rate_hz', 100.0, 'rate', 'Hz', low=0.0, low_open=True, high=1e3)
    assert spec.check(5) == 5.0 and isinstance(spec.check(5), float)
    assert spec.check(1e3) == 1e3
    with pytest.raises(ConfigError, match=r"'rate_hz' = 0.0 Hz is outside .*\(0, 1000\]"):
        spec.check(0.0)


def test_integers_reject_fractions_and_booleans_reject_numbers() -> None:
    with pytest.raises(ConfigError, match='integer'):
        ParamSpec('n', 3, 'n', low=0).check(2.5)
    with pytest.raises(ConfigError, match='true or false'):
        ParamSpec('flag', False, 'f').check(1)


def test_choices_and_lists_are_checked_item_by_item() -> None:
    gears = ParamSpec('gears', ['N'], 'g', choices=('N', 'I'), min_length=1)
    assert gears.check(['I', 'N']) == ['I', 'N']
    with pytest.raises(ConfigError, match='one of N, I'):
        gears.check(['I', 'V'])
    with pytest.raises(ConfigError, match='at least 1'):
        gears.check([])
    table = ParamSpec('t', [0.0], 't', low=0.0, high=1.0)
    with pytest.raises(ConfigError, match="'t'"):
        table.check([0.5, 1.5])


def test_nan_and_infinity_are_not_numbers_in_range() -> None:
    with pytest.raises(ConfigError, match='finite'):
        ParamSpec('x', 1.0, 'x').check(float('nan'))


def test_unknown_parameters_are_rejected_with_the_known_ones() -> None:
    with pytest.raises(ConfigError, match="unknown parameter 'drop_mas_kg'"):
        resolve(NODE_SPECS['rs38_encoder'], {'drop_mas_kg': 1.0}, node='rs38_encoder')


@pytest.mark.parametrize('node', sorted(NODE_SPECS))
def test_the_default_config_file_is_valid_for_every_node(node: str) -> None:
    values = load_node_parameters(ROOT / 'config' / 'lab.yaml', node)
    resolved = resolve(NODE_SPECS[node], values, node=node, ignore=('use_sim_time',))
    assert set(resolved) == {spec.name for spec in NODE_SPECS[node]}


def test_parameter_files_apply_wildcard_then_node_sections(tmp_path: Path) -> None:
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    a: 1\n    b: 1\n'
                    'n:\n  ros__parameters:\n    b: 2.0e3\n    g:\n      N: {x: 3}\n')
    assert load_node_parameters(path, 'n') == {'a': 1, 'b': 2000.0, 'g.N.x': 3}


def test_malformed_yaml_is_a_config_error_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / 'bad.yaml'
    path.write_text('n:\n  ros__parameters: [unclosed\n')
    with pytest.raises(ConfigError, match='bad.yaml is not valid YAML'):
        load_node_parameters(path, 'n')


def test_yaml_tags_that_construct_objects_are_refused(tmp_path: Path) -> None:
    path = tmp_path / 'evil.yaml'
    path.write_text('n:\n  ros__parameters:\n    x: !!python/object/apply:os.system [ls]\n')
    with pytest.raises(ConfigError, match='not valid YAML'):
        load_node_parameters(path, 'n')


def test_a_required_parameter_left_out_is_missing_not_out_of_range() -> None:
    spec = ParamSpec('vehicle_mass_kg', 0.0, 'Vehicle mass', 'kg', low=0.0, low_open=True)
    with pytest.raises(ConfigError) as err:
        resolve([spec], {}, node='delta_estimator')
    text = str(err.value)
    assert "'vehicle_mass_kg' of node 'delta_estimator' is missing" in text
    assert '(0, inf) kg' in text and '= 0.0' not in text
    with pytest.raises(ConfigError, match=r"'vehicle_mass_kg' = 0\.0 kg is outside"):
        resolve([spec], {'vehicle_mass_kg': 0.0}, node='delta_estimator')
    assert resolve([spec], {'vehicle_mass_kg': 12.5}) == {'vehicle_mass_kg': 12.5}
