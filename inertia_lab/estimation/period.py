"""Oscillation period of the three-wire pendulum from the gyro-z rate, robust to sensor noise,
constant bias, bias drift and damping (Alexa et al. 2020, Eq. 33: T = t_n / n, n = 20).

Method. (1) Zero crossings of the rate with hysteresis (+-``hysteresis_rad_s``): a crossing is
armed only when the rate has been beyond the opposite threshold. (2) Each crossing time is
refined by a least-squares fit r = c0 + c1 tau + c3 tau^3 over +-``fit_half_window_s`` around it,
re-centred until the window is symmetric about the root; an odd model on a symmetric window
leaves the intercept unbiased by the sine's curvature, and the estimate reaches ~81 % of the
Fisher information of a +-T/8 window. (3) The 2n+1 crossing times of a sample are fitted by
t_k = a + b k + (-1)^k (d + e k); T = 2 b. The alternating terms absorb the constant-bias shift
(up- and down-crossings move opposite ways by b/(A w)), its growth as the amplitude decays, and
the damping's even term. (4) Per oscillation, the rate amplitude is the mean of |peak+| and
|peak-| (bias cancels), each from a fit p cos + q sin over the middle two thirds of the half-wave.

Streaming: :class:`PeriodTracker.feed` per message; :func:`estimate_period` is the same tracker
run over a recording, so both return the same numbers.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from inertia_lab.errors import ConfigError

__all__ = ['PeriodConfig', 'PeriodLive', 'PeriodSample', 'PeriodTracker', 'crb_period_std',
           'estimate_period', 'estimate_periods']


@dataclass(frozen=True)
class PeriodConfig:
    """Detector settings. ``fit_half_window_s`` should be about T/8 (0.4 s for T ~ 3.2 s)."""

    n_oscillations: int = 20
    hysteresis_rad_s: float = 0.05
    fit_half_window_s: float = 0.4
    max_gap_s: float = 0.05
    min_period_s: float = 0.5
    max_period_s: float = 20.0
    max_interval_deviation: float = 0.25

    def __post_init__(self) -> None:
        if not (isinstance(self.n_oscillations, int) and 1 <= self.n_oscillations <= 1000):
            raise ConfigError(f'n_oscillations = {self.n_oscillations!r} is invalid; '
                              'allowed: integer in [1, 1000]')
        for name in ('hysteresis_rad_s', 'fit_half_window_s', 'max_gap_s', 'min_period_s',
                     'max_interval_deviation'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f'{name} = {v!r} is invalid; allowed: > 0')
        if not (math.isfinite(self.max_period_s) and self.max_period_s > self.min_period_s):
            raise ConfigError(f'max_period_s = {self.max_period_s!r} is invalid; '
                              f'allowed: > min_period_s = {self.min_period_s}')


@dataclass(frozen=True)
class PeriodLive:
    """Running estimate after each crossing: period_s (s), oscillations counted so far,
    latest rate amplitude (rad/s, None before a full oscillation), sample index (0-based)."""

    stamp_ns: int
    period_s: float
    oscillations: float
    rate_amplitude_rad_s: float | None
    sample_index: int


@dataclass(frozen=True)
class PeriodSample:
    """A completed sample of n oscillations (Eq. 33), or an invalid one with its reason.

    Valid: period_s = t_n_s / n from the crossing-time fit, period_endpoint_s = the raw
    (t_last - t_first) / n averaged over up- and down-crossings, period_stderr_s from the fit's
    residuals, rate_amplitudes_rad_s one per oscillation (rad/s), crossing_stamps_ns the 2n+1
    refined crossings, half_wave_peaks_rad_s the 2n signed half-wave peaks (rad/s; their mean
    per oscillation is the gyro bias, for the bias-step test of
    :func:`~inertia_lab.estimation.stream_faults.peak_bias_step`). Invalid: ``valid`` False,
    ``reason`` says why, every number is None.
    """

    valid: bool
    reason: str
    sample_index: int
    n_oscillations: int
    start_ns: int | None = None
    end_ns: int | None = None
    t_n_s: float | None = None
    period_s: float | None = None
    period_endpoint_s: float | None = None
    period_stderr_s: float | None = None
    rate_amplitudes_rad_s: tuple[float, ...] = ()
    crossing_stamps_ns: tuple[int, ...] = ()
    half_wave_peaks_rad_s: tuple[float, ...] = ()

    @property
    def mean_rate_amplitude_rad_s(self) -> float | None:
        """Mean of the per-oscillation rate amplitudes (rad/s)."""
        a = self.rate_amplitudes_rad_s
        return sum(a) / len(a) if a else None


PeriodEvent = PeriodLive | PeriodSample


def crb_period_std(period_s: float, n_oscillations: int, rate_hz: float, noise_sigma: float,
                   amplitude: float) -> float:
    """Cramer-Rao bound on the std of the period (s) of a sinusoid in white noise.

    var(w) >= 12 / (eta N (N^2 - 1) dt^2), eta = A^2 / (2 sigma^2), N = n T rate samples,
    unknown amplitude and phase (Rife & Boorstyn 1974); sigma_T = T^2 / (2 pi) sigma_w.
    """
    if min(period_s, rate_hz, noise_sigma, amplitude) <= 0 or n_oscillations < 1:
        raise ConfigError('crb_period_std: every argument must be > 0')
    n = n_oscillations * period_s * rate_hz
    dt = 1.0 / rate_hz
    eta = amplitude ** 2 / (2 * noise_sigma ** 2)
    sigma_w = math.sqrt(12.0 / (eta * n * (n * n - 1) * dt * dt))
    return period_s ** 2 / (2 * math.pi) * sigma_w


def _fit_crossings(times: np.ndarray) -> tuple[float, float]:
    """Fit t_k = a + b k + (-1)^k (d + e k); return (period 2b, its standard error)."""
    k = np.arange(times.size, dtype=float)
    alt = np.where(k % 2 == 0, 1.0, -1.0)
    cols = [np.ones_like(k), k, alt, alt * (k - k.mean())] if times.size >= 6 else \
        [np.ones_like(k), k, alt] if times.size >= 4 else [np.ones_like(k), k]
    a = np.stack(cols, axis=1)
    coef, *_ = np.linalg.lstsq(a, times - times[0], rcond=None)
    dof = times.size - a.shape[1]
    if dof > 0:
        res = times - times[0] - a @ coef
        s2 = float(res @ res) / dof
        cov = s2 * np.linalg.inv(a.T @ a)
        se = 2.0 * math.sqrt(max(cov[1, 1], 0.0))
    else:
        se = math.nan
    return 2.0 * float(coef[1]), se


def _odd_cubic_fit(x: np.ndarray, r: np.ndarray) -> tuple[float, float, float]:
    """Least-squares (c0, c1, c3) of r = c0 + c1 x + c3 x^3, x the window's times scaled to
    [-1, 1], by the normal equations (Cramer's rule): well conditioned on such a window, and
    several times cheaper than an SVD per refinement step."""
    x2 = x * x
    x3 = x2 * x
    n, s1, s2, s3 = float(x.size), float(x.sum()), float(x2.sum()), float(x3.sum())
    s4, s6 = float(x2 @ x2), float(x3 @ x3)
    b0, b1, b3 = float(r.sum()), float(x @ r), float(x3 @ r)
    # [[n, s1, s3], [s1, s2, s4], [s3, s4, s6]] (c0, c1, c3) = (b0, b1, b3)
    m00, m01, m02 = s2 * s6 - s4 * s4, s1 * s6 - s4 * s3, s1 * s4 - s2 * s3
    det = n * m00 - s1 * m01 + s3 * m02
    c0 = (b0 * m00 - s1 * (b1 * s6 - s4 * b3) + s3 * (b1 * s4 - s2 * b3)) / det
    c1 = (n * (b1 * s6 - s4 * b3) - b0 * m01 + s3 * (s1 * b3 - b1 * s3)) / det
    c3 = (n * (s2 * b3 - b1 * s4) - s1 * (s1 * b3 - b1 * s3) + b0 * m02) / det
    return c0, c1, c3


class PeriodTracker:
    """Stream consumer: ``feed(stamp_ns, rate_rad_s)`` -> list of events (often empty).

    Emits :class:`PeriodLive` after each refined crossing (from the second on), and a
    :class:`PeriodSample` when 2n+1 crossings (n oscillations) are in; the next sample starts at
    that last crossing. A NaN/inf rate, a gap > ``max_gap_s`` or a stamp that does not increase
    emits one invalid PeriodSample with the reason and restarts detection from the next sample.
    """

    def __init__(self, config: PeriodConfig | None = None) -> None:
        self.config = config or PeriodConfig()
        self.sample_index = 0
        self.reset()

    def reset(self) -> None:
        """Forget all data (e.g. at a new release); the sample counter keeps counting."""
        self._ref_ns: int | None = None
        self._last_ns: int | None = None
        self._t: list[float] = []
        self._r: list[float] = []
        self._sign = 0
        self._rough: float | None = None      # last sign change of the armed direction
        self._pending: list[tuple[float, int]] = []   # (rough time, direction)
        self._cross: list[float] = []          # refined crossings of the current sample
        self._dirs: list[int] = []
        self._amps: list[float] = []           # |peak| per half-wave of the current sample
        self._peaks: list[float] = []          # the same peaks, signed
        self._bad = False

    # ------------------------------------------------------------------ stream input
    def feed(self, stamp_ns: int, rate_rad_s: float) -> list[PeriodEvent]:
        """Consume one gyro-z sample (stamp in ns, rate in rad/s)."""
        reason = None
        if not math.isfinite(rate_rad_s):
            reason = f'non-finite rate {rate_rad_s!r} at stamp {stamp_ns} ns'
        elif self._last_ns is not None and stamp_ns <= self._last_ns:
            reason = f'stamp {stamp_ns} ns does not increase (previous {self._last_ns} ns)'
        elif self._last_ns is not None and \
                (stamp_ns - self._last_ns) * 1e-9 > self.config.max_gap_s:
            gap = (stamp_ns - self._last_ns) * 1e-9
            reason = f'gap of {gap:.3f} s in the stream (max_gap_s = {self.config.max_gap_s} s)'
        if reason is not None:
            return self._invalidate(reason, stamp_ns, rate_rad_s)
        self._bad = False
        if self._ref_ns is None:
            self._ref_ns = stamp_ns
        self._last_ns = stamp_ns
        t = (stamp_ns - self._ref_ns) * 1e-9
        self._t.append(t)
        self._r.append(rate_rad_s)
        self._detect(t, rate_rad_s)
        events: list[PeriodEvent] = []
        w = self.config.fit_half_window_s
        while self._pending and t >= self._pending[0][0] + w:
            events.extend(self._refine(*self._pending.pop(0)))
        self._prune()
        return events

    def feed_many(self, stamps_ns: Sequence[int] | np.ndarray,
                  rates_rad_s: ArrayLike) -> list[PeriodEvent]:
        """Feed a chunk; returns the events of all its samples in order."""
        out: list[PeriodEvent] = []
        for s, r in zip(np.asarray(stamps_ns, dtype=np.int64).tolist(),
                        np.asarray(rates_rad_s, dtype=float).tolist()):
            out.extend(self.feed(int(s), float(r)))
        return out

    # ------------------------------------------------------------------ internals
    def _invalidate(self, reason: str, stamp_ns: int, rate: float) -> list[PeriodEvent]:
        was_bad = self._bad
        n_done = len(self._cross)
        self.reset()
        self._bad = True
        if math.isfinite(rate):    # a gap or time jump: this sample starts the fresh stream
            self._bad = False
            self._ref_ns = self._last_ns = stamp_ns
            self._t, self._r = [0.0], [rate]
        if was_bad:
            return []
        idx = self.sample_index
        self.sample_index += 1
        return [PeriodSample(False, f'{reason}; sample abandoned after {n_done} crossings',
                             idx, self.config.n_oscillations)]

    def _detect(self, t: float, r: float) -> None:
        h = self.config.hysteresis_rad_s
        if len(self._t) >= 2 and (self._r[-2] <= 0.0) != (r <= 0.0):
            self._rough = t
        if r > h and self._sign <= 0:
            if self._sign < 0 and self._rough is not None:
                self._pending.append((self._rough, +1))
            self._sign = +1
        elif r < -h and self._sign >= 0:
            if self._sign > 0 and self._rough is not None:
                self._pending.append((self._rough, -1))
            self._sign = -1

    def _window(self, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
        i0 = bisect.bisect_left(self._t, lo)
        i1 = bisect.bisect_right(self._t, hi)
        return np.asarray(self._t[i0:i1]), np.asarray(self._r[i0:i1])

    def _refine(self, rough: float, direction: int) -> list[PeriodEvent]:
        w = self.config.fit_half_window_s
        tc = rough
        for _ in range(10):
            tt, rr = self._window(tc - w, tc + w)
            if tt.size < 8:
                return []
            c0, c1, c3 = _odd_cubic_fit((tt - tc) / w, rr)
            if c1 * direction <= 0:
                return []
            root = -c0 / c1
            for _n in range(3):    # Newton on the cubic, from the linear root
                root -= (c0 + c1 * root + c3 * root ** 3) / (c1 + 3 * c3 * root ** 2)
            if not abs(root) < 1.0:
                return []
            tc += root * w
            if abs(root * w) < 1e-7:
                break
        return self._add_crossing(tc, direction)

    def _half_wave_peak(self, t0: float, t1: float) -> float | None:
        half = t1 - t0
        mid = 0.5 * (t0 + t1)
        tt, rr = self._window(mid - half / 3, mid + half / 3)
        if tt.size < 5:
            return None
        ph = math.pi * (tt - mid) / half
        a = np.stack([np.cos(ph), np.sin(ph)], axis=1)
        p, q = np.linalg.lstsq(a, rr, rcond=None)[0]
        return float(math.copysign(math.hypot(p, q), p))

    def _add_crossing(self, tc: float, direction: int) -> list[PeriodEvent]:
        cfg = self.config
        if self._cross and direction == self._dirs[-1]:
            # same direction twice: a crossing was lost; restart the sample here
            self._cross, self._dirs, self._amps, self._peaks = [], [], [], []
        if self._cross:
            peak = self._half_wave_peak(self._cross[-1], tc)
            self._amps.append(abs(peak) if peak is not None else math.nan)
            self._peaks.append(peak if peak is not None else math.nan)
        self._cross.append(tc)
        self._dirs.append(direction)
        k = len(self._cross)
        if k < 2:
            return []
        period, _ = _fit_crossings(np.asarray(self._cross)) if k >= 3 else \
            (2.0 * (self._cross[1] - self._cross[0]), math.nan)
        amp = None
        if len(self._amps) >= 2 and math.isfinite(self._amps[-1] + self._amps[-2]):
            amp = 0.5 * (self._amps[-1] + self._amps[-2])
        events: list[PeriodEvent] = [PeriodLive(self._ns(tc), period, (k - 1) / 2.0, amp,
                                                self.sample_index)]
        if k == 2 * cfg.n_oscillations + 1:
            events.append(self._complete())
        return events

    def _complete(self) -> PeriodSample:
        cfg, n = self.config, self.config.n_oscillations
        times = np.asarray(self._cross)
        idx = self.sample_index
        self.sample_index += 1
        last, last_dir = self._cross[-1], self._dirs[-1]
        amps = np.asarray(self._amps)
        peaks = tuple(self._peaks)
        self._cross, self._dirs, self._amps, self._peaks = [last], [last_dir], [], []
        intervals = np.diff(times)
        med = float(np.median(intervals))
        reason = ''
        if not (cfg.min_period_s <= 2 * med <= cfg.max_period_s):
            reason = (f'period {2 * med:.4g} s outside [{cfg.min_period_s}, '
                      f'{cfg.max_period_s}] s')
        elif np.any(np.abs(intervals / med - 1) > cfg.max_interval_deviation):
            reason = 'irregular crossings (a crossing was missed or spurious)'
        elif not np.all(np.isfinite(amps)):
            reason = 'a half-wave peak could not be fitted'
        if reason:
            return PeriodSample(False, reason, idx, n)
        period, se = _fit_crossings(times)
        endpoint = 0.5 * ((times[-1] - times[0]) + (times[-2] - times[1]) * n / (n - 1)) / n \
            if n > 1 else (times[-1] - times[0]) / n
        osc = tuple(float(0.5 * (amps[2 * j] + amps[2 * j + 1])) for j in range(n))
        return PeriodSample(True, '', idx, n, self._ns(times[0]), self._ns(times[-1]),
                            n * period, period, float(endpoint), se, osc,
                            tuple(self._ns(x) for x in times), peaks)

    def _ns(self, t: float) -> int:
        return int(self._ref_ns or 0) + int(round(t * 1e9))

    def _prune(self) -> None:
        if len(self._t) < 4000:
            return
        keep_from = self._t[-1] - 3 * self.config.fit_half_window_s - self.config.max_period_s
        if self._cross:
            keep_from = min(keep_from, self._cross[-1] - 2 * self.config.fit_half_window_s)
        i = bisect.bisect_left(self._t, keep_from)
        if i > 0:
            del self._t[:i], self._r[:i]


def estimate_periods(stamps_ns: Sequence[int] | np.ndarray, rates_rad_s: ArrayLike,
                     config: PeriodConfig | None = None) -> list[PeriodSample]:
    """Every sample (valid or not) a :class:`PeriodTracker` finds in a recording."""
    tracker = PeriodTracker(config)
    return [e for e in tracker.feed_many(stamps_ns, rates_rad_s) if isinstance(e, PeriodSample)]


def estimate_period(stamps_ns: Sequence[int] | np.ndarray, rates_rad_s: ArrayLike,
                    config: PeriodConfig | None = None) -> PeriodSample:
    """The first sample of n oscillations in a recording, or an invalid result with reason."""
    cfg = config or PeriodConfig()
    tracker = PeriodTracker(cfg)
    events = tracker.feed_many(stamps_ns, rates_rad_s)
    for e in events:
        if isinstance(e, PeriodSample):
            return e
    live = [e for e in events if isinstance(e, PeriodLive)]
    done = live[-1].oscillations if live else 0.0
    return PeriodSample(False, f'too few oscillations: {done:g} of {cfg.n_oscillations} '
                        'in the data', 0, cfg.n_oscillations)
