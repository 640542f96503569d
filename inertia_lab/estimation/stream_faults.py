"""Sensor faults seen from the signal alone. Pure: no rclpy, no simulator.

Encoder stream (used by :class:`~inertia_lab.estimation.drop.DropEstimator`):

* :class:`CountStepTest` -- a *count jump* (or a freeze at speed): the count increment of a
  sample departs from the previous increment by more than ``jump_counts`` (+ 5 % of it). A
  sprocket's speed changes by ``eps dt`` per sample -- at 100 Hz and |eps| < 10 rad/s² less
  than a hundredth of a count per sample -- so only a counter fault makes such a step.
  The plain difference, the one scaled by the ratio of the two intervals and the one scaled by
  that ratio rounded (a lost or reordered sample between) must all exceed the limit, so that
  neither an irregular sampling clock (counts follow the true intervals) nor jittered stamps
  (counts follow the nominal ones) raise it.
* :class:`FrozenCountTest` -- *stuck counts* at low speed: the count has not advanced for
  ``stuck_factor`` times the interval between its last two advances (in the direction of the
  run). While the weight falls the sprocket accelerates, so those intervals can only shrink;
  in the run-down the caller adds the physical bound (a stop needs ``v^2 / (2 a_max)`` of
  travel).
* :class:`IntervalScatter` -- *stamp jitter*: the scatter of the sample intervals about their
  running median, ``1.4826 median |dt - median| / median`` (a normal's standard deviation from
  the median absolute deviation), relative to the interval.

Gaps (dropouts), duplicated and out-of-order stamps are screened by
:class:`~inertia_lab.estimation.segmentation.SampleScreen` already.

IMU stream (used by :class:`~inertia_lab.estimation.pendulum_session.PendulumSession`):

* :class:`FlatTopDetector` -- *saturation*: a run of identical readings above the motion
  threshold that is at the known gyro range, or at exactly the level of an earlier flat run
  of the swing (a clipped wave is flat at the same +-level every half-wave; a decaying real
  peak never repeats a value), or longer than ``long_run`` samples.
* :func:`peak_bias_step` -- a *bias step* in a swing: per oscillation, the mean of the signed
  half-wave peaks is the gyro bias (the wave cancels); a step in that sequence, fitted beside
  a straight line (drift), beyond ``k`` standard errors and ``min_step_rad_s``.
* :class:`RestBiasMonitor` -- a bias step at rest: the means of consecutive blocks of rest
  readings differ by more than ``k`` standard errors and ``min_step_rad_s``.
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Sequence

import numpy as np

__all__ = ['CountStepTest', 'FlatTopDetector', 'FrozenCountTest', 'IntervalScatter',
           'RestBiasMonitor', 'peak_bias_step']


class CountStepTest:
    """Per-sample count-increment test. ``update`` returns the departure (counts) of a step
    beyond the limit, else 0; :attr:`increment` is the last sample's increment (counts)."""

    __slots__ = ('_limit', '_prev_ns', '_prev_count', '_prev_d', '_prev_dt', 'increment',
                 'interval')

    def __init__(self, jump_counts: float) -> None:
        self._limit = float(jump_counts)
        self.reset()

    def reset(self) -> None:
        """Forget the history (after a gap, a fault or a new timeline)."""
        self._prev_ns: int | None = None
        self._prev_count = 0
        self._prev_d = 0
        self._prev_dt = 0
        self.increment = 0
        self.interval = 0

    @property
    def last_ns(self) -> int | None:
        """Stamp of the last sample fed (ns), None after a reset."""
        return self._prev_ns

    @property
    def last_count(self) -> int:
        """Count of the last sample fed."""
        return self._prev_count

    def update(self, stamp_ns: int, count: int) -> float:
        """Feed an accepted sample (stamp ns, count); return the step's departure or 0."""
        prev = self._prev_ns
        self._prev_ns = stamp_ns
        if prev is None:
            self._prev_count = count
            self.interval = 0
            return 0
        dt = stamp_ns - prev
        self.interval = dt
        d = count - self._prev_count
        self._prev_count = count
        self.increment = d
        pd, pdt = self._prev_d, self._prev_dt
        self._prev_d, self._prev_dt = d, dt
        if pdt <= 0 or dt <= 0:
            return 0
        r = d - pd
        lim = self._limit + 0.05 * (pd if pd >= 0 else -pd)
        if -lim <= r <= lim:
            return 0
        ratio = dt / pdt
        rs = d - pd * ratio
        if -lim <= rs <= lim:
            return 0
        rk = d - pd * round(ratio)              # a whole number of nominal intervals
        if -lim <= rk <= lim:
            return 0
        self._prev_dt = 0                      # the next sample is not compared with this one
        return r


