"""The sensor-fault injection model (inertia_lab.instruments.faults): what each fault does to
the stream an instrument produces, deterministic for a seed, and nothing when it is off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.faults import (GX1_GYRO_RANGE_RAD_S, EncoderFaultInjector,
                                            EncoderFaults, ImuFaultInjector, ImuFaults)
from inertia_lab.instruments.rs38 import EncoderConfig, RS38Encoder

T0 = 1_000_000_000_000
DT = 10_000_000
Q = EncoderConfig().resolution_rad


def encoder_stream(faults: EncoderFaults, n: int = 1000, chunk: int = 7, seed: int = 0,
                   release_k: int = 100) -> tuple[list, EncoderFaultInjector, np.ndarray]:
    """A sprocket turning at 2 rad/s from sample ``release_k`` on, through the RS-38."""
    enc = RS38Encoder(EncoderConfig(), np.random.default_rng(seed))
    inj = EncoderFaultInjector(faults, np.random.default_rng(seed + 1), Q)
    stamps = T0 + np.arange(n, dtype=np.int64) * DT
    release = T0 + release_k * DT
    theta = np.clip((stamps - release) * 1e-9, 0, None) * 2.0
    out = []
    for i in range(0, n, chunk):
        st = stamps[i:i + chunk]
        origin = release if st[0] >= release else None
        out += inj.deliver(enc.sample(st, inj.angles(st, theta[i:i + chunk], origin)), origin)
    return out + inj.flush(), inj, stamps


def test_no_fault_changes_nothing() -> None:
    sent, inj, stamps = encoder_stream(EncoderFaults())
    assert [s.stamp_ns for s in sent] == stamps.tolist()
    assert EncoderFaults().active == () and sum(inj.injected.values()) == 0
    assert ImuFaults().active == ()


def test_a_dropout_withholds_the_messages_of_its_window_after_each_release() -> None:
    sent, inj, _ = encoder_stream(EncoderFaults(dropout_at_s=1.0, dropout_s=0.5))
    stamps = np.array([s.stamp_ns for s in sent])
    missing = sorted(set(T0 + np.arange(1000) * DT) - set(stamps.tolist()))
    assert missing[0] == T0 + 200 * DT and missing[-1] == T0 + 249 * DT and len(missing) == 50
    assert inj.injected['dropout'] == 50


def test_stuck_counts_hold_the_count_and_resume_at_the_true_count() -> None:
    sent, inj, _ = encoder_stream(EncoderFaults(stuck_at_s=1.0, stuck_s=0.5))
    ref, _, _ = encoder_stream(EncoderFaults())
    counts = [s.count for s in sent]
    assert len(set(counts[200:250])) == 1 and counts[200] == ref[200].count
    assert counts[250] == ref[250].count and counts[199] == ref[199].count
    assert sent[201].velocity_rad_s == 0.0 and sent[250].velocity_rad_s > 10.0   # catch-up
    assert inj.injected['stuck_counts'] == 50


def test_a_count_jump_adds_its_counts_once_per_release_and_keeps_them() -> None:
    sent, inj, _ = encoder_stream(EncoderFaults(jump_at_s=1.0, jump_counts=-40))
    ref, _, _ = encoder_stream(EncoderFaults())
    diff = [a.count - b.count for a, b in zip(sent, ref)]
    assert diff[:200] == [0] * 200 and set(diff[200:]) == {-40}
    assert inj.injected['count_jump'] == 1


def test_stamp_jitter_moves_only_the_stamps_with_the_set_spread_and_is_seeded() -> None:
    sent, inj, stamps = encoder_stream(EncoderFaults(stamp_jitter_s=1e-3), n=5000)
    again, _, _ = encoder_stream(EncoderFaults(stamp_jitter_s=1e-3), n=5000)
    ref, _, _ = encoder_stream(EncoderFaults(), n=5000)
    err = np.array([s.stamp_ns for s in sent]) - stamps
    assert np.std(err) * 1e-9 == pytest.approx(1e-3, rel=0.05)
    assert [s.count for s in sent] == [s.count for s in ref]
    assert sent == again                                      # deterministic for a seed


def test_swaps_and_duplicates_at_given_indices() -> None:
    sent, inj, stamps = encoder_stream(EncoderFaults(swap_indices=(10, 500),
                                                     duplicate_indices=(20,)))
    order = [(s.stamp_ns - T0) // DT for s in sent]
    assert order[9:13] == [9, 11, 10, 12] and order[19:23] == [19, 20, 20, 21]
    assert len(sent) == 1001 and inj.injected['out_of_order'] == 2
    assert inj.injected['duplicate'] == 1


def test_swap_and_duplicate_probabilities() -> None:
    sent, inj, _ = encoder_stream(EncoderFaults(swap_probability=0.1,
                                                duplicate_probability=0.05), n=10_000)
    assert inj.injected['out_of_order'] == pytest.approx(900, rel=0.2)
    assert inj.injected['duplicate'] == pytest.approx(500, rel=0.2)
    assert len(sent) == 10_000 + inj.injected['duplicate']


@pytest.mark.parametrize(('kw', 'name'), [({'dropout_s': -1.0}, 'fault_dropout_s'),
                                          ({'stamp_jitter_s': 0.5}, 'fault_stamp_jitter_s'),
                                          ({'swap_probability': 0.9}, 'fault_swap_probability'),
                                          ({'jump_counts': 1.5}, 'fault_jump_counts')])
def test_invalid_encoder_faults_are_refused_by_name(kw, name) -> None:
    with pytest.raises(ConfigError, match=name):
        EncoderFaults(**kw)


# -- IMU ---------------------------------------------------------------------------------------
def imu(faults: ImuFaults, n: int = 1000, chunk: int = 13,
        release_k: int = 100) -> tuple[np.ndarray, np.ndarray, ImuFaultInjector]:
    inj = ImuFaultInjector(faults)
    stamps = T0 + np.arange(n, dtype=np.int64) * DT
    gyro = np.zeros((n, 3))
    gyro[:, 2] = 0.8 * np.sin(np.arange(n) * 0.02) + 0.01
    gyro[:, 0] = 0.01
    release = T0 + release_k * DT
    keeps, outs = [], []
    for i in range(0, n, chunk):
        origin = release if stamps[i] >= release else None
        keep, g = inj.apply(stamps[i:i + chunk], gyro[i:i + chunk], origin)
        keeps.append(keep)
        outs.append(g)
    return np.concatenate(keeps), np.concatenate(outs), inj


def test_the_default_saturation_is_the_sensor_range_and_touches_nothing() -> None:
    assert GX1_GYRO_RANGE_RAD_S == pytest.approx(math.radians(300.0))
    keep, g, inj = imu(ImuFaults())
    assert keep.all() and np.allclose(g[:, 2], 0.8 * np.sin(np.arange(1000) * 0.02) + 0.01)


def test_saturation_clips_every_axis_at_the_set_level() -> None:
    _, g, inj = imu(ImuFaults(saturation_rad_s=0.5))
    assert g.max() == 0.5 and g.min() == -0.5
    assert inj.injected['saturation'] == int((np.abs(0.8 * np.sin(np.arange(1000) * 0.02)
                                                     + 0.01) > 0.5).sum())


def test_a_bias_step_holds_from_its_instant_after_the_release() -> None:
    _, g, inj = imu(ImuFaults(bias_step_at_s=2.0, bias_step_rad_s=0.03))
    ref = 0.8 * np.sin(np.arange(1000) * 0.02) + 0.01
    assert np.allclose(g[:300, 2], ref[:300]) and np.allclose(g[300:, 2], ref[300:] + 0.03)
    assert np.all(g[:, 0] == 0.01) and inj.injected['bias_step'] == 700


def test_nan_samples_and_a_dropout() -> None:
    keep, g, inj = imu(ImuFaults(nan_at_s=1.0, nan_samples=3, dropout_at_s=4.0, dropout_s=0.2))
    assert np.isnan(g[200:203]).all() and not np.isnan(g[203:]).any()
    assert not np.isnan(g[:200]).any()
    assert (~keep).sum() == 20 and not keep[500:520].any()
    assert inj.injected['nan'] == 3 and inj.injected['dropout'] == 20


@pytest.mark.parametrize(('kw', 'name'), [({'saturation_rad_s': 0.0},
                                           'fault_gyro_saturation_rad_s'),
                                          ({'bias_step_rad_s': 9.0}, 'fault_bias_step_rad_s'),
                                          ({'nan_samples': -1}, 'fault_nan_samples')])
def test_invalid_imu_faults_are_refused_by_name(kw, name) -> None:
    with pytest.raises(ConfigError, match=name):
        ImuFaults(**kw)
