"""Signal-level pieces of the drop segmentation: input screening, rest tracking, landing kink.

These are the building blocks :class:`inertia_lab.estimation.drop.DropEstimator` uses to cut a
gravitational-method run (Alexa et al. 2020, Section 5.1.2) into release, fall, landing,
run-down, tail and stop from the encoder signal alone. All per-sample work is plain Python;
numpy is used only by :func:`locate_kink`, once per run.
"""

from __future__ import annotations

import math
from bisect import bisect_left, insort
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

_isfinite = math.isfinite

__all__ = ['REJECT_REASONS', 'QuietTracker', 'RejectCounts', 'SampleScreen', 'locate_kink']

#: Reasons a sample is rejected (never fitted), in the order they are checked.
REJECT_REASONS: tuple[str, ...] = ('non_finite', 'duplicate_stamp', 'non_monotonic_stamp', 'gap')


@dataclass(frozen=True)
class RejectCounts:
    """Rejected samples per reason (counts).

    ``non_finite``: position or velocity NaN/inf; ``duplicate_stamp``: stamp equal to the last
    accepted one; ``non_monotonic_stamp``: stamp before it; ``gap``: interval to the last
    accepted sample larger than ``gap_factor`` times the median interval (the sample after the
    gap is excluded -- its differenced velocity spans the gap -- but restarts the timeline).
    """

    non_finite: int = 0
    duplicate_stamp: int = 0
    non_monotonic_stamp: int = 0
    gap: int = 0

    @property
    def total(self) -> int:
        """Sum over every reason."""
        return self.non_finite + self.duplicate_stamp + self.non_monotonic_stamp + self.gap

    def minus(self, other: RejectCounts) -> RejectCounts:
        """Counts since ``other`` was taken (per reason)."""
        return RejectCounts(*(getattr(self, r) - getattr(other, r) for r in REJECT_REASONS))