class FrozenCountTest:
    """Advances of the count in the run's direction (records) and how long it has not advanced.

    ``start`` at the release; ``update`` returns the time (ns) since the last advance when it
    exceeds ``stuck_factor`` times the interval between the last two advances (else 0).
    :attr:`speed_rad_s` is the speed over that last interval.
    """

    __slots__ = ('_factor', '_q', '_rec', '_rec_ns', '_rec_int', 'speed_rad_s')

    def __init__(self, stuck_factor: float, resolution_rad: float) -> None:
        self._factor = float(stuck_factor)
        self._q = float(resolution_rad)
        self.start(0, 0)

    def start(self, stamp_ns: int, count_dir: int) -> None:
        """A run starts at ``count_dir`` (count times the run's direction) at ``stamp_ns``."""
        self._rec = count_dir
        self._rec_ns = stamp_ns
        self._rec_int = 0
        self.speed_rad_s = 0.0

    def update(self, stamp_ns: int, count_dir: int) -> int:
        """Feed a sample of the run; return the frozen time (ns) if suspicious, else 0."""
        if count_dir > self._rec:
            interval = stamp_ns - self._rec_ns
            if interval > 0:
                self.speed_rad_s = (count_dir - self._rec) * self._q / (interval * 1e-9)
                self._rec_int = interval
            self._rec = count_dir
            self._rec_ns = stamp_ns
            return 0
        tau = stamp_ns - self._rec_ns
        if self._rec_int and tau > self._factor * self._rec_int:
            return tau
        return 0


class IntervalScatter:
    """Relative scatter of sample intervals about the running median (dimensionless):
    1.4826 median |dt - median| / median, robust to the odd long interval a lost or reordered
    message leaves (those are not jitter)."""

    __slots__ = ('_dev', '_med')

    def __init__(self) -> None:
        self._dev: array[int] = array('q')
        self._med: array[int] = array('q')

    def reset(self) -> None:
        """Start a new accumulation (a new run)."""
        del self._dev[:]
        del self._med[:]

    def add(self, dt_ns: int, median_ns: int) -> None:
        """One accepted interval (ns) and the running median interval (ns; 0 = not known)."""
        if median_ns > 0 and dt_ns > 0:
            self._dev.append(abs(dt_ns - median_ns))
            self._med.append(median_ns)

    @property
    def n(self) -> int:
        """Intervals accumulated."""
        return len(self._dev)

    @property
    def relative(self) -> float:
        """Robust standard deviation of the intervals over their median (NaN if none)."""
        if not self._dev:
            return math.nan
        return 1.4826 * float(np.median(self._dev)) / float(np.median(self._med))


class FlatTopDetector:
    """Saturation of a gyro axis: runs of identical readings (see the module docstring).

    ``update`` per sample returns the (start_ns, end_ns, |level| rad/s, samples) runs judged
    saturated by this sample (a run is judged when it ends); :meth:`close` judges a run still
    going on.
    """

    def __init__(self, threshold_rad_s: float, range_rad_s: float, min_run: int = 3,
                 long_run: int = 8) -> None:
        self._thr = float(threshold_rad_s)
        self._range = float(range_rad_s)
        self._min = int(min_run)
        self._long = int(long_run)
        self.reset()

    def reset(self) -> None:
        """A new swing: forget the runs seen."""
        self._value = math.nan
        self._start_ns = 0
        self._last_ns = 0
        self._len = 0
        self._levels: dict[float, tuple[int, int, int]] = {}   # |level| -> first run
        self._reported: set[float] = set()

    def update(self, stamp_ns: int, rate: float) -> list[tuple[int, int, float, int]]:
        """Feed one reading (ns, rad/s)."""
        if rate == self._value:
            self._len += 1
            self._last_ns = stamp_ns
            return []
        out = self.close()
        self._value = rate
        self._start_ns = self._last_ns = stamp_ns
        self._len = 1
        return out

    def close(self) -> list[tuple[int, int, float, int]]:
        """Judge the run in progress (it ends here)."""
        n, value = self._len, self._value
        self._len = 0
        self._value = math.nan
        if n < self._min or not abs(value) > self._thr:
            return []
        level = abs(value)
        run = (self._start_ns, self._last_ns, n)
        out: list[tuple[int, int, float, int]] = []
        first = self._levels.get(level)
        if first is None:
            self._levels[level] = run
        if level >= self._range * (1.0 - 1e-9) or n >= self._long or first is not None:
            if first is not None and level not in self._reported:
                out.append((first[0], first[1], level, first[2]))
            self._reported.add(level)
            out.append((run[0], run[1], level, n))
        return out


