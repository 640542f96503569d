"""``analyze --json`` typed at its edge: the published text back to numbers, booleans, null."""

from __future__ import annotations

import json
import math

from inertia_lab.estimation.text import text_value, value_text
from inertia_lab.offline.typed_json import typed_json


def test_the_text_of_each_kind_of_value_comes_back_as_that_value() -> None:
    for x in (836.4328799511458, -2.5e-7, 3, 0, True, False, None, 'platform'):
        assert text_value(value_text(x)) == x and type(text_value(value_text(x))) is type(x)
    assert text_value('nan') is None and text_value('-inf') is None


def test_an_analysis_as_json_has_no_number_as_text_and_keeps_names_as_text() -> None:
    analysis = {'bag': '123', 'messages': 10,
                'gravitational': {'runs': [{'run_index': '1', 'gear': 'IV', 'valid': 'true',
                                            'mass_kg': '600.0', 'reason': '',
                                            'i_echiv_kg_m2': '836.4', 'faults': ''}],
                                  'method': 'joint_fit'},
                'pendulum': {'table': [{'item': 'platform', 'valid': 'True',
                                        'periods_s': '3.25,3.5', 'name': '7',
                                        'I_pr_parts': 'flywheel', 'I_EP_missing': '',
                                        'I_TR_source': '42'}]},
                'uncertainty': {'k': math.nan}}
    out = typed_json(analysis)
    run = out['gravitational']['runs'][0]
    assert run == {'run_index': 1, 'gear': 'IV', 'valid': True, 'mass_kg': 600.0,
                   'reason': None, 'i_echiv_kg_m2': 836.4, 'faults': None}
    row = out['pendulum']['table'][0]
    assert row['valid'] is True and row['periods_s'] == [3.25, 3.5]
    assert row['I_pr_parts'] == ['flywheel'] and row['I_EP_missing'] == []
    assert row['name'] == '7' and row['I_TR_source'] == '42' and out['bag'] == '123'
    assert out['uncertainty']['k'] is None
    json.dumps(out, allow_nan=False)
