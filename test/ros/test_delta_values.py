"""δ's wire formats (plain pytest, no rclpy): the statuses' key/value layouts in their order
and text, and the reading of the gravitational and pendulum results into the session's typed
inputs (duck-typed messages, as rclpy and a bag give them)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace as NS

from inertia_lab.estimation.delta_session import (DeltaConfig, DeltaSession, GravitationalGear,
                                                  PendulumInertias, delta_from_results)
from inertia_lab.params.delta import DELTA_SPECS, delta_config_from
from inertia_lab.params.spec import resolve
from inertia_lab.params.yamlfile import load_node_parameters
from inertia_lab.ros.delta_values import (GEAR_KEYS, LOCKED_KEYS, gear_values,
                                          gravitational_gear, gravitational_gears, locked_values,
                                          pendulum_inertias, pendulum_reduced, results_dict)

LAB = Path(__file__).resolve().parents[2] / 'config' / 'lab.yaml'
PAPER_I_TR = {'I': 7841.0, 'II': 5829.0, 'III': 3645.0, 'IV': 840.0}
I_PR, I_EP = 47.2, 2.05


def _config() -> DeltaConfig:
    return delta_config_from(resolve(DELTA_SPECS, load_node_parameters(LAB, 'delta_estimator'),
                                     node='delta_estimator', ignore=('use_sim_time',)))


def _kv(values: dict[str, str]) -> list[NS]:
    return [NS(key=k, value=v) for k, v in values.items()]


# -- the published δ ------------------------------------------------------------------------------
def test_a_gear_with_a_delta_has_every_key_in_order_as_exact_text() -> None:
    cfg = _config()
    res = delta_from_results(PAPER_I_TR, I_PR, I_EP, cfg)
    o = res.gears['I']
    values = gear_values(o, cfg.vehicle)
    assert tuple(values) == GEAR_KEYS
    assert values['delta'] == repr(o.result.delta) and float(values['delta']) == o.result.delta
    assert values['v_km_h'] == repr(3.6 * o.result.v_m_s)
    assert values['sprocket_radius_m'] == repr(float(cfg.vehicle.sprocket_radius_m))
    assert values['I_TR_source'] == 'gravitational' and values['reason'] == ''
    locked = locked_values(res.locked, cfg.vehicle)
    assert tuple(locked) == LOCKED_KEYS
    assert locked['gear'] == 'IV' and locked['delta'] == repr(res.locked.result.delta)


def test_a_gear_without_a_delta_has_only_the_sources_the_reason_and_the_notes() -> None:
    cfg = _config()
    res = delta_from_results({'I': 7841.0}, None, I_EP, cfg, notes=('a note', 'another'))
    values = gear_values(res.gears['II'], cfg.vehicle)
    assert tuple(values) == ('gear', 'I_TR_source', 'I_pr_source', 'I_EP_source', 'reason',
                             'notes')
    assert values['I_TR_source'] == '' and values['I_EP_source'] == 'pendulum'
    assert 'I_TR missing' in values['reason'] and 'I_pr not measured' in values['reason']
    assert values['notes'] == 'a note; another'
    locked = locked_values(res.locked, cfg.vehicle)
    assert tuple(locked) == ('gear', 'I_TR_source', 'I_pr_source', 'I_EP_source', 'reason',
                             'notes')


def test_the_result_dict_holds_the_statuses_and_the_curves() -> None:
    cfg = _config()
    res = delta_from_results(PAPER_I_TR, I_PR, I_EP, cfg)
    d = results_dict(res)
    assert d['gears'] == {g: gear_values(o, cfg.vehicle) for g, o in res.gears.items()}
    assert d['locked'] == locked_values(res.locked, cfg.vehicle)
    assert set(d['curves']) == set(PAPER_I_TR)
    c = d['curves']['II']
    assert c['n_t_rpm'] == res.gears['II'].curve_turbine[0].tolist()
    assert c['delta_v'] == res.gears['II'].curve_speed[1].tolist()
    assert len(c['v_m_s']) == cfg.curve_samples
    none = results_dict(delta_from_results({}, None, None, cfg))
    assert none['curves'] == {} and 'delta' not in none['gears']['I']


# -- the inputs ---------------------------------------------------------------------------------
def test_the_gravitational_table_is_read_gear_by_gear() -> None:
    msg = NS(status=[
        NS(name='gravitational_gear_I', values=_kv({'gear': 'I', 'n': '3',
                                                    'mean_kg_m2': repr(7841.25)})),
        NS(name='gravitational_gear_II', values=_kv({'n': '2', 'mean_kg_m2': '5829.5'})),
        NS(name='gravitational_gear_III', values=_kv({'gear': 'III', 'mean_kg_m2': ''})),
        NS(name='gravitational_gear_IV', values=_kv({'gear': 'IV', 'mean_kg_m2': 'nan'})),
        NS(name='gravitational_gear_N', values=_kv({'gear': 'N'}))])
    assert gravitational_gears(msg) == [
        GravitationalGear('I', 7841.25, '7841.25'), GravitationalGear('II', 5829.5, '5829.5'),
        GravitationalGear('III', None, ''), GravitationalGear('IV', None, 'nan'),
        GravitationalGear('N', None, '')]
    assert gravitational_gears(NS()) == []


def test_the_offline_gear_entry_reads_as_the_published_text() -> None:
    assert gravitational_gear('I', {'mean_kg_m2': 7841.25, 'n': 3}) == \
        GravitationalGear('I', 7841.25, '7841.25')
    assert gravitational_gear('II', {'mean_kg_m2': 0.0}) == GravitationalGear('II', 0.0, '0.0')
    assert gravitational_gear('III', {'mean_kg_m2': None}) == GravitationalGear('III', None, '')


def test_the_pendulum_reduction_is_read_with_its_status_radius_and_ratio() -> None:
    msg = NS(values=_kv({'sprocket_radius_m': '0.3', 'reducer_ratio': '1.0',
                         'reducer_efficiency': '1.0', 'I_pr_missing': '',
                         'I_pr_kg_m2': repr(47.1752), 'I_EP_missing': 'flywheel',
                         'status': 'I_pr = 47.175 kg m^2; I_EP: waiting for flywheel'}))
    assert pendulum_reduced(msg) == PendulumInertias(
        47.1752, None, 'I_pr = 47.175 kg m^2; I_EP: waiting for flywheel', 0.3, 1.0)
    assert pendulum_reduced(NS()) == PendulumInertias()
    assert pendulum_inertias({'I_pr_kg_m2': 47.5, 'I_EP_kg_m2': 'x'}) == PendulumInertias(47.5)


def test_the_session_fed_from_the_messages_says_what_the_pendulum_lacks() -> None:
    session = DeltaSession(_config())
    session.set_gravitational(gravitational_gears(NS(status=[
        NS(name=f'gravitational_gear_{g}', values=_kv({'gear': g, 'mean_kg_m2': repr(m)}))
        for g, m in PAPER_I_TR.items()])))
    session.set_pendulum(pendulum_reduced(NS(values=_kv({
        'I_EP_kg_m2': repr(I_EP), 'status': 'I_pr: waiting for road_wheel',
        'sprocket_radius_m': '0.32'}))))
    res = session.results()
    assert not res.gears['I'].ok
    assert 'I_pr not measured (pendulum: I_pr: waiting for road_wheel)' in res.gears['I'].reason
    assert any('r_rm = 0.32 m' in n for n in res.gears['I'].notes)
