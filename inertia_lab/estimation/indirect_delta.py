"""Indirect δ(t) from the simulated starting process (Alexa et al. 2020, Section 4, Eq. 15,
Figures 11-12) and the starting performance (t_d, s_d). Pure: no rclpy.

δ(t) = (F_t(t) − R_prsaα(t)) / (a(t) · M_a), from the published traction force, total
resistance, acceleration and the vehicle mass only. Eq. 15 is ill-conditioned where a → 0
(at rest, at the end of the start as the vehicle nears its top speed, and during a gear shift,
where the acceleration also changes sign); there, and during the shift itself - when F_t, the
steady-state force through a locked clutch, does not describe a slipping one - no δ is given:
the moment is *masked* and reported as a span (start, end, reason) instead.

Mask reasons: ``low_acceleration`` (|a| < ``min_abs_accel_m_s2``), ``shift`` (a shift or the
lock-up engagement in progress, or gear N, and ``shift_guard_s`` after it), ``not_finite``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from inertia_lab.errors import ConfigError

__all__ = ['DeltaPoint', 'IndirectDeltaConfig', 'IndirectDeltaEstimator', 'MaskedSpan',
           'StartingPerformance', 'indirect_delta', 'starting_performance', 'MASK_REASONS']

MASK_REASONS = ('low_acceleration', 'shift', 'not_finite')

#: Samples, one per instant: a sequence of floats or a float array.
_Series = Sequence[float] | np.ndarray


@dataclass(frozen=True)
class IndirectDeltaConfig:
    """M_a (kg, > 0); |a| below ``min_abs_accel_m_s2`` (m/s², > 0) is masked; ``shift_guard_s``
    (s, >= 0) more after each shift."""

    mass_kg: float
    min_abs_accel_m_s2: float = 0.05
    shift_guard_s: float = 0.2

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ConfigError(f"parameter 'vehicle_mass_kg' = {self.mass_kg!r} kg must be > 0")
        if not (math.isfinite(self.min_abs_accel_m_s2) and self.min_abs_accel_m_s2 > 0):
            raise ConfigError(f"parameter 'min_abs_accel_m_s2' = {self.min_abs_accel_m_s2!r} "
                              'must be > 0')
        if not (math.isfinite(self.shift_guard_s) and self.shift_guard_s >= 0):
            raise ConfigError(f"parameter 'shift_guard_s' = {self.shift_guard_s!r} must be >= 0")


@dataclass(frozen=True)
class DeltaPoint:
    """δ at one instant, or ``delta=None`` and the reason it is masked."""

    t_s: float
    delta: float | None
    reason: str = ''


@dataclass(frozen=True)
class MaskedSpan:
    """A masked interval [start_s, end_s] (sample instants) and why; ``samples`` in it."""

    start_s: float
    end_s: float
    reason: str
    samples: int


class IndirectDeltaEstimator:
    """Streaming Eq. 15: feed samples in time order with :meth:`update`."""

    def __init__(self, config: IndirectDeltaConfig) -> None:
        self.config = config
        self._shift_end: float | None = None
        self._in_shift = False
        self._open: list[Any] | None = None     # [start, end, reason, samples]
        self._spans: list[MaskedSpan] = []
        self.valid = 0
        self.masked = 0

    def update(self, t_s: float, traction_force_n: float, resistance_n: float,
               acceleration_m_s2: float, shifting: bool = False,
               gear: str | None = None) -> DeltaPoint:
        """δ at ``t_s`` (Eq. 15) or the reason it is masked."""
        shift_now = bool(shifting) or gear == 'N'
        if shift_now:
            self._in_shift = True
        elif self._in_shift:
            self._in_shift = False
            self._shift_end = t_s
        reason = ''
        if not all(math.isfinite(x) for x in (traction_force_n, resistance_n,
                                              acceleration_m_s2)):
            reason = 'not_finite'
        elif shift_now or (self._shift_end is not None
                           and t_s - self._shift_end < self.config.shift_guard_s):
            reason = 'shift'
        elif abs(acceleration_m_s2) < self.config.min_abs_accel_m_s2:
            reason = 'low_acceleration'
        if reason:
            self.masked += 1
            if self._open is not None and self._open[2] == reason:
                self._open[1] = t_s
                self._open[3] += 1
            else:
                self._close()
                self._open = [t_s, t_s, reason, 1]
            return DeltaPoint(t_s, None, reason)
        self._close()
        self.valid += 1
        delta = (traction_force_n - resistance_n) / (acceleration_m_s2 * self.config.mass_kg)
        return DeltaPoint(t_s, float(delta))

    def _close(self) -> None:
        if self._open is not None:
            self._spans.append(MaskedSpan(*self._open))
            self._open = None

    def spans(self) -> list[MaskedSpan]:
        """Every masked span so far, the open one included."""
        out = list(self._spans)
        if self._open is not None:
            out.append(MaskedSpan(*self._open))
        return out


def indirect_delta(t_s: _Series, traction_force_n: _Series, resistance_n: _Series,
                   acceleration_m_s2: _Series, config: IndirectDeltaConfig,
                   shifting: Sequence[bool] | None = None,
                   gears: Sequence[str | None] | None = None,
                   ) -> tuple[np.ndarray, list[str], list[MaskedSpan]]:
    """Batch Eq. 15: (δ with NaN where masked, reason per sample ('' = valid), spans)."""
    est = IndirectDeltaEstimator(config)
    n = len(t_s)
    sh = list(shifting) if shifting is not None else [False] * n
    gs = list(gears) if gears is not None else [None] * n
    delta = np.full(n, np.nan)
    reasons: list[str] = []
    for k in range(n):
        p = est.update(float(t_s[k]), float(traction_force_n[k]), float(resistance_n[k]),
                       float(acceleration_m_s2[k]), sh[k], gs[k])
        if p.delta is not None:
            delta[k] = p.delta
        reasons.append(p.reason)
    return delta, reasons, est.spans()


@dataclass(frozen=True)
class StartingPerformance:
    """t_d (s) and s_d (m) to ``target_speed_m_s`` (None if not reached), shift instants
    (t, from, to) - the instant the new gear is engaged, 'N' in between - peak values."""

    target_speed_m_s: float
    t_d_s: float | None
    s_d_m: float | None
    shifts: list[tuple[float, str, str]]
    max_speed_m_s: float
    max_acceleration_m_s2: float


def starting_performance(t_s: _Series, v_m_s: _Series, distance_m: _Series,
                         target_speed_m_s: float, gears: Sequence[str] | None = None,
                         acceleration_m_s2: _Series | None = None,
                         ) -> StartingPerformance:
    """Start time and distance to ``target_speed_m_s`` (linear interpolation of the first
    crossing), measured from the first sample; gear changes from ``gears``."""
    if not (math.isfinite(target_speed_m_s) and target_speed_m_s > 0):
        raise ConfigError(f"target speed {target_speed_m_s!r} m/s must be > 0")
    t = np.asarray(t_s, dtype=float)
    v = np.asarray(v_m_s, dtype=float)
    x = np.asarray(distance_m, dtype=float)
    if not (t.size == v.size == x.size) or t.size < 2:
        raise ConfigError('starting_performance needs >= 2 samples of equal length')
    t_d = s_d = None
    idx = np.nonzero(v >= target_speed_m_s)[0]
    if idx.size:
        k = int(idx[0])
        if k == 0:
            t_d, s_d = 0.0, 0.0
        else:
            w = (target_speed_m_s - v[k - 1]) / (v[k] - v[k - 1])
            t_d = float(t[k - 1] + w * (t[k] - t[k - 1]) - t[0])
            s_d = float(x[k - 1] + w * (x[k] - x[k - 1]) - x[0])
    shifts: list[tuple[float, str, str]] = []
    if gears is not None:
        last_driving = None
        for tk, g in zip(t.tolist(), gears):
            if g == 'N':
                continue
            if last_driving is not None and g != last_driving:
                shifts.append((tk, last_driving, g))
            last_driving = g
    a_max = float(np.max(acceleration_m_s2)) if acceleration_m_s2 is not None else float(
        np.max(np.gradient(v, t)))
    return StartingPerformance(float(target_speed_m_s), t_d, s_d, shifts, float(v.max()), a_max)
