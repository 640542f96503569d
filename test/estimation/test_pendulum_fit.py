"""Exact damped pendulum fit (inertia_lab.estimation.pendulum_fit) against the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.estimation import pendulum_fit as pf
from inertia_lab.estimation.period import estimate_period
from inertia_lab.instruments.gx1 import Gx1Config, Gx1Model
from inertia_lab.physics.trifilar import TrifilarConfig, TrifilarGeometry, exact_period, simulate

T = np.arange(0.0, 75.0, 0.01)
STAMPS = np.round(T * 1e9).astype(np.int64)


def test_the_estimator_does_not_import_the_simulator() -> None:
    src = open(pf.__file__, encoding='utf-8').read()
    assert 'physics' not in src.replace('inertia_lab.physics.trifilar`` - the tests', '')


@pytest.mark.parametrize('a', [0.0, 0.05, 0.44, 1.0])
def test_the_exact_period_matches_the_simulator_to_machine_precision(a: float) -> None:
    geo = TrifilarGeometry()
    ours = float(pf.exact_period(0.7, 13.7, pf.Geometry.of(geo), a))
    assert ours == pytest.approx(float(exact_period(0.7, 13.7, geo, a)), rel=1e-13)


def test_period_terms_broadcast_one_draw_per_element_like_the_scalar_period() -> None:
    rng = np.random.default_rng(3)
    n = 7
    big_r, r = rng.normal(0.345, 1e-3, n), rng.normal(0.18, 1e-3, n)
    length, g = rng.normal(3.22, 1e-3, n), np.full(n, 9.81)
    mass, a = rng.normal(13.7, 0.05, n), rng.uniform(0.0, 0.5, n)
    a[0] = 0.0                                        # the small-angle limit too
    inertia = rng.normal(0.7, 0.01, n)
    terms = pf.period_terms(mass, big_r, r, length, g, a)
    assert terms.c.shape == terms.e.shape == (n, 96)
    each = [float(pf.exact_period(inertia[k], mass[k], pf.Geometry(big_r[k], r[k], length[k],
                                                                   g[k]), a[k]))
            for k in range(n)]
    np.testing.assert_array_equal(terms.period(inertia), each)
    t0 = 2 * math.pi * math.sqrt(inertia[0] * pf.Geometry(big_r[0], r[0], length[0]).z0 / (
        mass[0] * 9.81 * big_r[0] * r[0]))
    assert each[0] == pytest.approx(t0, rel=1e-13)


def test_crossing_weights_sum_to_one_and_are_symmetric() -> None:
    w = pf.crossing_weights(20)
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(w, w[::-1], atol=1e-14)


@pytest.fixture(scope='module')
def platform() -> tuple[TrifilarConfig, object]:
    cfg = TrifilarConfig(initial_twist_deg=25.0)
    return cfg, simulate(cfg, T)


def test_clean_damped_trace_gives_the_true_inertia(platform) -> None:
    cfg, tr = platform
    s = estimate_period(STAMPS, tr.phi_dot)
    r = pf.fit_inertia(s.period_s, cfg.total_mass_kg, s.rate_amplitudes_rad_s, cfg.geometry,
                       u_period_s=pf.period_stderr(s.crossing_stamps_ns))
    assert r.inertia_kg_m2 == pytest.approx(cfg.total_inertia_kg_m2, rel=3e-6)
    # the paper's Eq. 35 is off by ~1.9 % (decayed amplitude, L vs z0)
    assert r.small_angle_inertia_kg_m2 / cfg.total_inertia_kg_m2 - 1 > 0.015
    assert r.ci95_low_kg_m2 < r.inertia_kg_m2 < r.ci95_high_kg_m2
    assert 0 < r.zeta < 0.01


def test_noisy_traces_lie_within_the_stated_uncertainty_and_cover(platform) -> None:
    cfg, tr = platform
    truth = cfg.total_inertia_kg_m2
    inside, z = 0, []
    n = 30
    for k in range(n):
        imu = Gx1Model(Gx1Config(rate_hz=100.0), np.random.default_rng(100 + k)).sample(
            tr.phi, tr.phi_dot, -tr.z_ddot)
        s = estimate_period(STAMPS, imu.gyro_rad_s[:, 2])
        r = pf.fit_inertia(s.period_s, cfg.total_mass_kg, s.rate_amplitudes_rad_s,
                           cfg.geometry, u_period_s=pf.period_stderr(s.crossing_stamps_ns))
        z.append((r.inertia_kg_m2 - truth) / r.u_kg_m2)
        inside += r.ci95_low_kg_m2 <= truth <= r.ci95_high_kg_m2
    assert inside >= 25                       # ~95 % of 30; binomial 1 % tail ~ 25
    assert 0.6 < float(np.std(z)) < 1.5       # u is the actual scatter
    assert abs(float(np.mean(z))) < 0.6       # no bias against u


def test_the_mean_period_u_takes_the_larger_of_scatter_and_stderr() -> None:
    assert pf.mean_period_u([3.0, 3.0, 3.0, 3.0], [4e-5] * 4) == pytest.approx(2e-5)
    u = pf.mean_period_u([3.0, 3.001, 2.999, 3.0], [1e-6] * 4)
    assert u == pytest.approx(math.sqrt(np.var([3.0, 3.001, 2.999, 3.0], ddof=1) / 4))


def test_the_rate_scale_uncertainty_enters_the_budget() -> None:
    rates = [0.8] * 20
    a = pf.fit_inertia(3.3, 13.7, rates, u_period_s=1e-5)
    b = pf.fit_inertia(3.3, 13.7, rates, u_period_s=1e-5, u_rate_scale=0.01)
    assert b.u_kg_m2 > a.u_kg_m2 and 'amplitude' in b.contributions
