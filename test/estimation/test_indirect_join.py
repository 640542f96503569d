"""IndirectDeltaJoin: stamped signals lined up, evaluated in stamp order (Eq. 15)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.indirect_delta import IndirectDeltaConfig, indirect_delta
from inertia_lab.estimation.indirect_join import LAG_NS, STALE_NS, IndirectDeltaJoin

MS = 1_000_000
PERIOD = 20 * MS                                # 50 Hz
M_A = 40000.0


def series(n: int = 200, seed: int = 4) -> tuple[list[int], np.ndarray, np.ndarray,
                                                 np.ndarray]:
    rng = np.random.default_rng(seed)
    stamps = [10_000 * MS + k * PERIOD for k in range(n)]
    a = 0.8 + 0.1 * rng.standard_normal(n)
    a[60:70] = 0.01                             # low acceleration: masked
    r = 2000.0 + 50.0 * rng.standard_normal(n)
    f_t = r + a * M_A * 1.7
    return stamps, f_t, r, a


def test_a_whole_start_added_then_flushed_equals_the_batch_eq15_with_the_shift_mask() -> None:
    stamps, f_t, r, a = series()
    join = IndirectDeltaJoin(0.05, 0.2, max_pending=None)
    join.set_mass(M_A)
    join.add_transmission(stamps[0] - 5 * MS, 'I', False)
    join.add_transmission(stamps[100], 'N', True)            # a shift
    join.add_transmission(stamps[110], 'II', False)
    for k in reversed(range(len(stamps))):                  # any order of arrival
        for slot, sig in enumerate((f_t, r, a)):
            join.add_signal(slot, stamps[k], sig[k])
    points = join.drain(flush=True)
    assert [p.stamp_ns for p in points] == stamps
    shifting = [100 <= k < 110 for k in range(len(stamps))]
    gears = ['I'] * 100 + ['N'] * 10 + ['II'] * 90
    t = np.asarray(stamps, dtype=float) * 1e-9
    delta, reasons, spans = indirect_delta(t, f_t, r, a, IndirectDeltaConfig(M_A, 0.05, 0.2),
                                           shifting, gears)
    got = np.array([math.nan if p.point.delta is None else p.point.delta for p in points])
    assert np.array_equal(got, delta, equal_nan=True)               # bit for bit
    assert [p.point.reason for p in points] == reasons
    assert join.estimator is not None and join.estimator.spans() == spans
    assert {s.reason for s in spans} == {'low_acceleration', 'shift'}
    assert [p.gear for p in points] == gears
    assert join.last == (stamps[-1], delta[-1])


def test_live_a_sample_waits_for_one_lag_later_and_nothing_before_the_mass() -> None:
    stamps, f_t, r, a = series(60)
    join = IndirectDeltaJoin()
    out = []
    for k in range(40):
        for slot, sig in enumerate((f_t, r, a)):
            join.add_signal(slot, stamps[k], sig[k])
        out += join.drain()
    assert out == []                                        # no M_a yet
    assert join.set_mass(M_A) and not join.set_mass(1.0)   # the first mass counts
    out = join.drain()
    lag = LAG_NS // PERIOD
    assert [p.stamp_ns for p in out] == stamps[:40 - lag]
    assert [p.stamp_ns for p in join.drain(flush=True)] == stamps[40 - lag:40]


def test_an_incomplete_sample_holds_the_later_ones_back_until_it_is_stale() -> None:
    stamps = [k * PERIOD + 1 for k in range(700)]
    join = IndirectDeltaJoin()
    join.set_mass(M_A)
    join.add_signal(0, stamps[0], 3000.0)                   # F_t only: R and a lost
    first_out = None
    for ns in stamps[1:]:
        for slot, value in enumerate((3000.0, 100.0, 0.5)):
            join.add_signal(slot, ns, value)
        out = join.drain()
        if out and first_out is None:
            first_out = (ns, out)
    assert first_out is not None
    latest, out = first_out
    assert latest - stamps[0] >= STALE_NS                   # held back until then
    assert latest - PERIOD - stamps[0] < STALE_NS
    assert join.incomplete == 1 and out[0].stamp_ns == stamps[1]


def test_a_bad_mass_is_refused_and_the_join_keeps_waiting() -> None:
    join = IndirectDeltaJoin()
    with pytest.raises(ConfigError, match='vehicle_mass_kg'):
        join.set_mass(-1.0)
    assert join.estimator is None and join.set_mass(M_A)


def test_live_pending_samples_are_bounded() -> None:
    join = IndirectDeltaJoin(max_pending=10)
    for k in range(50):
        join.add_signal(0, k * PERIOD, 1.0)                  # never complete
    join.set_mass(M_A)
    join.drain(flush=True)
    assert join.incomplete == 10