class SampleScreen:
    """Screens ``(stamp_ns, position, velocity)`` samples; counts the rejects per reason.

    :param gap_factor: an interval above ``gap_factor`` times the running median interval (of
        the last 31 accepted intervals, once 5 are known) is a gap.
    """

    def __init__(self, gap_factor: float) -> None:
        self._gap_factor = gap_factor
        self._counts = dict.fromkeys(REJECT_REASONS, 0)
        self._last_ns: int | None = None
        self._intervals: deque[int] = deque(maxlen=31)
        self._sorted: list[int] = []          # the same intervals, sorted (for the median)
        self._median_ns = 0
        self.accepted = 0

    @property
    def median_interval_ns(self) -> int:
        """Median accepted sample interval, ns (0 while fewer than 5 are known)."""
        return self._median_ns

    @property
    def counts(self) -> RejectCounts:
        """Rejected samples so far, per reason."""
        return RejectCounts(**self._counts)

    def restart(self) -> None:
        """A new timeline (time jumped back, the stream restarted): the next sample is accepted
        at any stamp and the median interval is learnt again; the counts go on."""
        self._last_ns = None
        self._intervals.clear()
        self._sorted.clear()
        self._median_ns = 0

    def screen(self, stamp_ns: int, position: float, velocity: float) -> str | None:
        """Return ``None`` for a good sample, else the reject reason (and count it)."""
        reason = None
        if not (_isfinite(position) and _isfinite(velocity)):
            reason = 'non_finite'
        elif self._last_ns is not None:
            dt = stamp_ns - self._last_ns
            if dt == 0:
                reason = 'duplicate_stamp'
            elif dt < 0:
                reason = 'non_monotonic_stamp'
            elif self._median_ns and dt > self._gap_factor * self._median_ns:
                reason = 'gap'
                self._last_ns = stamp_ns
            else:
                # running median of the last 31 intervals, kept sorted incrementally (the
                # usual case, a regular rate, replaces an interval by an equal one: no work)
                intervals = self._intervals
                ordered = self._sorted
                if len(intervals) == 31:
                    old = intervals[0]
                    intervals.append(dt)
                    if old != dt:
                        del ordered[bisect_left(ordered, old)]
                        insort(ordered, dt)
                        self._median_ns = ordered[15]
                else:
                    intervals.append(dt)
                    insort(ordered, dt)
                    n = len(ordered)
                    if n >= 5:
                        self._median_ns = ordered[n // 2]
        if reason is not None:
            self._counts[reason] += 1
            return reason
        self._last_ns = stamp_ns
        self.accepted += 1
        return None


class QuietTracker:
    """Tracks how long the encoder count has stayed within a band of ``band`` counts.

    ``update`` returns the quiet duration in ns; :attr:`since_ns` is the stamp of the first
    sample of the current quiet stretch (the last time the count left the band).
    """

    __slots__ = ('_band', '_lo', '_hi', 'since_ns')

    def __init__(self, band_counts: int) -> None:
        self._band = band_counts
        self._lo: int | None = None
        self._hi = 0
        self.since_ns = 0

    def reset(self) -> None:
        """Start a new quiet stretch at the next sample."""
        self._lo = None

    def update(self, stamp_ns: int, count: int) -> int:
        """Feed a count; return the quiet duration, ns."""
        lo = self._lo
        if lo is None:
            self._lo = self._hi = count
            self.since_ns = stamp_ns
            return 0
        hi = self._hi
        if count < lo:
            lo = count
        elif count > hi:
            hi = count
        if hi - lo > self._band:
            self._lo = self._hi = count
            self.since_ns = stamp_ns
            return 0
        self._lo = lo
        self._hi = hi
        return stamp_ns - self.since_ns


def locate_kink(t_s: Sequence[float], theta: Sequence[float],
                min_side: int = 5) -> tuple[int, float]:
    """Index of the landing in a window of position samples (a kink in the velocity).

    Fits ``theta = a + b u + c u^2 + d max(0, u - u_j)^2`` by least squares for every candidate
    sample ``j`` (at least ``min_side`` samples on each side) and returns the ``j`` with the
    smallest residual sum of squares: the velocity is continuous at landing but its slope
    jumps from eps1 to eps2 (Alexa et al. 2020, Eq. 20-21). Returns ``(j, omega_j)``, with
    ``omega_j`` the fitted velocity at the kink ([theta]/s, the local landing speed), or
    ``(-1, nan)`` if the window is too short.
    """
    n = len(t_s)
    if n < 2 * min_side + 4:
        return -1, math.nan
    u = np.asarray(t_s, dtype=float)
    u = u - u[0]
    scale = u[-1] if u[-1] > 0 else 1.0
    u = u / scale
    y = np.asarray(theta, dtype=float)
    y = y - y[0]
    base = np.column_stack([np.ones(n), u, u * u])
    if _LSTSQ is not None:
        try:
            return _locate_kink_batched(u, y, base, scale, n, min_side)
        except (FloatingPointError, ValueError, TypeError, np.linalg.LinAlgError):
            pass                              # the one-by-one loop below (raises as it did)
    best, best_j, best_w = math.inf, -1, math.nan
    for j in range(min_side, n - min_side):
        k = np.clip(u - u[j], 0.0, None)
        x = np.column_stack([base, k * k])
        coef, *_ = np.linalg.lstsq(x, y, rcond=None)
        r = y - x @ coef
        sse = float(r @ r)
        if sse < best:
            best, best_j = sse, j
            best_w = float(coef[1] + 2.0 * coef[2] * u[j]) / scale
    return best_j, best_w


# numpy's lstsq is a gufunc over stacks of matrices: the candidates of locate_kink are solved
# _KINK_BATCH at a time by the very LAPACK call np.linalg.lstsq makes for each (same inputs,
# same rcond, same routine: the same coefficients), without its per-call Python overhead.
_LSTSQ: np.ufunc | None
try:
    from numpy.linalg import _umath_linalg
    _LSTSQ = _umath_linalg.lstsq
except (ImportError, AttributeError):    # pragma: no cover - other numpy layouts
    _LSTSQ = None
_KINK_BATCH = 64


def _locate_kink_batched(u: np.ndarray, y: np.ndarray, base: np.ndarray, scale: float,
                         n: int, min_side: int) -> tuple[int, float]:
    lstsq = cast(np.ufunc, _LSTSQ)                   # not None: the caller checks
    rcond = np.finfo(np.float64).eps * max(n, 4)     # np.linalg.lstsq's default rcond
    yb = y[:, np.newaxis]
    best, best_j, best_w = math.inf, -1, math.nan
    end = n - min_side
    for j0 in range(min_side, end, _KINK_BATCH):
        j1 = min(j0 + _KINK_BATCH, end)
        m = j1 - j0
        xs = np.empty((m, n, 4))
        xs[:, :, :3] = base
        k = np.clip(u[np.newaxis, :] - u[j0:j1, np.newaxis], 0.0, None)
        xs[:, :, 3] = k * k
        with np.errstate(invalid='raise', over='ignore', divide='ignore', under='ignore'):
            sol = lstsq(xs, np.broadcast_to(yb, (m, n, 1)), rcond, signature='ddd->ddid')[0]
        coefs = np.array(sol[:, :, 0], dtype=np.float64, order='C')
        for i in range(m):
            x = xs[i]
            coef = coefs[i]
            r = y - x @ coef
            sse = float(r @ r)
            if sse < best:
                j = j0 + i
                best, best_j = sse, j
                best_w = float(coef[1] + 2.0 * coef[2] * u[j]) / scale
    return best_j, best_w
