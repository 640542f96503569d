"""Period detection on noisy, biased, drifting, damped gyro signals (Alexa et al. 2020, Eq. 33)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.estimation import period as period_module
from inertia_lab.estimation.period import (PeriodConfig, PeriodLive, PeriodSample,
                                           PeriodTracker, crb_period_std, estimate_period,
                                           estimate_periods)

FS = 100.0
T_TRUE = 3.2


def _signal(seed: int, *, period: float = T_TRUE, amp: float = 0.3, sigma: float = 0.01,
            bias: float = 0.012, drift: float = 0.0, decay_s: float = math.inf,
            duration: float = 70.0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / FS)
    r = (amp * np.exp(-t / decay_s) * np.sin(2 * np.pi * t / period + rng.uniform(0, 2 * np.pi))
         + bias + drift * t + sigma * rng.standard_normal(t.size))
    return np.round(t * 1e9).astype(np.int64) + 1_700_000_000_000_000_000, r


def test_period_of_a_noisy_biased_sine_is_within_0_05_percent() -> None:
    ns, r = _signal(1)
    s = estimate_period(ns, r)
    assert s.valid and s.n_oscillations == 20
    assert s.period_s == pytest.approx(T_TRUE, rel=5e-4)
    assert s.t_n_s == pytest.approx(20 * s.period_s, rel=1e-12)


def test_period_of_a_damped_drifting_biased_sine_is_within_0_05_percent() -> None:
    ns, r = _signal(2, amp=0.8, decay_s=150.0, drift=2e-5)
    s = estimate_period(ns, r)
    assert s.valid
    assert s.period_s == pytest.approx(T_TRUE, rel=5e-4)
    assert s.period_endpoint_s == pytest.approx(T_TRUE, rel=5e-4)


def test_rate_amplitudes_cancel_the_bias_and_follow_the_decay() -> None:
    ns, r = _signal(3, amp=0.8, decay_s=150.0, bias=0.05)
    s = estimate_period(ns, r)
    t_mid = (np.asarray(s.crossing_stamps_ns[:-1:2]) - ns[0]) * 1e-9 + T_TRUE / 2
    assert len(s.rate_amplitudes_rad_s) == 20
    assert np.allclose(s.rate_amplitudes_rad_s, 0.8 * np.exp(-t_mid / 150.0), rtol=0.01)


def test_period_scatter_over_seeds_is_near_the_cramer_rao_bound() -> None:
    errs = [estimate_period(*_signal(100 + k, bias=0.0)).period_s - T_TRUE for k in range(25)]
    crb = crb_period_std(T_TRUE, 20, FS, 0.01, 0.3)
    assert abs(np.mean(errs)) < 3 * crb
    assert np.std(errs) < 2.0 * crb


def test_cramer_rao_bound_is_52_microseconds_for_the_reference_case() -> None:
    assert crb_period_std(3.2, 20, 100.0, 0.01, 0.3) == pytest.approx(52e-6, rel=0.01)


def test_stream_and_batch_give_the_same_numbers() -> None:
    ns, r = _signal(4)
    tracker = PeriodTracker()
    events = []
    for chunk in np.array_split(np.arange(ns.size), 37):
        events.extend(tracker.feed_many(ns[chunk], r[chunk]))
    live = [e for e in events if isinstance(e, PeriodLive)]
    samples = [e for e in events if isinstance(e, PeriodSample)]
    assert samples[0] == estimate_period(ns, r)
    assert live and live[-1].period_s == pytest.approx(T_TRUE, rel=2e-3)
    assert live[0].stamp_ns < samples[0].end_ns


def test_a_long_record_yields_consecutive_samples() -> None:
    ns, r = _signal(5, duration=140.0)
    samples = estimate_periods(ns, r)
    assert len(samples) == 2 and all(s.valid for s in samples)
    assert samples[1].start_ns == samples[0].end_ns
    assert [s.sample_index for s in samples] == [0, 1]


def test_too_few_oscillations_give_an_invalid_result_with_reason() -> None:
    ns, r = _signal(6, duration=30.0)
    s = estimate_period(ns, r)
    assert not s.valid and 'too few oscillations' in s.reason
    assert s.period_s is None and s.t_n_s is None


def test_a_nan_in_the_stream_invalidates_the_sample_with_reason() -> None:
    ns, r = _signal(7)
    r[2000] = math.nan
    r[2001] = math.nan
    samples = estimate_periods(ns, r)
    assert not samples[0].valid and 'non-finite' in samples[0].reason
    assert samples[0].period_s is None
    assert len([s for s in samples if not s.valid]) == 1


def test_a_gap_in_the_stream_invalidates_the_sample_with_reason() -> None:
    ns, r = _signal(8)
    keep = np.ones(ns.size, bool)
    keep[3000:3050] = False
    samples = estimate_periods(ns[keep], r[keep])
    assert not samples[0].valid and 'gap' in samples[0].reason and samples[0].period_s is None


def test_a_stamp_going_backwards_invalidates_the_sample() -> None:
    tracker = PeriodTracker()
    tracker.feed(2_000_000_000, 0.0)
    events = tracker.feed(1_000_000_000, 0.0)
    assert isinstance(events[0], PeriodSample) and 'does not increase' in events[0].reason


def test_pure_noise_gives_no_valid_period() -> None:
    rng = np.random.default_rng(9)
    ns = np.arange(7000, dtype=np.int64) * 10_000_000
    s = estimate_period(ns, 0.01 * rng.standard_normal(ns.size))
    assert not s.valid and s.period_s is None


@pytest.mark.parametrize('kwargs, name', [
    (dict(n_oscillations=0), 'n_oscillations'), (dict(hysteresis_rad_s=0.0), 'hysteresis'),
    (dict(max_period_s=0.1), 'max_period_s'),
])
def test_invalid_detector_config_raises_config_error(kwargs: dict, name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        PeriodConfig(**kwargs)


def test_the_crossing_fit_is_the_least_squares_odd_cubic() -> None:
    rng = np.random.default_rng(5)
    for size in (8, 41, 80):
        x = np.sort(rng.uniform(-1.0, 1.0, size))
        r = 0.02 + 1.7 * x - 0.4 * x ** 3 + rng.normal(0.0, 1e-3, size)
        design = np.stack([np.ones_like(x), x, x ** 3], axis=1)
        np.testing.assert_allclose(period_module._odd_cubic_fit(x, r),
                                   np.linalg.lstsq(design, r, rcond=None)[0], atol=1e-12)
