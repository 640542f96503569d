"""The join of the starting-process signals for δ(t) by Eq. 15 (Alexa et al. 2020, Section 4).
Pure: no rclpy.

F_t, R and dv/dt arrive as separate stamped messages; the transmission's gear, shift and lock-up
changes as stamped status messages. :class:`IndirectDeltaJoin` lines the signals up by stamp,
takes the transmission state at each stamp from the changes, and evaluates the complete
samples in stamp order with one
:class:`~inertia_lab.estimation.indirect_delta.IndirectDeltaEstimator` (the shift mask is a
state machine over time, so order matters).

Live (``indirect_delta_estimator``), :meth:`~IndirectDeltaJoin.drain` runs after every message:
a sample is evaluated once a complete sample :data:`LAG_NS` later exists (a transmission change
published with it has arrived by then); one still lacking a signal, or after a gap in the
regular stamps, holds the later ones back until a sample :data:`STALE_NS` later has arrived
(then the incomplete one is dropped and counted): in a fast-running lab a sample lost on the
wire arrives late, after later ones. ``drain(flush=True)`` evaluates everything held (the end of
a run). Offline (:class:`~inertia_lab.estimation.starting_run.StartingRunSession`), every
message of a bag is added first and drained once with ``flush=True``.
"""

from __future__ import annotations

from dataclasses import dataclass

from inertia_lab.estimation.indirect_delta import (DeltaPoint, IndirectDeltaConfig,
                                                   IndirectDeltaEstimator)

__all__ = ['LAG_NS', 'MAX_PENDING', 'SLOTS', 'STALE_NS', 'IndirectDeltaJoin', 'JoinedPoint']

#: The signals of Eq. 15, in slot order: F_t (N), R (N), dv/dt (m/s²).
SLOTS = ('traction_force', 'resistance', 'accel')
LAG_NS = 500_000_000            #: lab time a sample waits for late transmission changes (ns)
STALE_NS = 10_000_000_000       #: lab time an incomplete sample holds the later ones back (ns)
MAX_PENDING = 100_000           #: samples kept live while waiting for M_a or a partner signal


@dataclass(frozen=True)
class JoinedPoint:
    """One evaluated sample: its stamp (ns), gear label at it (None: no change seen yet) and
    δ or the reason it is masked."""

    stamp_ns: int
    gear: str | None
    point: DeltaPoint


class IndirectDeltaJoin:
    """Lines up the stamped signals and the transmission changes; evaluates Eq. 15 in order.

    Args:
        min_abs_accel_m_s2, shift_guard_s: The mask (:class:`IndirectDeltaConfig`).
        max_pending: Samples kept while nothing can be evaluated (None: no limit, offline).
    """

    def __init__(self, min_abs_accel_m_s2: float = 0.05, shift_guard_s: float = 0.2,
                 max_pending: int | None = MAX_PENDING) -> None:
        self.min_abs_accel_m_s2 = float(min_abs_accel_m_s2)
        self.shift_guard_s = float(shift_guard_s)
        self._max_pending = max_pending
        self.estimator: IndirectDeltaEstimator | None = None
        self.incomplete = 0                 #: samples dropped for a missing signal
        self.last: tuple[int, float] | None = None     #: (stamp ns, δ) of the last valid one
        self._pending: dict[int, list[float | None]] = {}
        self._timeline: list[tuple[int, str, bool]] = []     # (stamp ns, gear, shifting)
        self._newest_ns = 0                 # newest complete stamp
        self._latest_ns = 0                 # newest stamp of any signal
        self._done_ns: int | None = None    # stamp of the last sample evaluated
        self._period_ns: int | None = None  # shortest step between evaluated stamps

    def set_mass(self, mass_kg: float) -> bool:
        """M_a (kg); the first one counts. True if it was taken now.

        Raises:
            ConfigError: not a finite mass > 0 (nothing is taken).
        """
        if self.estimator is not None:
            return False
        self.estimator = IndirectDeltaEstimator(IndirectDeltaConfig(
            float(mass_kg), self.min_abs_accel_m_s2, self.shift_guard_s))
        return True

    def add_signal(self, slot: int, stamp_ns: int, value: float) -> None:
        """The value of signal ``SLOTS[slot]`` stamped ``stamp_ns``."""
        row = self._pending.setdefault(stamp_ns, [None, None, None])
        row[slot] = float(value)
        if stamp_ns > self._latest_ns:
            self._latest_ns = stamp_ns
        if None not in row and stamp_ns > self._newest_ns:
            self._newest_ns = stamp_ns
        if self._max_pending is not None and len(self._pending) > self._max_pending:
            self._pending.pop(min(self._pending))

    def add_transmission(self, stamp_ns: int, gear: str, shifting: bool) -> None:
        """A transmission state from ``stamp_ns`` on."""
        self._timeline.append((stamp_ns, gear, shifting))
        self._timeline.sort()

    def drain(self, flush: bool = False) -> list[JoinedPoint]:
        """Evaluate what may be evaluated now (everything held with ``flush``); nothing
        before M_a is known."""
        est = self.estimator
        if est is None:
            return []
        out: list[JoinedPoint] = []
        horizon = self._newest_ns - LAG_NS
        stale = self._latest_ns - STALE_NS
        for ns in sorted(self._pending):
            if ns > horizon and not flush:
                break
            row = self._pending[ns]
            gap = self._done_ns is not None and self._period_ns is not None and \
                ns - self._done_ns > 1.5 * self._period_ns
            if (None in row or gap) and not flush and ns > stale:
                break                         # a late sample may still come: keep the order
            if None in row:
                del self._pending[ns]
                self.incomplete += 1
                continue
            if self._done_ns is not None and ns > self._done_ns:
                step = ns - self._done_ns
                self._period_ns = step if self._period_ns is None else min(self._period_ns,
                                                                           step)
            self._done_ns = ns
            f_t, r, a = self._pending.pop(ns)
            gear, shifting = self._state_at(ns)
            p = est.update(ns * 1e-9, f_t, r, a, shifting, gear)  # type: ignore[arg-type]
            if p.delta is not None:
                self.last = (ns, p.delta)
            out.append(JoinedPoint(ns, gear, p))
        return out

    def _state_at(self, ns: int) -> tuple[str | None, bool]:
        gear: str | None = None
        shifting = False
        keep = 0
        for k, (t, g, sh) in enumerate(self._timeline):
            if t > ns:
                break
            gear, shifting, keep = g, sh, k
        del self._timeline[:keep]         # older changes are no longer needed
        return gear, shifting
