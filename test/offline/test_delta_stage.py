"""The offline δ stage feeds the same DeltaSession the live delta_estimator feeds, through the
same readers (inertia_lab.ros.delta_values)."""

from __future__ import annotations

from types import SimpleNamespace

from inertia_lab.estimation.delta_session import DeltaSession
from inertia_lab.offline.stages import DeltaStage
from inertia_lab.params import default_params_file
from inertia_lab.ros.delta_values import gravitational_gears, pendulum_reduced, results_dict

GEARS = {'N': 506.0, 'I': 7841.25, 'II': 5829.5, 'III': 3645.0, 'IV': 840.125}
REDUCED = {'I_pr_kg_m2': repr(47.1752), 'I_EP_kg_m2': repr(2.04646), 'status': 'ok',
           'sprocket_radius_m': '0.3', 'reducer_ratio': '1.0'}


def live_messages(gears: dict[str, float]) -> tuple[SimpleNamespace, SimpleNamespace]:
    """What /estimates/gravitational/gears and /estimates/pendulum/reduced carry."""
    def kv(values: dict[str, str]) -> list[SimpleNamespace]:
        return [SimpleNamespace(key=k, value=v) for k, v in values.items()]
    array = SimpleNamespace(status=[
        SimpleNamespace(name=f'gravitational_gear_{g}',
                        values=kv({'gear': g, 'n': '3', 'mean_kg_m2': repr(m)}))
        for g, m in gears.items()])
    return array, SimpleNamespace(values=kv(REDUCED))


def offline_inputs(gears: dict[str, float]) -> tuple[dict[str, object], dict[str, object]]:
    """The offline analyzers' results for the same inputs."""
    return ({'gears': {g: {'mean_kg_m2': m, 'n': 3} for g, m in gears.items()}},
            {'reduced': dict(REDUCED)})


def test_offline_delta_equals_the_live_session_fed_with_the_messages() -> None:
    stage = DeltaStage(default_params_file())
    assert stage.config is not None
    live = DeltaSession(stage.config)
    array, reduced = live_messages(GEARS)
    live.set_gravitational(gravitational_gears(array))
    live.set_pendulum(pendulum_reduced(reduced))
    offline = stage.compute(*offline_inputs(GEARS))
    expected = results_dict(live.results())
    for key in ('gears', 'locked', 'curves'):
        assert offline[key] == expected[key]
    assert offline['gears']['I']['delta'] not in ('', None)
    assert offline['inputs']['I_TR_kg_m2'] == GEARS          # as given, N too


def test_a_gear_without_a_mean_gets_the_live_reason_offline_too() -> None:
    stage = DeltaStage(default_params_file())
    assert stage.config is not None
    gears = dict(GEARS, II=0.0)
    live = DeltaSession(stage.config)
    array, reduced = live_messages(gears)
    live.set_gravitational(gravitational_gears(array))
    live.set_pendulum(pendulum_reduced(reduced))
    offline = stage.compute(*offline_inputs(gears))
    assert offline['gears']['II'] == results_dict(live.results())['gears']['II']
    assert 'mean_kg_m2' in offline['gears']['II']['reason']