def peak_bias_step(peaks: Sequence[float], min_step_rad_s: float,
                   k: float = 6.0) -> tuple[float, float, int] | None:
    """A step in the gyro bias within one sample, from its signed half-wave peaks (rad/s).

    b_j = (p_2j + p_2j+1) / 2 per oscillation j (the bias: the wave's +A and -A cancel, the
    decay leaves a smooth trend); for every split 2 <= m <= n - 2 fit b_j = c0 + c1 j + s [j >= m]
    with the noise of b from its first differences (1.4826 MAD / sqrt(2)); returns
    (step s rad/s, its t = s / se, m) of the most significant split if |t| > ``k`` and
    |s| > ``min_step_rad_s``, else None.
    """
    p = np.asarray(peaks, dtype=float)
    n = p.size // 2
    if n < 6 or not np.all(np.isfinite(p[:2 * n])):
        return None
    b = 0.5 * (p[0:2 * n:2] + p[1:2 * n:2])
    diffs = np.diff(b)
    sigma = 1.4826 * float(np.median(np.abs(diffs - np.median(diffs)))) / math.sqrt(2.0)
    sigma = max(sigma, 1e-12)
    j = np.arange(n, dtype=float)
    best: tuple[float, float, int] | None = None
    for m in range(2, n - 1):
        x = np.stack([np.ones(n), j, (j >= m).astype(float)], axis=1)
        xtx_inv = np.linalg.inv(x.T @ x)
        coef = xtx_inv @ (x.T @ b)
        se = sigma * math.sqrt(float(xtx_inv[2, 2]))
        t = float(coef[2]) / se
        if best is None or abs(t) > abs(best[1]):
            best = (float(coef[2]), t, m)
    if best is not None and abs(best[1]) > k and abs(best[0]) > min_step_rad_s:
        return best
    return None


class RestBiasMonitor:
    """Means of consecutive ``block_s`` blocks of rest readings; ``update`` returns the step
    (rad/s) when one block's mean differs from the previous block's by more than ``k``
    standard errors (each block's own scatter) and ``min_step_rad_s``, else None.
    :meth:`pause` (the platform swings) drops the block in progress but keeps the last whole
    one, so the first block after a swing is compared with the last one before it. The block
    after a detection is not compared (a step inside a block shows in two comparisons)."""

    def __init__(self, min_step_rad_s: float, block_s: float = 1.0, k: float = 6.0) -> None:
        self._min = float(min_step_rad_s)
        self._block_ns = int(block_s * 1e9)
        self._k = float(k)
        self.reset()

    def reset(self) -> None:
        """Forget the blocks (the platform moved, or a gap)."""
        self._start: int | None = None
        self._n = 0
        self._s = 0.0
        self._ss = 0.0
        self._prev: tuple[float, float] | None = None    # (mean, variance of the mean)
        self._settle = False

    def pause(self) -> None:
        """Drop the block in progress (the readings stop being rest readings)."""
        self._start, self._n, self._s, self._ss = None, 0, 0.0, 0.0

    def update(self, stamp_ns: int, rate: float) -> float | None:
        """Feed one finite rest reading (ns, rad/s)."""
        if self._start is None:
            self._start = stamp_ns
        self._n += 1
        self._s += rate
        self._ss += rate * rate
        if stamp_ns - self._start < self._block_ns or self._n < 10:
            return None
        n = self._n
        mean = self._s / n
        var = max(self._ss / n - mean * mean, 0.0) * n / (n - 1)
        block = (mean, var / n)
        self._start, self._n, self._s, self._ss = None, 0, 0.0, 0.0
        prev, self._prev = self._prev, block
        if prev is None or self._settle:
            self._settle = False
            return None
        step = block[0] - prev[0]
        se = math.sqrt(block[1] + prev[1])
        if abs(step) > self._min and abs(step) > self._k * se:
            self._settle = True
            return step
        return None
