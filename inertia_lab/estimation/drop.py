"""Stream consumer of the computer-assisted gravitational method (Alexa et al. 2020, 5.1.2).

:class:`DropEstimator` is fed the encoder samples of the drive wheel one by one (by a ROS node
callback or an offline bag loop alike), cuts each drop into phases from the signal alone and
emits typed events: :class:`PhaseChange`, periodic :class:`FitUpdate` and one
:class:`DropResult` per run, whose ``i_echiv_kg_m2`` is Eq. 22.

Segmentation (times are sample stamps, lab time):

* rest: the count stays within ``rest_band_counts`` for ``rest_time_s`` (arms the detector);
* release: the count moves ``release_counts`` away from the rest count (the direction of that
  move is the fall direction; positions and accelerations are reported in it, so eps1 > 0 and
  eps2 < 0); ``release_ns`` backs the detection off by ``sqrt(2 (release_counts - 1/2) q /
  eps1)``, the mean time to cover the counts moved (the stopwatch start);
* landing: a sliding position fit over ``landing_window_s`` (a quadratic, exact downdate) is
  watched for a significant deceleration, ``eps_local < -landing_k * se(eps_local)``, where
  the standard error is floored at the one of white quantisation noise ``q / sqrt(12)`` (a
  staircase of counts at constant speed has almost no residual); the
  landing instant is then located in the ring buffer as the kink of a continuous piecewise
  quadratic (:func:`~inertia_lab.estimation.segmentation.locate_kink`), and the samples after
  ``landing - guard_s`` are removed from the fall fits (downdate); the run-down fits start at
  ``landing + guard_s``. The first ``guard_s`` after the release detection is excluded too.
  The detector runs only once the drum has paid out ``(1 - fall_height_tolerance) h_m`` of
  cable; a landing located outside ``(1 ± fall_height_tolerance) h_m``, or none found by
  ``(1 + fall_height_tolerance) h_m`` (plus two windows), ends the run invalid;
* tail (the "last section" the paper leaves out): starts when the angular velocity, smoothed
  over ``tail_window_s`` (a position difference, so not quantised per sample), falls below
  ``tail_fraction`` times the landing speed; the run-down fit samples after the middle of that
  window are removed. Rationale: with friction ``M_c + c omega`` the run-down curves most at
  low speed, where the differenced velocity also has the fewest counts per sample; a fixed
  fraction of the landing speed cuts every gear at the same relative point and is a bounded,
  testable rule (the k-sigma slope-departure rule depends on the noise level instead);
* stop: the count stays within ``rest_band_counts`` for ``stop_time_s``; ``stop_ns`` is the
  first sample of that quiet stretch (quantisation-limited: up to ``sqrt(2 (band + 1) q /
  |eps2|)`` before the true stop). ``rest_band_counts`` must cover the count flicker at rest.

Timeouts are in lab time (stamps): no landing ``max_fall_s`` after the release, or no stop
``max_rundown_s`` after the landing, ends the drop with ``valid=False``; so does
:meth:`DropEstimator.finish` (end of a bag) in mid-drop. After an invalid drop the estimator
waits for a new rest (``Phase.WAITING``).

Default method: eps1 and eps2 from the quadratic fit of the *position* (``FitMethod.POSITION``)
are used for I_echiv, because the differenced-count velocity is coarsely quantised
(one count per sample is 0.15 rad/s at 100 Hz). The paper's line fit of the velocity is kept
in every result (``i_echiv_velocity_kg_m2`` and the ``*_velocity`` fit statistics).
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, fields
from enum import Enum, StrEnum
from typing import Any, Union

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.gravitational import (
    G_STANDARD,
    equivalent_inertia_classical,
    eq22_sensitivities,
    equivalent_inertia_computer_assisted,
    friction_torque_from_rundown,
)
from inertia_lab.estimation.line_fit import RecursiveLineFit, RecursiveQuadraticFit
from inertia_lab.estimation.segmentation import (
    QuietTracker,
    RejectCounts,
    SampleScreen,
    locate_kink,
)
from inertia_lab.estimation.stream_faults import CountStepTest, FrozenCountTest, IntervalScatter

__all__ = ['ClassicalGearStats', 'DropConfig', 'DropEstimator', 'DropResult', 'Event',
           'FAULT_KINDS', 'FitMethod', 'FitUpdate', 'GearStats', 'GearSummary', 'Phase',
           'PhaseChange', 'PhaseFit']

#: One buffered sample: [stamp (ns, int), position (rad), velocity (rad/s), count (int)].
_Entry = list[Any]

#: Encoder faults the estimator detects, in the order ``DropResult.faults`` lists them.
FAULT_KINDS: tuple[str, ...] = ('dropout', 'stuck_counts', 'count_jump', 'stamp_jitter',
                                'duplicate_stamp', 'non_monotonic_stamp')

_NS = 1_000_000_000


class FitMethod(StrEnum):
    """The fit whose eps1 and eps2 give I_echiv (Eq. 22); the other is kept beside it. The
    values are those of the ``method`` parameter."""

    POSITION = 'position'  # quadratic fit of the position theta(t): eps = 2 c2
    VELOCITY = 'velocity'  # the paper's line fit of the velocity omega(t)


class Phase(Enum):
    """Phase of a drop."""

    WAITING = 'waiting'    # not (yet) at rest: not armed
    REST = 'rest'          # at rest, armed for a release
    FALLING = 'falling'    # released, the mass falls (eps1)
    RUNDOWN = 'rundown'    # landed, linear run-down (eps2)
    TAIL = 'tail'          # non-linear terminal tail, excluded from the fit
    STOPPED = 'stopped'    # stopped; armed for the next release


@dataclass(frozen=True)
class DropConfig:
    """Configuration of :class:`DropEstimator` (SI units; counts are encoder counts).

    ``m_kg`` falling mass, kg; ``r_m`` drum radius, m; ``h_m`` fall height, m; ``g``, m/s^2;
    ``resolution_rad`` encoder count q, rad (RS-38: 1024 pulses x 4 = 2 pi / 4096);
    ``rest_time_s`` / ``stop_time_s`` quiet time that means rest / stop, s;
    ``rest_band_counts`` count flicker tolerated at rest; ``release_counts`` counts away from
    rest that mean release; ``guard_s`` samples excluded after release and around landing, s;
    ``landing_window_s`` sliding-fit window of the landing detector, s; ``landing_k``
    significance (standard errors) of the landing deceleration; ``landing_min_travel_counts``
    travel in the window before the detector runs; ``tail_fraction`` run-down speed, as a
    fraction of the landing speed, where the tail starts; ``tail_window_s`` smoothing of that
    speed, s; ``gap_factor`` interval, in median intervals, that is a gap; ``max_fall_s`` /
    ``max_rundown_s`` lab-time timeouts, s; ``min_fit_samples`` samples a phase fit needs;
    ``update_period_s`` period of :class:`FitUpdate`, s; ``method`` a :class:`FitMethod` (a
    plain string 'position' or 'velocity' is stored as its member); ``fall_height_tolerance``
    the landing is looked for only once the drum has paid out (1 − this) × ``h_m`` of cable,
    and a drum that pays out (1 + this) × ``h_m`` without a landing, or a landing located
    outside (1 ± this) × ``h_m``, ends the run invalid with that reason (what the physics
    allows: the weight lands after H; a once-per-revolution encoder error can mimic a
    deceleration mid-fall, never a landing before the weight has fallen).

    Sensor faults (:mod:`~inertia_lab.estimation.stream_faults`): ``max_dropout_s`` a gap
    (see ``gap_factor``) longer than this in a run is a dropout that invalidates the run
    (shorter gaps are only left out of the fits), s; ``jump_counts`` a change of
    the per-sample count increment beyond this (+ 5 % of the increment) is a count jump (or,
    if the count stopped, stuck counts); ``stuck_factor`` no count advance for this many times
    the last advance interval, at a speed no stop could explain, is stuck counts;
    ``stamp_jitter_warn`` / ``stamp_jitter_max`` relative scatter of a run's sample intervals
    above which its uncertainty is flagged as widened by jitter / the run is invalid.
    """

    m_kg: float = 600.0
    r_m: float = 0.2689
    h_m: float = 5.0
    g: float = G_STANDARD
    resolution_rad: float = 2.0 * math.pi / 4096.0
    rest_time_s: float = 0.5
    stop_time_s: float = 1.0
    rest_band_counts: int = 1
    release_counts: int = 2
    guard_s: float = 0.1
    landing_window_s: float = 1.0
    landing_k: float = 4.0
    landing_min_travel_counts: int = 10
    tail_fraction: float = 0.2
    tail_window_s: float = 0.1
    gap_factor: float = 3.0
    max_fall_s: float = 600.0
    max_rundown_s: float = 300.0
    min_fit_samples: int = 20
    update_period_s: float = 0.5
    method: FitMethod = FitMethod.POSITION
    max_dropout_s: float = 0.1
    jump_counts: int = 8
    stuck_factor: float = 4.0
    stamp_jitter_warn: float = 0.02
    stamp_jitter_max: float = 0.25
    fall_height_tolerance: float = 0.2

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == 'method':
                try:
                    object.__setattr__(self, 'method', FitMethod(v))
                except ValueError:
                    allowed = ' or '.join(repr(m.value) for m in FitMethod)
                    raise ConfigError(f'`method` must be {allowed}, got {v!r}') from None
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f'`{f.name}` must be a finite number, got {v!r}')
            if f.name == 'tail_fraction':
                if not 0.0 <= v < 1.0:
                    raise ConfigError(f'`tail_fraction` must be in [0, 1), got {v!r}')
            elif f.name == 'fall_height_tolerance':
                if not 0.0 < v < 1.0:
                    raise ConfigError(f'`fall_height_tolerance` must be in (0, 1), got {v!r}')
            elif f.name == 'rest_band_counts':
                if v < 0:
                    raise ConfigError(f'`rest_band_counts` must be >= 0, got {v!r}')
            elif f.name == 'gap_factor':
                if v <= 1.0:
                    raise ConfigError(f'`gap_factor` must be > 1, got {v!r}')
            elif v <= 0:
                raise ConfigError(f'`{f.name}` must be > 0, got {v!r}')
        if self.release_counts <= self.rest_band_counts:
            raise ConfigError(f'`release_counts` must be > `rest_band_counts` '
                              f'({self.rest_band_counts}), got {self.release_counts!r}')
        if self.stuck_factor <= 1.0:
            raise ConfigError(f'`stuck_factor` must be > 1, got {self.stuck_factor!r}')
        if self.stamp_jitter_max <= self.stamp_jitter_warn:
            raise ConfigError(f'`stamp_jitter_max` must be > `stamp_jitter_warn` '
                              f'({self.stamp_jitter_warn}), got {self.stamp_jitter_max!r}')


@dataclass(frozen=True)
class PhaseChange:
    """The drop entered ``phase``; ``at_ns`` is the estimated instant, ``stamp_ns`` the sample
    at which it was detected (``stamp_ns - at_ns`` is the detection delay)."""

    stamp_ns: int
    at_ns: int
    run_index: int
    previous: Phase
    phase: Phase


@dataclass(frozen=True)
class FitUpdate:
    """Running fit of the current phase (FALLING or RUNDOWN): ``eps_velocity`` from the line
    fit of the velocity, ``eps_position`` from the quadratic fit of the position (rad/s^2);
    ``c_cor`` (Eq. 23), ``r2`` (Eq. 24) and ``se_pct`` (ES, %) of the velocity fit.
    ``None`` while undefined."""

    stamp_ns: int
    run_index: int
    phase: Phase
    n: int
    eps_velocity: float | None
    eps_position: float | None
    c_cor: float | None
    r2: float | None
    se_pct: float | None


@dataclass(frozen=True)
class PhaseFit:
    """Fits of one phase. ``eps_velocity`` +- ``eps_velocity_se`` (rad/s^2) is the paper's line
    fit of omega(t), with ``c_cor`` (Eq. 23), ``r2`` (Eq. 24, standard form) and ``se_pct``
    (ES, residual standard error / mean |omega|, %); ``eps_position`` +- ``eps_position_se``
    is 2 c2 of the quadratic fit of theta(t), with its ``r2_position`` and ``se_pct_position``.
    ``start_ns``/``end_ns`` bound the fitted samples."""

    n: int
    start_ns: int
    end_ns: int
    eps_velocity: float | None
    eps_velocity_se: float | None
    c_cor: float | None
    r2: float | None
    se_pct: float | None
    eps_position: float | None
    eps_position_se: float | None
    r2_position: float | None
    se_pct_position: float | None


@dataclass(frozen=True)
class DropResult:
    """Outcome of one drop. When ``valid`` is False, ``reason`` says why and every quantity that
    could not be determined is ``None`` (never NaN). Times: stamps in ns, durations in s.

    ``fall_time_s`` = landing - release (the classical stopwatch, Eq. 18); ``rundown_time_s``
    = stop - landing; ``linear_rundown_time_s`` = tail start (or stop) - landing;
    ``peak_speed_rad_s`` the speed at landing from the local landing (kink) fit, rad/s;
    ``eps1_rad_s2``/``eps2_rad_s2`` and ``i_echiv_kg_m2`` (Eq. 22) by ``method``; both methods'
    I_echiv are kept;
    ``friction_torque_n_m`` is Eq. 21 with the chosen method; ``n_samples`` accepted samples
    of the run; ``rejected`` rejected samples of the run, per reason.

    Sensor faults: ``faults`` names, comma-separated, the faults detected in the run
    ('dropout', 'stuck_counts', 'count_jump', 'stamp_jitter', 'duplicate_stamp',
    'non_monotonic_stamp'; '' = none); a run a fault invalidates has ``valid`` False and the
    fault in ``reason``. ``u_i_echiv_kg_m2`` is the standard uncertainty of ``i_echiv_kg_m2``
    from the two phase fits' standard errors of eps1 and eps2 by Eq. 22's sensitivities (the
    random part only; the GUM budget adds m, r, g): jittered stamps widen it through the fit
    residuals. ``stamp_jitter`` is the run's relative interval scatter (robust std / median).
    """

    stamp_ns: int
    run_index: int
    gear: str
    mass_kg: float
    valid: bool
    reason: str
    method: FitMethod
    release_ns: int | None
    landing_ns: int | None
    tail_start_ns: int | None
    stop_ns: int | None
    fall_time_s: float | None
    rundown_time_s: float | None
    linear_rundown_time_s: float | None
    peak_speed_rad_s: float | None
    eps1_rad_s2: float | None
    eps2_rad_s2: float | None
    fall: PhaseFit | None
    rundown: PhaseFit | None
    i_echiv_kg_m2: float | None
    i_echiv_velocity_kg_m2: float | None
    i_echiv_position_kg_m2: float | None
    friction_torque_n_m: float | None
    n_samples: int
    rejected: RejectCounts
    faults: str = ''
    u_i_echiv_kg_m2: float | None = None
    stamp_jitter: float | None = None


Event = Union[PhaseChange, FitUpdate, DropResult]

_WAITING, _REST, _FALLING = Phase.WAITING, Phase.REST, Phase.FALLING
_RUNDOWN, _TAIL, _STOPPED = Phase.RUNDOWN, Phase.TAIL, Phase.STOPPED
_isfinite = math.isfinite


def _opt(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


class _PhaseFits:
    """Velocity line fit + position quadratic fit of one phase."""

    def __init__(self) -> None:
        self.vel = RecursiveLineFit()
        self.pos = RecursiveQuadraticFit()

    def add(self, t: float, p: float, v: float) -> None:
        self.vel.add(t, v)
        self.pos.add(t, p)

    def remove(self, t: float, p: float, v: float) -> None:
        self.vel.remove(t, v)
        self.pos.remove(t, p)

    def freeze(self, start_ns: int, end_ns: int) -> PhaseFit:
        v, p = self.vel, self.pos
        return PhaseFit(v.n, start_ns, end_ns, _opt(v.slope), _opt(v.slope_se), _opt(v.c_cor),
                        _opt(v.r2), _opt(v.se_pct), _opt(p.acceleration),
                        _opt(p.acceleration_se), _opt(p.r2), _opt(p.se_pct))


class DropEstimator:
    """Online segmentation and Eq. 22 estimate of gravitational-method drops.

    Feed every encoder sample with :meth:`feed` (position in rad, unwrapped; velocity in rad/s
    as differenced counts; stamps in ns, lab time); it returns the events the sample caused.
    Consecutive drops are handled: after a stop the estimator is armed again. Per-sample cost
    is O(1) plain Python; the landing search (numpy) runs once per drop.
    """

    _next_update_ns: int          # stamp (ns) of the next FitUpdate (set at each release)

    def __init__(self, config: DropConfig | None = None, gear: str = '') -> None:
        self.config = config if config is not None else DropConfig()
        self._gear = str(gear)
        self._mass = self.config.m_kg
        self._screen = SampleScreen(self.config.gap_factor)
        self._quiet = QuietTracker(int(self.config.rest_band_counts))
        self.run_index = 0
        self._buf: deque[_Entry] = deque()
        self._buf_ns = int(_NS * (2.0 * self.config.landing_window_s + self.config.stop_time_s
                                  + self.config.tail_window_s + 3.0 * self.config.guard_s + 0.5))
        # Per-sample constants of the (frozen) config, each the very expression the phase
        # tests use (same floats, same comparisons), computed once instead of per sample.
        c = self.config
        self._q = c.resolution_rad
        self._rest_ns_f = c.rest_time_s * _NS
        self._stop_ns_f = c.stop_time_s * _NS
        self._guard_ns_f = c.guard_s * _NS
        self._max_fall_ns_f = c.max_fall_s * _NS
        self._max_rundown_ns_f = c.max_rundown_s * _NS
        self._update_ns = int(c.update_period_s * _NS)
        self._win_s = c.landing_window_s
        self._win_reset_s = 4.0 * c.landing_window_s
        self._win_full_s = 0.9 * c.landing_window_s
        self._min_travel_rad = c.landing_min_travel_counts * c.resolution_rad
        fall_rad = c.h_m / c.r_m                 # drum angle of the fall height
        self._land_lo_rad = (1.0 - c.fall_height_tolerance) * fall_rad
        self._land_hi_rad = (1.0 + c.fall_height_tolerance) * fall_rad
        self._over_wait_ns = 2.0 * c.landing_window_s * _NS
        self._over_ns: int | None = None        # first sample past the fall height's limit
        self._sigma_q = c.resolution_rad / math.sqrt(12.0)
        self._neg_landing_k = -c.landing_k
        self._tail_w_ns = int(c.tail_window_s * _NS)
        self._tail_wait_ns_f = self._tail_w_ns + 2 * c.guard_s * _NS
        self._lag: deque[_Entry] = deque()      # recent entries in RUNDOWN (tail criterion)
        # sensor faults (inertia_lab.estimation.stream_faults)
        self._step = CountStepTest(c.jump_counts)
        self._frozen = FrozenCountTest(c.stuck_factor, c.resolution_rad)
        self._scatter = IntervalScatter()
        self._step_update = self._step.update       # per-sample calls: bound once
        self._frozen_update = self._frozen.update
        self._scatter_add = self._scatter.add
        self._stuck_travel_rad = 3.0 * c.resolution_rad
        self._fault_counts = dict.fromkeys(('dropout', 'stuck_counts', 'count_jump',
                                            'stamp_jitter'), 0)
        self._stuck_open = False    # stuck counts detected, their catch-up step not yet seen
        self._suspect: tuple[str, int] | None = None   # (fault, count) of a step at rest
        self._faults_at_result = 0                     # sum of :attr:`faults` at the last result
        self._phase = Phase.WAITING
        self._new_run()

    # -- public API ---------------------------------------------------------------------------
    @property
    def phase(self) -> Phase:
        """Current phase."""
        return self._phase

    @property
    def rejected(self) -> RejectCounts:
        """Rejected samples since construction, per reason (for /diagnostics)."""
        return self._screen.counts

    @property
    def accepted(self) -> int:
        """Accepted samples since construction."""
        return self._screen.accepted

    @property
    def faults(self) -> dict[str, int]:
        """Sensor faults detected since construction, per kind (:data:`FAULT_KINDS`):
        dropouts (gaps), stuck-count and count-jump events, runs with jittered stamps,
        duplicated and out-of-order (non-monotonic) stamps rejected."""
        rej = self._screen.counts
        return {**self._fault_counts, 'duplicate_stamp': rej.duplicate_stamp,
                'non_monotonic_stamp': rej.non_monotonic_stamp}

    @property
    def faults_since_result(self) -> int:
        """Faults detected since the last :class:`DropResult` (all of them before the first)."""
        return sum(self.faults.values()) - self._faults_at_result

    def set_gear(self, label: str) -> None:
        """Gear label of the next drop (a drop keeps the label it had at its release)."""
        self._gear = str(label)

    def set_mass(self, m_kg: float) -> None:
        """Falling mass of the next drop, kg (default ``config.m_kg``)."""
        if not (isinstance(m_kg, (int, float)) and math.isfinite(m_kg) and m_kg > 0):
            raise ConfigError(f'`m_kg` must be a finite number > 0, got {m_kg!r}')
        self._mass = float(m_kg)

    def feed(self, stamp_ns: int, position_rad: float, velocity_rad_s: float) -> list[Event]:
        """Consume one sample; return the events it caused (often none)."""
        stamp_ns = int(stamp_ns)
        rejected = self._screen.screen(stamp_ns, position_rad, velocity_rad_s)
        if rejected is not None:
            return self._dropout(stamp_ns, position_rad) if rejected == 'gap' else []
        count = round(position_rad / self._q)
        out: list[Event] = []
        # sensor faults: a count step no motion makes, counts frozen while turning, jitter
        step = self._step_update(stamp_ns, count)
        ph = self._phase
        if step:
            if ph is not _WAITING:
                self._count_fault(out, stamp_ns, step)
            else:
                self._stuck_open = False
        elif ph is _FALLING or ph is _RUNDOWN or ph is _TAIL:
            self._scatter_add(self._step.interval, self._screen.median_interval_ns)
            frozen = self._frozen_update(stamp_ns, count if self._dir > 0 else -count)
            if frozen:
                self._check_frozen(out, stamp_ns, frozen)
        entry = [stamp_ns, float(position_rad), float(velocity_rad_s), 0]
        buf = self._buf
        buf.append(entry)
        lo_ns = stamp_ns - self._buf_ns
        while buf[0][0] < lo_ns:
            buf.popleft()
        quiet_ns = self._quiet.update(stamp_ns, count)
        ph = self._phase
        if ph is _FALLING:
            self._n_samples += 1
            self._falling(out, entry)
        elif ph is _WAITING:
            if self._suspect is not None and \
                    abs(count - self._suspect[1]) >= self.config.release_counts:
                self._unseen_release(out, stamp_ns, count)
            elif quiet_ns >= self._rest_ns_f:
                self._suspect = None
                self._rest_count = count
                self._change(out, stamp_ns, stamp_ns, Phase.REST)
        elif ph is _REST or ph is _STOPPED:
            if abs(count - self._rest_count) >= self.config.release_counts:
                self._release(out, stamp_ns, count)
        else:
            self._n_samples += 1
            self._running_down(out, entry, quiet_ns)
        ph = self._phase
        if (ph is _FALLING or ph is _RUNDOWN) and stamp_ns >= self._next_update_ns:
            self._next_update_ns = stamp_ns + self._update_ns
            fits = self._fall if ph is _FALLING else self._rd
            out.append(FitUpdate(stamp_ns, self.run_index, ph, fits.vel.n,
                                 _opt(fits.vel.slope), _opt(fits.pos.acceleration),
                                 _opt(fits.vel.c_cor), _opt(fits.vel.r2),
                                 _opt(fits.vel.se_pct)))
        return out

    def finish(self, stamp_ns: int | None = None) -> list[Event]:
        """End of the stream: a drop in progress ends invalid ('stream ended ...')."""
        if self._phase not in (Phase.FALLING, Phase.RUNDOWN, Phase.TAIL):
            return []
        stamp = stamp_ns if stamp_ns is not None else (self._buf[-1][0] if self._buf else 0)
        out: list[Event] = []
        self._result(out, int(stamp), f'stream ended in phase {self._phase.value}')
        return out

    def abort(self, stamp_ns: int | None, reason: str) -> list[Event]:
        """The timeline broke (time jumped back, the stream restarted): a drop in progress
        ends invalid with ``reason``, and segmentation starts afresh (screen, rest tracking,
        buffers; the next drop needs a new rest). Run numbering and reject totals go on."""
        out: list[Event] = []
        if self._phase in (Phase.FALLING, Phase.RUNDOWN, Phase.TAIL):
            stamp = stamp_ns if stamp_ns is not None else (self._buf[-1][0] if self._buf
                                                           else 0)
            self._result(out, int(stamp), reason)
        elif self._phase is not Phase.WAITING:
            stamp = stamp_ns if stamp_ns is not None else 0
            self._change(out, int(stamp), int(stamp), Phase.WAITING)
        self._screen.restart()
        self._step.reset()                    # the count-step test: no step across timelines
        self._quiet.reset()
        self._buf.clear()
        self._lag.clear()
        self._new_run()
        return out

    # -- phases -------------------------------------------------------------------------------
    def _new_run(self) -> None:
        self._fall = _PhaseFits()
        self._rd = _PhaseFits()
        self._win = RecursiveQuadraticFit()
        self._win_q: deque[tuple[float, float]] = deque()
        self._origin_ns = 0
        self._dir = 1.0
        self._release_det_ns = 0
        self._release_ns: int | None = None
        self._landing_ns: int | None = None
        self._tail_ns: int | None = None
        self._omega_l: float | None = None
        self._n_samples = 0
        self._rejects0 = self._screen.counts
        self._next_update_ns = 0
        self._run_gear = self._gear
        self._run_mass = self._mass
        self._run_faults: set[str] = set()
        self._scatter.reset()

    def _t(self, stamp_ns: int) -> float:
        return (stamp_ns - self._origin_ns) * 1e-9

    def _change(self, out: list[Event], stamp_ns: int, at_ns: int, phase: Phase) -> None:
        out.append(PhaseChange(stamp_ns, at_ns, self.run_index, self._phase, phase))
        self._phase = phase

    def _release(self, out: list[Event], stamp_ns: int, count: int) -> None:
        self.run_index += 1
        self._new_run()
        self._dir = 1.0 if count > self._rest_count else -1.0
        self._origin_ns = self._release_det_ns = stamp_ns
        self._n_samples = 1
        self._frozen.start(stamp_ns, count if self._dir > 0 else -count)
        self._stuck_open = False
        self._over_ns = None
        self._change(out, stamp_ns, stamp_ns, Phase.FALLING)

    def _falling(self, out: list[Event], e: _Entry) -> None:
        stamp = e[0]
        if stamp - self._release_det_ns > self._max_fall_ns_f:
            self._result(out, stamp, 'no landing within max_fall_s')
            return
        if stamp < self._release_det_ns + self._guard_ns_f:
            return
        d = self._dir
        t, p, v = (stamp - self._origin_ns) * 1e-9, d * e[1], d * e[2]
        travel = p - d * self._rest_count * self._q if self._rest_count is not None else p
        if travel > self._land_hi_rad:
            # the detector sees a landing up to two windows after it happened
            if self._over_ns is None:
                self._over_ns = stamp
        if self._over_ns is not None and stamp - self._over_ns > self._over_wait_ns:
            cfg = self.config
            self._result(out, stamp, f'no landing within the fall height: the drum paid out '
                         f'{travel * cfg.r_m:.3g} m of cable, more than '
                         f'{1 + cfg.fall_height_tolerance:g} × fall_height_m ({cfg.h_m:g} m)')
            return
        fall = self._fall
        fall.vel.add(t, v)
        fall.pos.add(t, p)
        e[3] = 1
        win, q = self._win, self._win_q
        if win.n and t - win.mean_t > self._win_reset_s:
            win.clear()                       # fresh time origin: keeps the window well scaled
            for tq, pq in q:
                win.add(tq, pq)
        win.add(t, p)
        q.append((t, p))
        lo = t - self._win_s
        while q[0][0] < lo:
            win.remove(*q.popleft())
        first = q[0]
        if t - first[0] < self._win_full_s or p - first[1] < self._min_travel_rad or \
                travel < self._land_lo_rad:
            return
        acc, se = win.acceleration_and_se(self._sigma_q)
        if _isfinite(acc) and _isfinite(se) and acc < self._neg_landing_k * se:
            self._land(out, stamp)

    def _land(self, out: list[Event], stamp_ns: int) -> None:
        cfg = self.config
        lo_ns = stamp_ns - int(2.0 * cfg.landing_window_s * _NS)
        cand = [e for e in self._buf if e[3] == 1 and e[0] >= lo_ns]
        j, w_kink = locate_kink([self._t(e[0]) for e in cand],
                                [self._dir * e[1] for e in cand])
        land_ns = cand[j][0] if j >= 0 else stamp_ns - int(0.5 * cfg.landing_window_s * _NS)
        at = next((e for e in cand if e[0] >= land_ns), cand[-1] if cand else None)
        if at is not None and self._rest_count is not None:
            travel = self._dir * at[1] - self._dir * self._rest_count * self._q
            if not self._land_lo_rad <= travel <= self._land_hi_rad:
                tol = cfg.fall_height_tolerance
                self._result(out, stamp_ns, f'landing found at {travel * cfg.r_m:.3g} m of '
                             f'cable, outside {1 - tol:g}-{1 + tol:g} × fall_height_m '
                             f'({cfg.h_m:g} m)')
                return
        self._landing_ns = land_ns
        cut_ns = land_ns - int(cfg.guard_s * _NS)
        start_ns = land_ns + int(cfg.guard_s * _NS)
        for e in self._buf:
            if e[3] == 1 and e[0] > cut_ns:
                self._fall.remove(self._t(e[0]), self._dir * e[1], self._dir * e[2])
                e[3] = 0
            if e[0] >= start_ns:
                self._rd.add(self._t(e[0]), self._dir * e[1], self._dir * e[2])
                e[3] = 2
        t_land = self._t(land_ns)
        w = w_kink                            # local (window) fit: no whole-fall model bias
        if not math.isfinite(w):
            w = self._fall.pos.velocity_at(t_land)
        if not math.isfinite(w):
            w = self._fall.vel.value_at(t_land)
        self._omega_l = w if math.isfinite(w) else None
        eps1 = self._fall.pos.acceleration
        back = 0.0
        if math.isfinite(eps1) and eps1 > 0.0:
            back = math.sqrt(2.0 * (cfg.release_counts - 0.5) * cfg.resolution_rad / eps1)
        self._release_ns = self._release_det_ns - int(back * _NS)
        self._lag = deque(self._buf)          # the tail criterion's look-back, from here on
        self._change(out, stamp_ns, land_ns, Phase.RUNDOWN)

    def _running_down(self, out: list[Event], e: _Entry, quiet_ns: int) -> None:
        cfg = self.config
        stamp = e[0]
        landing_ns = self._landing_ns
        assert landing_ns is not None
        if quiet_ns >= self._stop_ns_f:
            stop_ns = self._quiet.since_ns
            if self._phase is Phase.RUNDOWN:
                self._trim_rundown(stop_ns - int(cfg.guard_s * _NS))
            self._stop_ns = stop_ns
            self._change(out, stamp, stop_ns, Phase.STOPPED)
            self._rest_count = round(e[1] / cfg.resolution_rad)
            self._result(out, stamp, '', stop_ns=stop_ns)
            return
        if stamp - landing_ns > self._max_rundown_ns_f:
            self._result(out, stamp, 'no stop within max_rundown_s')
            return
        if self._phase is not _RUNDOWN:
            return
        # ``lag[0]``: the last sample at or before stamp - tail_window (stamps increase, so
        # this look-back only moves forward: O(1) amortised, bounded, no scan of the buffer)
        w_ns = self._tail_w_ns
        lim = stamp - w_ns
        lag = self._lag
        lag.append(e)
        while len(lag) > 1 and lag[1][0] <= lim:
            lag.popleft()
        d = self._dir
        if stamp >= landing_ns + self._guard_ns_f:
            t = (stamp - self._origin_ns) * 1e-9
            rd = self._rd
            rd.vel.add(t, d * e[2])
            rd.pos.add(t, d * e[1])
            e[3] = 2
        # tail criterion: smoothed speed below tail_fraction * landing speed
        if self._omega_l is None or stamp - landing_ns < self._tail_wait_ns_f:
            return
        old = lag[0]
        if old[0] > lim or old[0] < stamp - self._buf_ns:
            return                            # none such in the ring buffer
        omega = d * (e[1] - old[1]) / ((stamp - old[0]) * 1e-9)
        if omega < cfg.tail_fraction * self._omega_l:
            at_ns = (stamp + old[0]) // 2
            self._trim_rundown(at_ns)
            self._tail_ns = at_ns
            self._change(out, stamp, at_ns, Phase.TAIL)

    def _trim_rundown(self, after_ns: int) -> None:
        for b in self._buf:
            if b[3] == 2 and b[0] > after_ns:
                self._rd.remove(self._t(b[0]), self._dir * b[1], self._dir * b[2])
                b[3] = 0

    # -- sensor faults ---------------------------------------------------------------
    def _running(self) -> bool:
        ph = self._phase
        return ph is _FALLING or ph is _RUNDOWN or ph is _TAIL

    def _end_by_fault(self, out: list[Event], stamp_ns: int, kind: str, why: str) -> None:
        """A fault in a run: the run ends invalid now (its samples are not trusted) and the
        estimator waits for a new rest. Between runs: disarm until a new rest."""
        self._fault_counts[kind] += 1
        self._stuck_open = kind == 'stuck_counts'
        if self._running():
            self._run_faults.add(kind)
            self._result(out, stamp_ns, why)
        elif self._phase is _REST or self._phase is _STOPPED:
            self._disarm(out, stamp_ns, kind, self._step.last_count)

    def _disarm(self, out: list[Event], stamp_ns: int, kind: str, count: int) -> None:
        """A count step at rest: wait for a new rest; if the count goes on moving meanwhile,
        the sprocket was released behind the fault (:meth:`_unseen_release`)."""
        self._suspect = (kind, count)
        self._change(out, stamp_ns, stamp_ns, Phase.WAITING)
        self._quiet.reset()

    def _unseen_release(self, out: list[Event], stamp_ns: int, count: int) -> None:
        kind = self._suspect[0] if self._suspect is not None else 'count_jump'
        self._suspect = None
        self._release(out, stamp_ns, count)
        self._run_faults.add(kind)
        self._result(out, stamp_ns, f'release not observed: the counts stepped at rest '
                                    f'({kind.replace("_", " ")}) and went on moving')

    def _dropout(self, stamp_ns: int, position_rad: float) -> list[Event]:
        """The screen found a gap before this sample (it is not fitted)."""
        last = self._step.last_ns
        gap_s = (stamp_ns - last) * 1e-9 if last is not None else math.nan
        self._step.reset()
        out: list[Event] = []
        if not gap_s > self.config.max_dropout_s:
            return out                          # a short gap: only left out of the fits
        why = (f'encoder dropout: no samples for {gap_s:.3f} s (> max_dropout_s '
               f'{self.config.max_dropout_s:g} s)')
        if self._running():
            self._end_by_fault(out, stamp_ns, 'dropout', why)
            return out
        self._fault_counts['dropout'] += 1
        if (self._phase is _REST or self._phase is _STOPPED) and _isfinite(position_rad):
            count = round(position_rad / self._q)
            if abs(count - self._rest_count) >= self.config.release_counts:
                # the sprocket left its rest during the dropout: the release was not seen
                self._release(out, stamp_ns, count)
                self._run_faults.add('dropout')
                self._result(out, stamp_ns, why + ' (the release fell in it)')
        return out

    def _count_fault(self, out: list[Event], stamp_ns: int, step: float) -> None:
        if self._stuck_open and not self._running():
            # a stuck counter resuming: the same fault, and the motion that follows is the
            # drop already reported invalid
            self._stuck_open = False
            if self._phase is _REST or self._phase is _STOPPED:
                self._change(out, stamp_ns, stamp_ns, Phase.WAITING)
                self._quiet.reset()
            return
        if self._step.increment == 0:
            self._end_by_fault(out, stamp_ns, 'stuck_counts',
                               f'encoder counts stuck: no count where {-step:.0f} were due')
        else:
            self._end_by_fault(out, stamp_ns, 'count_jump',
                               f'encoder count jump of {step:+.0f} counts in one sample')

    def _check_frozen(self, out: list[Event], stamp_ns: int, frozen_ns: int) -> None:
        """The count has not advanced for ``frozen_ns``: stuck, unless a stop explains it."""
        median = self._screen.median_interval_ns
        if not median or frozen_ns < 5 * median:
            return
        v = self._frozen.speed_rad_s
        if self._phase is not _FALLING:         # run-down: could it have stopped?
            pos = self._rd.pos
            if pos.n < self.config.min_fit_samples:
                return
            a_max = 2.0 * abs(pos.acceleration)
            if not (_isfinite(a_max) and v * v > 2.0 * a_max * self._stuck_travel_rad):
                return
        self._end_by_fault(out, stamp_ns, 'stuck_counts',
                           f'encoder counts stuck for {frozen_ns * 1e-9:.3f} s while turning '
                           f'at {v:.3g} rad/s')

    def _u_i_echiv(self, i_echiv: float, eps1: float, eps2: float, se1: float | None,
                   se2: float | None) -> float | None:
        """u(I) from u(eps1), u(eps2) by Eq. 22: dI/de1 = -m r (g - e2 r) / (e1 - e2)^2,
        dI/de2 = I / (e1 - e2) (kg m^2)."""
        if se1 is None or se2 is None:
            return None
        cfg = self.config
        d1, d2 = eq22_sensitivities(self._run_mass, cfg.r_m, cfg.g, eps1, eps2, i_echiv)
        u = math.hypot(d1 * se1, d2 * se2)
        return u if _isfinite(u) else None

    # -- result -------------------------------------------------------------------------------
    def _result(self, out: list[Event], stamp_ns: int, reason: str,
                stop_ns: int | None = None) -> None:
        cfg = self.config
        jitter = self._scatter.relative if self._scatter.n >= 10 else None
        if jitter is not None and jitter > cfg.stamp_jitter_warn:
            self._run_faults.add('stamp_jitter')
            self._fault_counts['stamp_jitter'] += 1
            if jitter > cfg.stamp_jitter_max:   # named first: it can set off the others
                reason = (f'stamp jitter: sample intervals scatter by {100 * jitter:.1f} % '
                          f'(> stamp_jitter_max {100 * cfg.stamp_jitter_max:g} %)'
                          + (f'; {reason}' if reason else ''))
        rejected = self._screen.counts.minus(self._rejects0)
        if rejected.duplicate_stamp:
            self._run_faults.add('duplicate_stamp')
        if rejected.non_monotonic_stamp:
            self._run_faults.add('non_monotonic_stamp')
        if rejected.gap:
            self._run_faults.add('dropout')
        landed = self._landing_ns is not None
        guard = int(cfg.guard_s * _NS)
        fall = rd = None
        if landed:
            assert self._landing_ns is not None
            fall = self._fall.freeze(self._release_det_ns + guard, self._landing_ns - guard)
            rd_end = self._tail_ns if self._tail_ns is not None else (stop_ns or stamp_ns)
            rd = self._rd.freeze(self._landing_ns + guard, rd_end)
        if not reason:
            assert fall is not None and rd is not None
            if fall.n < cfg.min_fit_samples:
                reason = f'too few fall samples ({fall.n} < min_fit_samples)'
            elif rd.n < cfg.min_fit_samples:
                reason = f'too few run-down samples ({rd.n} < min_fit_samples)'
        i_vel = i_pos = None
        if not reason and fall is not None and rd is not None:
            i_vel = self._eq22(fall.eps_velocity, rd.eps_velocity)
            i_pos = self._eq22(fall.eps_position, rd.eps_position)
        use_pos = cfg.method is FitMethod.POSITION
        i_echiv = i_pos if use_pos else i_vel
        if not reason and i_echiv is None:
            reason = f'eps1 <= 0 or eps2 >= 0 by the {cfg.method} fit'
        valid = not reason
        eps1 = eps2 = torque = u_i = None
        if valid and fall is not None and rd is not None and i_echiv is not None:
            eps1 = fall.eps_position if use_pos else fall.eps_velocity
            eps2 = rd.eps_position if use_pos else rd.eps_velocity
            assert eps1 is not None and eps2 is not None
            torque = friction_torque_from_rundown(i_echiv, eps2)
            u_i = self._u_i_echiv(i_echiv, eps1, eps2,
                                  fall.eps_position_se if use_pos else fall.eps_velocity_se,
                                  rd.eps_position_se if use_pos else rd.eps_velocity_se)
        land = self._landing_ns
        rel = self._release_ns if landed else None
        end_lin = self._tail_ns if self._tail_ns is not None else stop_ns
        out.append(DropResult(
            stamp_ns=stamp_ns, run_index=self.run_index, gear=self._run_gear,
            mass_kg=self._run_mass, valid=valid, reason=reason, method=cfg.method,
            release_ns=rel, landing_ns=land, tail_start_ns=self._tail_ns, stop_ns=stop_ns,
            fall_time_s=(land - rel) * 1e-9 if land is not None and rel is not None else None,
            rundown_time_s=(stop_ns - land) * 1e-9 if land is not None and stop_ns else None,
            linear_rundown_time_s=(end_lin - land) * 1e-9 if land is not None and end_lin
            else None,
            peak_speed_rad_s=self._omega_l, eps1_rad_s2=eps1, eps2_rad_s2=eps2,
            fall=fall, rundown=rd, i_echiv_kg_m2=i_echiv if valid else None,
            i_echiv_velocity_kg_m2=i_vel if valid else None,
            i_echiv_position_kg_m2=i_pos if valid else None,
            friction_torque_n_m=torque, n_samples=self._n_samples, rejected=rejected,
            faults=','.join(k for k in FAULT_KINDS if k in self._run_faults),
            u_i_echiv_kg_m2=u_i, stamp_jitter=jitter))
        self._faults_at_result = sum(self.faults.values())
        if self._phase is not Phase.STOPPED:
            self._change(out, stamp_ns, stamp_ns, Phase.WAITING)
            self._quiet.reset()

    def _eq22(self, eps1: float | None, eps2: float | None) -> float | None:
        cfg = self.config
        if eps1 is None or eps2 is None or eps1 <= 0.0 or eps2 >= 0.0 or eps1 * cfg.r_m >= cfg.g:
            return None
        return equivalent_inertia_computer_assisted(self._run_mass, cfg.r_m, eps1, eps2, cfg.g)


@dataclass(frozen=True)
class GearStats:
    """Computer-assisted method, one gear (Alexa et al. 2020, Table 5 layout): I_echiv of the
    valid runs (kg*m^2), their mean and sample standard deviation (``None`` below 2 runs)."""

    gear: str
    n: int
    values: tuple[float, ...]
    mean_kg_m2: float
    std_kg_m2: float | None


@dataclass(frozen=True)
class ClassicalGearStats:
    """Classical method, one gear (Table 3 analogue): mean fall times t1, t2 (s) of the lighter
    and heavier mass (kg) and I_echiv by Eq. 19 (kg*m^2)."""

    gear: str
    m1_kg: float
    m2_kg: float
    n1: int
    n2: int
    t1_mean_s: float
    t2_mean_s: float
    i_echiv_kg_m2: float


@dataclass(frozen=True)
class GearSummary:
    """Per-gear aggregation of :class:`DropResult` s, gears in first-seen order."""

    computer_assisted: tuple[GearStats, ...]
    classical: tuple[ClassicalGearStats, ...]

    @classmethod
    def from_results(cls, results: Iterable[DropResult], r_m: float, h_m: float,
                     g: float = G_STANDARD) -> GearSummary:
        """Aggregate: Table 5 from valid runs; Table 3 from the fall times of every run that
        landed, per gear with exactly two masses (Eq. 19 with each mass's mean fall time)."""
        by_gear: dict[str, list[DropResult]] = {}
        for r in results:
            by_gear.setdefault(r.gear, []).append(r)
        ca: list[GearStats] = []
        cl: list[ClassicalGearStats] = []
        for gear, runs in by_gear.items():
            vals = tuple(r.i_echiv_kg_m2 for r in runs
                         if r.valid and r.i_echiv_kg_m2 is not None)
            if vals:
                ca.append(GearStats(gear, len(vals), vals, statistics.fmean(vals),
                                    statistics.stdev(vals) if len(vals) > 1 else None))
            times: dict[float, list[float]] = {}
            for r in runs:
                if r.fall_time_s is not None and r.fall_time_s > 0:
                    times.setdefault(r.mass_kg, []).append(r.fall_time_s)
            if len(times) == 2:
                m1, m2 = sorted(times)
                t1, t2 = statistics.fmean(times[m1]), statistics.fmean(times[m2])
                cl.append(ClassicalGearStats(
                    gear, m1, m2, len(times[m1]), len(times[m2]), t1, t2,
                    equivalent_inertia_classical(m1, m2, t1, t2, r_m, h_m, g)))
        return cls(tuple(ca), tuple(cl))
