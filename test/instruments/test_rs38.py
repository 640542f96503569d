"""RS-38 quadrature counting, quantisation and velocity from counts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.rs38 import EncoderConfig, RS38Encoder, count_resolution_rad


def test_resolution_is_a_quarter_line_in_quadrature() -> None:
    assert count_resolution_rad(1024) == pytest.approx(2 * math.pi / 4096)


def test_counts_quantise_the_angle_downwards() -> None:
    enc = RS38Encoder(EncoderConfig(pulses_per_rev=1), np.random.default_rng(0))
    q = math.pi / 2
    counts = enc.counts(np.array([0.0, 0.99 * q, q, 2.5 * q, -0.1]))
    assert counts.tolist() == [0, 0, 1, 2, -1]


def test_position_and_velocity_come_from_counts_over_the_interval() -> None:
    cfg = EncoderConfig(pulses_per_rev=1024, rate_hz=100.0)
    enc = RS38Encoder(cfg, np.random.default_rng(0))
    stamps = np.arange(5, dtype=np.int64) * cfg.period_ns
    angle = 1.0 * stamps * 1e-9  # 1 rad/s
    samples = enc.sample(stamps, angle)
    q = cfg.resolution_rad
    for sample, true in zip(samples, angle):
        assert sample.position_rad == pytest.approx(sample.count * q)
        assert 0 <= true - sample.position_rad < q
    for prev, cur in zip(samples, samples[1:]):
        dt = (cur.stamp_ns - prev.stamp_ns) * 1e-9
        assert cur.velocity_rad_s == pytest.approx((cur.count - prev.count) * q / dt)
        assert abs(cur.velocity_rad_s - 1.0) <= q / dt + 1e-12


def test_counter_state_carries_across_calls() -> None:
    cfg = EncoderConfig(pulses_per_rev=1024, rate_hz=100.0)
    enc = RS38Encoder(cfg, np.random.default_rng(0))
    enc.sample(np.array([0], dtype=np.int64), np.array([0.0]))
    second = enc.sample(np.array([cfg.period_ns], dtype=np.int64), np.array([0.1]))
    assert second[0].velocity_rad_s == pytest.approx(
        second[0].count * cfg.resolution_rad / 0.01)


def test_jitter_moves_the_sampling_instants_with_the_configured_spread() -> None:
    cfg = EncoderConfig(rate_hz=100.0, jitter_s=1e-4)
    enc = RS38Encoder(cfg, np.random.default_rng(1))
    nominal = np.arange(20_000, dtype=np.int64) * cfg.period_ns
    offsets = (enc.sampling_instants_ns(nominal) - nominal) * 1e-9
    assert np.std(offsets) == pytest.approx(1e-4, rel=0.05)


@pytest.mark.parametrize(('kwargs', 'name'), [({'pulses_per_rev': 0}, 'pulses_per_rev'),
                                              ({'rate_hz': 0.0}, 'rate_hz'),
                                              ({'jitter_s': -1.0}, 'jitter_s')])
def test_invalid_encoder_settings_are_named(kwargs: dict[str, float], name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        EncoderConfig(**kwargs)  # type: ignore[arg-type]
