"""The trifilar pendulum simulator: exact geometry, periods, energy, config validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.physics.trifilar import (PAPER_PLATFORM_PERIOD_S, TrifilarConfig,
                                          TrifilarGeometry, TrifilarRun, energy, exact_period,
                                          simulate)

UNDAMPED = dict(viscous_damping_n_m_s=0.0, drag_damping_n_m_s2=0.0)


def _crossings(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    i = np.where((x[:-1] < 0) & (x[1:] >= 0))[0]
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


def test_default_platform_small_angle_period_is_the_papers_mean_period() -> None:
    assert TrifilarConfig().small_angle_period() == pytest.approx(PAPER_PLATFORM_PERIOD_S,
                                                                  rel=1e-12)


def test_depth_at_rest_is_the_vertical_height() -> None:
    geo = TrifilarGeometry()
    assert float(geo.depth(0.0)) == pytest.approx(math.sqrt(3.22 ** 2 - 0.165 ** 2), rel=1e-14)
    phi = 0.4
    z2 = 3.22 ** 2 - 0.345 ** 2 - 0.18 ** 2 + 2 * 0.345 * 0.18 * math.cos(phi)
    assert float(geo.depth(phi)) == pytest.approx(math.sqrt(z2), rel=1e-14)


def test_simulated_small_amplitude_period_equals_the_analytic_one() -> None:
    cfg = TrifilarConfig(initial_twist_deg=0.05, **UNDAMPED)
    t = np.arange(0.0, 20.0, 1e-3)
    cr = _crossings(t, simulate(cfg, t).phi_dot)
    assert np.mean(np.diff(cr)) == pytest.approx(cfg.small_angle_period(), rel=1e-6)


@pytest.mark.parametrize('deg', [20.0, 25.0, 45.0])
def test_large_amplitude_period_of_the_simulation_matches_the_energy_integral(deg: float) -> None:
    cfg = TrifilarConfig(initial_twist_deg=deg, **UNDAMPED)
    t = np.arange(0.0, 20.0, 5e-4)
    cr = _crossings(t, simulate(cfg, t).phi_dot)
    assert np.mean(np.diff(cr)) == pytest.approx(float(cfg.exact_period()), rel=1e-8)


def test_large_amplitude_period_grows_like_a_pendulum_series() -> None:
    cfg = TrifilarConfig(**UNDAMPED)
    t0 = cfg.small_angle_period()
    ratios = [float(cfg.exact_period(math.radians(d))) / t0 for d in (5, 10, 20, 25)]
    assert ratios == sorted(ratios)
    for d, ratio in zip((5, 10, 20, 25), ratios):
        a = math.radians(d)
        assert ratio == pytest.approx(1 + a * a / 16, rel=1e-3)


def test_energy_is_conserved_without_damping() -> None:
    cfg = TrifilarConfig(initial_twist_deg=40.0, **UNDAMPED)
    tr = simulate(cfg, np.linspace(0.0, 60.0, 3001))
    e = energy(cfg, tr.phi, tr.phi_dot)
    assert np.ptp(e) / e[0] < 1e-8


def test_damping_dissipates_energy_monotonically() -> None:
    cfg = TrifilarConfig()
    tr = simulate(cfg, np.linspace(0.0, 60.0, 601))
    e = energy(cfg, tr.phi, tr.phi_dot)
    assert np.all(np.diff(e) <= 1e-12)
    assert e[-1] < 0.9 * e[0]


def test_vertical_acceleration_is_the_second_derivative_of_depth() -> None:
    cfg = TrifilarConfig()
    t = np.arange(0.0, 10.0, 1e-3)
    tr = simulate(cfg, t)
    num = np.gradient(np.gradient(tr.z, t), t)
    assert np.allclose(tr.z_ddot[5:-5], num[5:-5], atol=1e-6)


def test_run_evaluated_in_chunks_equals_one_evaluation() -> None:
    cfg = TrifilarConfig()
    t = np.arange(0.0, 130.0, 0.01)
    whole = simulate(cfg, t)
    run = TrifilarRun(cfg, segment_s=7.0)
    parts = np.concatenate([run.evaluate(c).phi for c in np.array_split(t, 13)])
    assert np.allclose(parts, whole.phi, rtol=0, atol=1e-8)


@pytest.mark.parametrize('kwargs, name', [
    (dict(platform_radius_m=0.0), 'platform_radius_m'),
    (dict(disk_radius_m=-0.1), 'disk_radius_m'),
    (dict(wire_length_m=0.1), 'wire_length_m'),
    (dict(platform_mass_kg=0.0), 'platform_mass_kg'),
    (dict(platform_inertia_kg_m2=-1.0), 'platform_inertia_kg_m2'),
    (dict(part_mass_kg=-1.0), 'part_mass_kg'),
    (dict(viscous_damping_n_m_s=math.nan), 'viscous_damping_n_m_s'),
    (dict(initial_twist_deg=0.0), 'initial_twist_deg'),
    (dict(initial_twist_deg=60.5), 'initial_twist_deg'),
    (dict(initial_twist_deg=-5.0), 'initial_twist_deg'),
])
def test_invalid_config_raises_config_error_naming_the_argument(kwargs: dict, name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        TrifilarConfig(**kwargs)


def test_config_error_is_a_value_error_and_states_the_range() -> None:
    with pytest.raises(ValueError, match=r'\(0, 60\] deg'):
        TrifilarConfig(initial_twist_deg=75.0)


def test_exact_period_rejects_a_negative_amplitude() -> None:
    with pytest.raises(ConfigError, match='amplitude_rad'):
        exact_period(0.7, 13.7, TrifilarGeometry(), -0.1)


def test_a_repeated_release_is_integrated_once_and_is_bit_for_bit_a_new_run() -> None:
    from inertia_lab.physics.trifilar import TrifilarRun, released
    cfg = TrifilarConfig(initial_twist_deg=21.5)
    first = released(cfg)
    assert released(TrifilarConfig(initial_twist_deg=21.5)) is first
    assert released(TrifilarConfig(initial_twist_deg=20.0)) is not first
    # asked in other pieces than a fresh run is, the cached run gives the same numbers
    t = np.arange(0.0, 130.0, 0.01)
    for k in range(0, t.size, 37):
        first.evaluate(t[k:k + 37])
    fresh = TrifilarRun(cfg).evaluate(t)
    again = first.evaluate(t)
    assert np.array_equal(again.phi, fresh.phi) and np.array_equal(again.phi_dot, fresh.phi_dot)


def test_the_release_instant_alone_can_be_evaluated() -> None:
    # a node's first batch after a release may hold the release instant only (t = 0)
    from inertia_lab.physics.trifilar import TrifilarRun
    cfg = TrifilarConfig(initial_twist_deg=21.5)
    tr = TrifilarRun(cfg).evaluate([0.0])
    assert tr.phi[0] == pytest.approx(math.radians(21.5)) and tr.phi_dot[0] == 0.0
