"""GUM budgets with Monte Carlo check (inertia_lab.estimation.uncertainty)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from inertia_lab.estimation import uncertainty as U
from inertia_lab.estimation.delta_session import DeltaConfig, delta_from_results
from inertia_lab.estimation.gravitational import equivalent_inertia_computer_assisted
from inertia_lab.estimation.parts import DEFAULT_CATALOG, load_parts_catalog
from inertia_lab.estimation.reduction import WheelGroup, reduce_running_gear
from inertia_lab.params import load_node_parameters, resolve
from inertia_lab.params.delta import DELTA_SPECS, delta_config_from
from inertia_lab.physics.trifilar import PLATFORM_INERTIA_KG_M2, TrifilarGeometry, exact_period
from inertia_lab.vehicle_data import DeltaUnavailable

LAB_YAML = Path(__file__).resolve().parents[2] / 'config' / 'lab.yaml'


def test_gum_and_monte_carlo_agree_on_a_product() -> None:
    b = U.propagate('y', lambda a, c: a * c, [U.Input('a', 2.0, 0.01), U.Input('c', 3.0, 0.02)],
                    rng=np.random.default_rng(1), draws=20000, vectorized=True)
    assert b.value == 6.0
    assert b.u == pytest.approx(math.hypot(3 * 0.01, 2 * 0.02), rel=1e-9)
    assert b.mc_u == pytest.approx(b.u, rel=0.03)
    assert b.largest() == ['c', 'a']
    assert (b.ci95_low, b.ci95_high) == pytest.approx((6 - 2 * b.u, 6 + 2 * b.u))


def test_the_interval_covers_in_a_seeded_simulation() -> None:
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(400):
        a, c = rng.normal(2.0, 0.01), rng.normal(3.0, 0.02)
        b = U.propagate('y', lambda x, y: x * y, [U.Input('a', a, 0.01), U.Input('c', c, 0.02)])
        hits += b.ci95_low <= 6.0 <= b.ci95_high
    assert 0.93 <= hits / 400 <= 0.985          # k = 2: 95.4 %


def test_eq22_budget_reproduces_eq22_and_its_mc() -> None:
    runs = [{'mass_kg': 600.0, 'eps1': 0.5 + 1e-3 * k, 'eps2': -0.05, 'u_eps1': 1e-3,
             'u_eps2': 1e-4} for k in range(5)]
    b = U.budget_eq22('I', runs, u_mass_kg=0.05, r_m=0.2689, u_r_m=2e-4, g=9.81, u_g=5e-4,
                      rng=np.random.default_rng(2), draws=5000)
    ref = np.mean([equivalent_inertia_computer_assisted(600.0, 0.2689, r['eps1'], r['eps2'],
                                                        9.81) for r in runs])
    assert b.value == pytest.approx(ref, rel=1e-14)
    assert b.mc_u == pytest.approx(b.u, rel=0.05)
    assert b.largest()[0] in ('repeat scatter across runs', 'drum radius r')


def test_part_budget_is_exact_on_clean_data_and_agrees_with_mc() -> None:
    geo = TrifilarGeometry()
    a = 0.4
    m_i, i_i = 120.0, 5.2768
    t_p = float(exact_period(PLATFORM_INERTIA_KG_M2, 13.7, geo, a))
    t_a = float(exact_period(PLATFORM_INERTIA_KG_M2 + i_i, 13.7 + m_i, geo, a))
    b = U.budget_part('I', big_r=0.345, r=0.18, length=3.22, g=9.81, m_p=13.7, m_i=m_i,
                      t_p=t_p, u_t_p=2e-5, t_a=t_a, u_t_a=2e-5, a_p=a, a_a=a,
                      s=U.UncertaintySettings(), rng=np.random.default_rng(3), draws=4000)
    assert b.value == pytest.approx(i_i, rel=1e-12)
    assert b.mc_u == pytest.approx(b.u, rel=0.05)
    assert set(b.largest()) <= {'disk radius r', 'platform radius R', 'part mass m_i',
                                'wire length L', 'gravity g'}


def test_lab_uncertainty_reduces_the_parts_like_eq_26() -> None:
    geo = TrifilarGeometry()
    cat = load_parts_catalog(DEFAULT_CATALOG)
    a = 0.4
    t_p = float(exact_period(PLATFORM_INERTIA_KG_M2, 13.7, geo, a))
    rows = [{'item': 'platform', 'mean_period_s': repr(t_p), 'period_u_s': '2e-05',
             'mean_amplitude_deg': repr(math.degrees(a)), 'mass_kg': '13.7'}]
    for p in cat.parts:
        t = float(exact_period(PLATFORM_INERTIA_KG_M2 + p.inertia_kg_m2, 13.7 + p.mass_kg, geo,
                               a))
        rows.append({'item': p.name, 'mean_period_s': repr(t), 'period_u_s': '2e-05',
                     'mean_amplitude_deg': repr(math.degrees(a)),
                     'mass_kg': repr(13.7 + p.mass_kg)})
    s = U.UncertaintySettings(draws=300)
    out = U.lab_uncertainty(None, {'table': rows}, s, drum_radius_m=0.2689, gravity_m_s2=9.81,
                            geometry=geo, catalog=cat, rng=np.random.default_rng(4))
    for p in cat.parts:
        assert out['parts'][p.name]['value'] == pytest.approx(p.inertia_kg_m2, rel=1e-9)
    groups = [[WheelGroup(p.inertia_kg_m2, p.radius_m, p.count) for p in cat.of_kind(k)]
              for k in ('tensioning_wheel', 'road_wheel', 'support_roller')]
    ref = reduce_running_gear(cat.sprocket_radius_m, *groups)
    pr = out['reduced']['I_pr']
    assert pr['value'] == pytest.approx(ref, rel=1e-9)
    assert pr['ci95_low'] < ref < pr['ci95_high']
    assert pr['mc_u'] == pytest.approx(pr['u'], rel=0.15)
    assert 'I_EP' in out['reduced']


def _lab_delta_config() -> DeltaConfig:
    p = resolve(DELTA_SPECS, load_node_parameters(LAB_YAML, 'delta_estimator'),
                node='delta_estimator', ignore=('use_sim_time',))
    return delta_config_from(p)


def _given(v: float, u: float) -> U.Budget:
    return U.Budget('x', v, u, v - 2 * u, v + 2 * u, ())


def test_delta_budget_agrees_with_delta_from_results_and_its_mc() -> None:
    cfg = _lab_delta_config()
    b = U.budget_delta('d', 'II', _given(5829.0, 4.4), _given(150.0, 0.5), _given(3.0, 0.01),
                       cfg, U.UncertaintySettings(), rng=np.random.default_rng(0), draws=300)
    ref = delta_from_results({'II': 5829.0}, 150.0, 3.0, cfg).gears['II'].result.delta
    assert b.value == pytest.approx(ref, rel=1e-12)
    assert b.mc_u == pytest.approx(b.u, rel=0.2)
    assert b.largest()[0] == 'vehicle mass M_a'


def test_a_gear_without_delta_gets_no_budget_but_the_reason() -> None:
    with pytest.raises(DeltaUnavailable):
        U.budget_delta('d', 'N', _given(506.0, 1.0), _given(150.0, 0.5), _given(3.0, 0.01),
                       _lab_delta_config(), U.UncertaintySettings(),
                       rng=np.random.default_rng(0), draws=50)


def test_draws_that_all_fail_give_no_monte_carlo_check() -> None:
    b = U.propagate('q', lambda x: np.full(np.shape(x), math.nan) if np.ndim(x) else x,
                    [U.Input('x', 1.0, 0.1)], rng=np.random.default_rng(0), draws=20,
                    vectorized=True)
    assert b.value == 1.0 and b.mc_u is None and b.mc_draws == 0


def test_the_report_table_puts_paper_lab_and_truth_side_by_side() -> None:
    from inertia_lab.report.markdown import methods_md
    grav = {'gears': {'II': {'mean_kg_m2': 5818.0}},
            'joint_fit': {'gears': {'II': {'valid': True, 'i_kg_m2': 5829.0,
                                           'se': {'I': 4.0}, 'ci95': {'I': [5821.0, 5837.0]}}}}}
    pend = {'table': [{'item': 'platform', 'inertia_small_angle_kg_m2': '0.71',
                       'inertia_exact_kg_m2': '0.6969', 'inertia_corrected_u_kg_m2': '1e-5',
                       'inertia_corrected_ci95_low_kg_m2': '0.69688',
                       'inertia_corrected_ci95_high_kg_m2': '0.69692'}]}
    md = methods_md(grav, pend, None, {'II': 5830.0}, {'platform': 0.6969})
    assert '[5821, 5837]' in md and '5829' in md and '[0.69688, 0.69692]' in md
    assert '-0.206' in md          # Eq. 22 error vs truth
