"""The 3DM-GX1 error model: bias, noise levels, quantisation, REP-145 conventions, chunking."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.gx1 import BiasModel, Gx1Config, Gx1Model, bias_step

DEG = math.pi / 180


def _still(cfg: Gx1Config, n: int, seed: int = 0):
    model = Gx1Model(cfg, np.random.default_rng(seed))
    return model.sample(np.zeros(n), np.zeros(n), np.zeros(n))


def test_gyro_white_noise_sigma_follows_the_angle_random_walk() -> None:
    cfg = Gx1Config(bias_model='none', gyro_lsb_deg_s=0.0)
    assert cfg.gyro_sigma_rad_s == pytest.approx(3.5 * DEG / 60 * 10, rel=1e-12)
    b = _still(cfg, 200_000)
    assert np.std(b.gyro_rad_s[:, 2]) == pytest.approx(cfg.gyro_sigma_rad_s, rel=0.01)


def test_gyro_z_at_rest_reads_the_constant_bias() -> None:
    b = _still(Gx1Config(bias_model='none'), 100_000)
    assert np.mean(b.gyro_rad_s[:, 2]) == pytest.approx(0.7 * DEG, rel=0.01)
    assert abs(np.mean(b.gyro_rad_s[:, 0])) < 1e-3


def test_gyro_is_quantised_to_its_lsb() -> None:
    cfg = Gx1Config()
    g = _still(cfg, 1000).gyro_rad_s / (cfg.gyro_lsb_deg_s * DEG)
    assert np.allclose(g, np.round(g), atol=1e-6)


def test_accelerometer_reads_plus_gravity_on_z_at_rest_and_adds_vertical_acceleration() -> None:
    model = Gx1Model(Gx1Config(), np.random.default_rng(3))
    n = 50_000
    b = model.sample(np.zeros(n), np.zeros(n), np.full(n, 0.5))
    assert np.mean(b.accel_m_s2[:, 2]) == pytest.approx(9.81 + 0.5, rel=1e-3)
    assert abs(np.mean(b.accel_m_s2[:, 0])) < 1e-3


def test_orientation_is_a_unit_quaternion_of_the_true_yaw() -> None:
    model = Gx1Model(Gx1Config(), np.random.default_rng(4))
    yaw = np.linspace(-0.4, 0.4, 500)
    q = model.sample(yaw, np.zeros_like(yaw)).orientation_xyzw
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, rtol=1e-12)
    est = np.arctan2(2 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]),
                     1 - 2 * (q[:, 1] ** 2 + q[:, 2] ** 2))
    assert np.std(est - yaw) == pytest.approx(0.1 * DEG, rel=0.15)


def test_covariances_are_row_major_diagonals_of_the_noise_variances() -> None:
    cfg = Gx1Config()
    b = _still(cfg, 10)
    for cov in (b.angular_velocity_covariance, b.linear_acceleration_covariance,
                b.orientation_covariance):
        assert len(cov) == 9 and cov[1] == cov[2] == cov[3] == cov[5] == cov[6] == cov[7] == 0
    assert b.angular_velocity_covariance[8] == pytest.approx(cfg.gyro_variance, rel=1e-12)
    assert b.orientation_covariance[8] == pytest.approx((0.1 * DEG) ** 2, rel=1e-12)


def test_gauss_markov_bias_has_its_configured_steady_state_sigma() -> None:
    cfg = Gx1Config(bias_tau_s=1.0, bias_instability_deg_s=0.05)
    rng = np.random.default_rng(5)
    b, _ = bias_step(0.0, 400_000, cfg, rng)
    assert np.std(b[1000:]) == pytest.approx(0.05 * DEG, rel=0.05)


def test_bias_state_carries_across_chunks_like_one_long_call() -> None:
    cfg = Gx1Config(bias_model='random_walk')
    one, _ = bias_step(0.01, 1000, cfg, np.random.default_rng(6))
    rng = np.random.default_rng(6)
    a, s = bias_step(0.01, 400, cfg, rng)
    b, _ = bias_step(s, 600, cfg, rng)
    assert np.allclose(np.concatenate([a, b]), one, rtol=0, atol=1e-15)


def test_same_seed_gives_the_same_readings() -> None:
    a, b = _still(Gx1Config(), 100, seed=9), _still(Gx1Config(), 100, seed=9)
    assert np.array_equal(a.gyro_rad_s, b.gyro_rad_s)


@pytest.mark.parametrize('kwargs, name', [
    (dict(rate_hz=0.0), 'rate_hz'), (dict(bias_model='pink'), 'bias_model'),
    (dict(gyro_arw_deg_sqrt_h=-1.0), 'gyro_arw_deg_sqrt_h'), (dict(bias_tau_s=0.0), 'bias_tau_s'),
])
def test_invalid_sensor_config_raises_config_error(kwargs: dict, name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        Gx1Config(**kwargs)


def test_mismatched_input_lengths_are_rejected() -> None:
    with pytest.raises(ConfigError):
        Gx1Model(Gx1Config(), np.random.default_rng(0)).sample(np.zeros(3), np.zeros(4))


def test_the_same_samples_get_the_same_noise_however_they_are_batched() -> None:
    rate = np.sin(np.linspace(0.0, 20.0, 300))
    yaw = np.cos(np.linspace(0.0, 20.0, 300))
    whole = Gx1Model(Gx1Config(), np.random.default_rng(3)).sample(yaw, rate)
    split = Gx1Model(Gx1Config(), np.random.default_rng(3))
    parts = [split.sample(yaw[a:b], rate[a:b]) for a, b in ((0, 1), (1, 57), (57, 300))]
    assert np.array_equal(np.concatenate([p.gyro_rad_s for p in parts]), whole.gyro_rad_s)
    assert np.array_equal(np.concatenate([p.accel_m_s2 for p in parts]), whole.accel_m_s2)
    assert np.array_equal(np.concatenate([p.orientation_xyzw for p in parts]),
                          whole.orientation_xyzw)


def test_the_bias_model_is_held_as_its_member_and_picks_the_recursion() -> None:
    assert tuple(m.value for m in BiasModel) == ('gauss_markov', 'random_walk', 'none')
    w = np.random.default_rng(1).standard_normal(5)
    sigma, dt = 0.05 * DEG, 0.01
    a = math.exp(-dt / 300.0)
    first = {BiasModel.GAUSS_MARKOV: a * 0.01 + sigma * math.sqrt(1.0 - a * a) * w[0],
             BiasModel.RANDOM_WALK: 0.01 + sigma * math.sqrt(dt) * w[0],
             BiasModel.NONE: 0.0}
    for model in BiasModel:
        cfg = Gx1Config(bias_model=model.value)
        assert cfg.bias_model is model and Gx1Config(bias_model=model).bias_model is model
        drift, _ = bias_step(0.01, 5, cfg, w=w)
        assert drift[0] == pytest.approx(first[model], rel=1e-12)
        drawn = Gx1Model(cfg, np.random.default_rng(0)).bias_state
        assert (drawn != 0.0) == (model is BiasModel.GAUSS_MARKOV)
    with pytest.raises(ConfigError) as err:
        Gx1Config(bias_model='pink')
    assert str(err.value) == ("bias_model = 'pink' is invalid; allowed: gauss_markov, "
                              'random_walk, none')
