"""RS-38 systematic errors: eccentricity (once and twice per revolution), per-edge line error
of the code disc and acquisition clock drift; all 0 is the ideal encoder, bit for bit."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.rs38 import (LINE_ERROR_CLIP_COUNTS, EncoderConfig, RS38Encoder,
                                          line_edge_errors)
from inertia_lab.params import resolve
from inertia_lab.params.nodes import NODE_SPECS, encoder_from
from inertia_lab.physics.rig import Drop, GearLoad
from inertia_lab.physics.rig_runs import RigRuns, RunAccount

S = 1_000_000_000
ZERO: dict[str, Any] = {
    'eccentricity_counts': 0.0, 'eccentricity_phase_rad': 0.0, 'eccentricity2_counts': 0.0,
    'eccentricity2_phase_rad': 0.0, 'line_error_counts': 0.0, 'line_error_seed': 7,
    'clock_drift_ppm': 0.0}


def _encoder(**kwargs: Any) -> RS38Encoder:
    return RS38Encoder(EncoderConfig(**kwargs), np.random.default_rng(0))


def _ramp(q: float) -> np.ndarray:
    """Angles over several revolutions, both signs, with exact multiples of q among them."""
    rng = np.random.default_rng(3)
    return np.concatenate([np.linspace(-20.0, 60.0, 200_001), np.arange(-5000, 5000) * q,
                           rng.uniform(-100.0, 100.0, 50_000)])


def test_zero_imperfections_count_exactly_as_the_ideal_encoder() -> None:
    ideal, zero = _encoder(), _encoder(**ZERO)
    q = ideal.config.resolution_rad
    angle = _ramp(q)
    expected = np.floor(angle / q + 1e-9).astype(np.int64)   # the counting before the errors
    assert np.array_equal(ideal.counts(angle), expected)
    assert np.array_equal(zero.counts(angle), expected)
    assert zero.edge_errors is None
    stamps = np.arange(len(angle), dtype=np.int64) * 10_000_000 + 5 * S
    assert zero.true_instants_ns(stamps) is stamps
    assert ideal.sample(stamps, angle) == zero.sample(stamps, angle)


def test_zero_imperfections_leave_the_rig_and_the_jitter_bit_for_bit() -> None:
    def batches(**kwargs: Any) -> list[Any]:
        cfg = EncoderConfig(1024, 100.0, 1e-4, **kwargs)
        rig = RigRuns({'IV': GearLoad(840.0, 450.0, 15.0)},
                      RS38Encoder(cfg, np.random.default_rng(5)), None, 600.0, 10)
        rig.gear = 'IV'
        out = [rig.due(S)]
        trajectory = rig.prepare_release(lambda: Drop(600.0, 0.2689, 5.0))
        assert not isinstance(trajectory, str)
        rig.release(trajectory, 2 * S)
        for now in range(3, 40):
            out.append(rig.due(now * S))
            assert out[-1] is not None
            rig.advance(int(out[-1].stamps_ns[-1]))
        return out

    ideal, zero = batches(), batches(**ZERO)
    for a, b in zip(ideal, zero):
        assert a is not None and b is not None
        assert np.array_equal(a.stamps_ns, b.stamps_ns)
        assert np.array_equal(a.angle_rad, b.angle_rad)
        assert a.samples == b.samples
    # line error draws from a generator of its own: the jittered instants stay the same
    lined = batches(line_error_counts=0.1)
    assert all(np.array_equal(a.stamps_ns, b.stamps_ns) for a, b in zip(ideal, lined)
               if a is not None and b is not None)


@pytest.mark.parametrize(('e', 'phi'), [(0.7, 0.3), (5.0, -math.pi), (63.9, math.pi / 2)])
def test_once_per_revolution_eccentricity_counts_the_displaced_angle(e: float, phi: float) -> None:
    enc = _encoder(eccentricity_counts=e, eccentricity_phase_rad=phi)
    q = enc.config.resolution_rad
    theta = _ramp(q)
    expected = np.floor((theta + e * q * np.sin(theta + phi)) / q + 1e-9).astype(np.int64)
    assert np.array_equal(enc.counts(theta), expected)
    error = enc.counts(theta) - np.floor(theta / q + 1e-9)
    assert error.max() == pytest.approx(math.floor(e) + 1, abs=1)
    assert np.all(np.abs(error) <= math.ceil(e) + 1)


def test_twice_per_revolution_eccentricity_counts_the_displaced_angle() -> None:
    e2, phi2 = 2.5, -1.1
    enc = _encoder(eccentricity2_counts=e2, eccentricity2_phase_rad=phi2)
    q = enc.config.resolution_rad
    theta = _ramp(q)
    expected = np.floor((theta + e2 * q * np.sin(2 * theta + phi2)) / q + 1e-9).astype(np.int64)
    assert np.array_equal(enc.counts(theta), expected)
    both = _encoder(eccentricity_counts=1.5, eccentricity_phase_rad=0.4,
                    eccentricity2_counts=e2, eccentricity2_phase_rad=phi2)
    measured = theta + 1.5 * q * np.sin(theta + 0.4) + e2 * q * np.sin(2 * theta + phi2)
    assert np.array_equal(both.counts(theta), np.floor(measured / q + 1e-9).astype(np.int64))


def test_the_edge_table_has_the_configured_spread_its_own_seed_and_a_clip() -> None:
    sigma = 0.1
    enc = _encoder(line_error_counts=sigma, line_error_seed=11)
    delta = enc.edge_errors
    assert delta is not None and delta.shape == (4 * 1024,)
    assert np.std(delta) == pytest.approx(sigma, rel=0.05)
    assert abs(np.mean(delta)) < 4 * sigma / math.sqrt(delta.size)
    assert np.array_equal(delta, line_edge_errors(1024, sigma, 11))
    assert not np.array_equal(delta, line_edge_errors(1024, sigma, 12))
    assert np.abs(line_edge_errors(256, 10.0, 0)).max() == LINE_ERROR_CLIP_COUNTS


def test_line_error_moves_each_edge_by_its_delta_and_repeats_every_revolution() -> None:
    enc = _encoder(pulses_per_rev=64, line_error_counts=0.15, line_error_seed=2)
    delta = enc.edge_errors
    assert delta is not None
    q, n = enc.config.resolution_rad, 4 * 64
    # the count changes exactly at the shifted edges (k + δ_{k mod N})·q, on either sign
    ks = np.arange(-3 * n, 3 * n)
    edges = ks + delta[np.mod(ks, n)]
    assert np.array_equal(enc.counts((edges - 1e-6) * q), ks - 1)
    assert np.array_equal(enc.counts((edges + 1e-6) * q), ks)
    theta = _ramp(q)
    error = enc.counts(theta) - np.floor(theta / q + 1e-9).astype(np.int64)
    assert set(np.unique(error).tolist()) == {-1, 0, 1}
    for revolutions in (1, 3, -2):
        shifted = enc.counts(theta + revolutions * 2 * math.pi) - revolutions * n
        assert np.array_equal(shifted, enc.counts(theta))


def test_clock_drift_takes_each_sample_at_the_drifted_instant() -> None:
    d = 400.0
    enc = _encoder(clock_drift_ppm=d)
    t0 = 7 * S + 123
    first = enc.true_instants_ns(np.array([t0, t0 + S], dtype=np.int64))
    assert first.tolist() == [t0, t0 + round(S / (1 + d * 1e-6))]
    stamps = t0 + np.arange(1, 100_000, dtype=np.int64) * 10_000_000
    true = enc.true_instants_ns(stamps)
    assert enc.first_stamp_ns == t0
    assert np.all(np.abs(true - (t0 + (stamps - t0) / (1 + d * 1e-6))) <= 0.5)
    assert true[-1] < stamps[-1]


def test_the_rig_samples_the_true_angle_at_the_drifted_instant_and_stamps_the_clock() -> None:
    d = -250.0
    cfg = EncoderConfig(1024, 100.0, clock_drift_ppm=d, eccentricity_counts=0.5,
                        line_error_counts=0.05)
    rig = RigRuns({'I': GearLoad(7841.0, 1200.0, 60.0)},
                  RS38Encoder(cfg, np.random.default_rng(0)), None, 600.0, 10)
    rig.gear = 'I'
    assert rig.due(S) is not None                 # the first sample: t0 = 1 s
    trajectory = rig.prepare_release(lambda: Drop(600.0, 0.2689, 5.0))
    assert not isinstance(trajectory, str)
    _, outputs = rig.release(trajectory, 2 * S)
    account = next(o for o in outputs if isinstance(o, RunAccount))
    assert account.values['clock_drift_ppm'] == d and account.values['eccentricity_counts'] == 0.5
    assert account.values['line_error_counts'] == 0.05
    for key in ('eccentricity_phase_rad', 'eccentricity2_counts', 'eccentricity2_phase_rad'):
        assert account.values[key] == 0.0
    batch = rig.due(30 * S)
    assert batch is not None
    assert np.array_equal(batch.stamps_ns, batch.ks * cfg.period_ns)
    assert [s.stamp_ns for s in batch.samples] == batch.stamps_ns.tolist()
    true_ns = S + np.round((batch.stamps_ns - S) / (1 + d * 1e-6)).astype(np.int64)
    theta, _, _ = trajectory.state((true_ns - 2 * S) * 1e-9)
    assert np.array_equal(batch.angle_rad, theta)
    enc = RS38Encoder(cfg, np.random.default_rng(0))
    assert [s.count for s in batch.samples] == enc.counts(theta).tolist()


@pytest.mark.parametrize(('kwargs', 'name'), [
    ({'eccentricity_counts': -0.1}, 'eccentricity_counts'),
    ({'eccentricity_counts': 64.0}, 'eccentricity_counts'),
    ({'eccentricity_counts': float('nan')}, 'eccentricity_counts'),
    ({'eccentricity_phase_rad': 3.2}, 'eccentricity_phase_rad'),
    ({'eccentricity2_counts': 100.0}, 'eccentricity2_counts'),
    ({'eccentricity2_phase_rad': -3.2}, 'eccentricity2_phase_rad'),
    ({'line_error_counts': 0.16}, 'line_error_counts'),
    ({'line_error_counts': -0.01}, 'line_error_counts'),
    ({'line_error_seed': -1}, 'line_error_seed'),
    ({'line_error_seed': 1.5}, 'line_error_seed'),
    ({'clock_drift_ppm': 1000.5}, 'clock_drift_ppm'),
    ({'clock_drift_ppm': -2000.0}, 'clock_drift_ppm'),
])
def test_invalid_imperfections_are_named_with_their_range(kwargs: dict[str, Any],
                                                          name: str) -> None:
    with pytest.raises(ConfigError, match=f'`{name}` must be .*in '):
        EncoderConfig(**kwargs)


def test_the_limits_themselves_are_allowed() -> None:
    EncoderConfig(eccentricity_counts=63.99, eccentricity_phase_rad=math.pi,
                  eccentricity2_counts=0.0, eccentricity2_phase_rad=-math.pi,
                  line_error_counts=0.15, clock_drift_ppm=-1000.0)


@pytest.mark.parametrize(('name', 'value', 'shown'), [
    ('eccentricity_counts', 64.0, r'64\.0 counts is outside the allowed range \[0, 64\)'),
    ('eccentricity_phase_rad', 4.0, r'4\.0 rad is outside the allowed range \[-3\.14159'),
    ('eccentricity2_counts', -1.0, r'-1\.0 counts is outside'),
    ('eccentricity2_phase_rad', -4.0, r'-4\.0 rad is outside'),
    ('line_error_counts', 0.2, r'0\.2 counts is outside the allowed range \[0, 0\.15\]'),
    ('line_error_seed', -3, r'-3 is outside the allowed range \[0, inf\)'),
    ('clock_drift_ppm', 1e4, r'10000\.0 ppm is outside the allowed range \[-1000, 1000\]'),
])
def test_a_node_parameter_outside_its_range_is_refused(name: str, value: float,
                                                       shown: str) -> None:
    with pytest.raises(ConfigError, match=f"'{name}' = {shown}"):
        resolve(NODE_SPECS['rs38_encoder'], {name: value}, node='rs38_encoder')


def test_the_node_parameters_make_the_encoder_config() -> None:
    values = {'eccentricity_counts': 0.8, 'eccentricity_phase_rad': -0.5,
              'eccentricity2_counts': 0.2, 'eccentricity2_phase_rad': 1.0,
              'line_error_counts': 0.03, 'line_error_seed': 4, 'clock_drift_ppm': 30.0}
    cfg = encoder_from(resolve(NODE_SPECS['rs38_encoder'], values, node='rs38_encoder'))
    assert {k: getattr(cfg, k) for k in values} == values
    default = encoder_from(resolve(NODE_SPECS['rs38_encoder'], {}, node='rs38_encoder'))
    assert default == EncoderConfig()
