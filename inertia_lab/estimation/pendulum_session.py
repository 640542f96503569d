"""A three-wire-pendulum measuring session from the 3DM-GX1 stream (Alexa et al. 2020,
Section 5.2, Eq. 33-36, Table 6; reduction by Eq. 26 and Eq. 27). Pure: no rclpy, no
messages.

:class:`PendulumSession` consumes, in stamp order, the gyro-z samples of ``/pendulum/imu/data``
(:meth:`PendulumSession.feed_rate`: stamp in ns, rate in rad/s) and the item on the platform of
``/pendulum/item`` (:meth:`PendulumSession.set_item`: its name). The messages are read by
:mod:`inertia_lab.ros.pendulum_messages` (and the raw IMU CDR by :mod:`inertia_lab.ros.cdr`).
The node ``pendulum_estimator`` and the offline ones (``inertia-lab analyze``, the report's
:func:`~inertia_lab.ros.pendulum_messages.analyze_pendulum`) share it, so all give the same
numbers.

Swings. The platform is *swinging* from the first |rate| > ``motion_threshold_rad_s`` and *at
rest* again once |rate| stayed below it for ``rest_duration_s`` (stamp time). Each swing starts a
fresh :class:`~inertia_lab.estimation.period.PeriodTracker` (crossings of one swing are never
joined to those of the next); while at rest nothing is measured (NaN rates and gaps there are
only counted). A swing that ends before its first sample of n oscillations gives an invalid
sample ``too few oscillations``; the unfinished tail of a swing that already gave samples is
dropped and counted (``partial_discarded``). NaN rates, gaps and stamps that do not increase
during a swing give an invalid sample with the tracker's reason. Invalid samples carry no
numbers.

Per valid sample (n = ``oscillations_per_sample``): T = t_n / n (Eq. 33), the total inertia
of what swings by Eq. 35 (small angle, l = L as printed) and amplitude-corrected
(:func:`~inertia_lab.estimation.trifilar.corrected_inertia_from_rate`). Every
``samples_per_series`` valid samples of one item make a series: mean period (Eq. 34), I_p or
I_p-i by Eq. 35 and corrected (over all oscillations of the series), and for a part
I_i = I_p-i - I_p (Eq. 36) once a platform series exists. Masses: the platform's from the
parameters, a part's from the catalog (m_p-i = m_p + m_i). Reduction: I_pr (Eq. 26) once every
running-gear part of the catalog is measured, I_EP (Eq. 27) once every engine-side part is.

Uncertainty (addition): each series also carries the exact damped fit of
:mod:`~inertia_lab.estimation.pendulum_fit` (:attr:`SeriesRow.fit`: I with u(I) and its 95 %
interval; for a part :attr:`PartInertia.exact`, I_p-i - I_p with u = sqrt(u_p-i² + u_p²)),
from the period's u (samples' scatter vs standard error) and the amplitude's.

Sensor faults (:mod:`~inertia_lab.estimation.stream_faults`). A dropout (gap longer
than ``max_gap_s``) or a NaN rate in a sample makes it invalid (the tracker's reason); a
saturated gyro (flat tops at the clip level, or at ``gyro_range_rad_s``) anywhere between a
sample's first and last crossing, or a step of the gyro bias inside it (the per-oscillation
mean of the signed half-wave peaks steps by more than ``bias_step_min_rad_s`` and 6 standard
errors), makes a sample that the tracker found valid invalid, with the fault in ``reason``. At
rest a bias step is seen in the means of 1 s blocks of readings (also across a swing) and
counted; it affects no sample (the period detector cancels a constant bias). Counters:
:class:`SessionCounts` and :meth:`PendulumSession.faults` (:class:`SensorFaults`).

Results are typed: :class:`PendulumSample`, :class:`SeriesRow` (a series, a row of the Table 6
analogue), :class:`Reduction`, carried by :class:`PendulumEvent`. Their published text (the
DiagnosticStatus key/values, floats as ``repr``) is laid out by
:mod:`inertia_lab.ros.pendulum_values`.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, field
from enum import StrEnum

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.parts import PartKind, PartsCatalog
from inertia_lab.estimation.pendulum_fit import (Z95, Geometry, PendulumFitResult,
                                                 fit_inertia, mean_period_u, period_stderr)
from inertia_lab.estimation.period import PeriodConfig, PeriodLive, PeriodSample, PeriodTracker
from inertia_lab.estimation.reduction import (ChainPart, WheelGroup, reduce_engine_side,
                                              reduce_running_gear)
from inertia_lab.estimation.stream_faults import (FlatTopDetector, RestBiasMonitor,
                                                  peak_bias_step)
from inertia_lab.estimation.trifilar import (corrected_inertia_from_rate, mean_period,
                                             part_inertia, small_angle_inertia)

__all__ = ['GYRO_RANGE_RAD_S', 'IMU_TOPIC', 'INPUT_TOPICS', 'ITEM_TOPIC', 'PLATFORM_ITEM',
           'InertiaWithU', 'PartInertia', 'PendulumAnalysis', 'PendulumEvent',
           'PendulumEventKind', 'PendulumSample', 'PendulumSession', 'ReducedGroup',
           'Reduction', 'SampleMeasurement', 'SensorFaults', 'SeriesRow', 'SessionConfig',
           'SessionCounts']

IMU_TOPIC = '/pendulum/imu/data'
ITEM_TOPIC = '/pendulum/item'
#: The only topics the session reads (never /sim/...).
INPUT_TOPICS: tuple[str, ...] = (IMU_TOPIC, ITEM_TOPIC)
PLATFORM_ITEM = 'platform'
_RUNNING_GEAR = (PartKind.TENSIONING_WHEEL, PartKind.ROAD_WHEEL, PartKind.SUPPORT_ROLLER)
#: The 3DM-GX1 gyro range (+-300 deg/s) in rad/s: the estimator's default saturation level.
GYRO_RANGE_RAD_S = math.radians(300.0)


@dataclass(frozen=True)
class SessionConfig:
    """Geometry (m), platform mass (kg), catalog, detector and series settings."""

    geometry: Geometry
    catalog: PartsCatalog
    platform_mass_kg: float = 13.7
    period: PeriodConfig = field(default_factory=PeriodConfig)
    samples_per_series: int = 10
    motion_threshold_rad_s: float = 0.1
    rest_duration_s: float = 1.0
    u_rate_scale: float = 0.0    # relative gyro scale uncertainty (uncertainty addition)
    gyro_range_rad_s: float = GYRO_RANGE_RAD_S    # sensor faults: readings there are clipped
    bias_step_min_rad_s: float = 0.005            # sensor faults: smallest bias step reported

    def __post_init__(self) -> None:
        if not (math.isfinite(self.platform_mass_kg) and self.platform_mass_kg > 0):
            raise ConfigError(f"parameter 'platform_mass_kg' = {self.platform_mass_kg!r} kg "
                              'must be > 0')
        if not (isinstance(self.samples_per_series, int) and self.samples_per_series >= 1):
            raise ConfigError(f"parameter 'samples_per_series' = {self.samples_per_series!r} "
                              'must be an integer >= 1')
        for name in ('motion_threshold_rad_s', 'rest_duration_s', 'gyro_range_rad_s',
                     'bias_step_min_rad_s'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"parameter '{name}' = {v!r} must be > 0")

    def mass_of(self, item: str) -> float:
        """Mass that swings with ``item`` on the platform: m_p or m_p-i = m_p + m_i (kg)."""
        if item == PLATFORM_ITEM:
            return self.platform_mass_kg
        return self.platform_mass_kg + self.catalog.get(item).mass_kg


# -- the results ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class SampleMeasurement:
    """What a valid sample of n oscillations measured (Eq. 33, Eq. 35).

    Attributes:
        series_index: The series the sample belongs to (1, 2, ... per item).
        series_sample: Its place in that series (1..samples_per_series).
        samples_per_series: Samples that make a series.
        start_ns, end_ns: Stamps of the sample's first and last crossing (ns).
        t_n_s: t_n, the time of the n oscillations (s).
        period_s: T = t_n / n (s, Eq. 33).
        period_endpoint_s: The raw (t_last - t_first) / n (s; 0 when unknown).
        period_stderr_s: The tracker's standard error of T (s; NaN when unknown).
        rate_amplitude_rad_s: Mean of the per-oscillation rate amplitudes (rad/s; 0 when
            unknown).
        amplitude_deg: Mean angular amplitude of the platform (deg).
        mass_kg: Mass that swings (kg): m_p or m_p-i.
        inertia_small_angle_kg_m2: Total inertia by Eq. 35 (kg·m², small angle).
        inertia_corrected_kg_m2: Total inertia, amplitude-corrected (kg·m²).
    """

    series_index: int
    series_sample: int
    samples_per_series: int
    start_ns: int | None
    end_ns: int | None
    t_n_s: float
    period_s: float
    period_endpoint_s: float
    period_stderr_s: float
    rate_amplitude_rad_s: float
    amplitude_deg: float
    mass_kg: float
    inertia_small_angle_kg_m2: float
    inertia_corrected_kg_m2: float


@dataclass(frozen=True)
class PendulumSample:
    """One sample, valid or not. An invalid one (``reason`` says why) has no ``measured``.

    Attributes:
        item: What was on the platform ('' when no item was known).
        sample_index: Samples of the session before this one (valid or not).
        valid: The sample measured a period.
        reason: Why not ('' for a valid sample).
        n_oscillations: n, oscillations per sample.
        swing: The swing it belongs to (1, 2, ...).
        measured: The numbers of a valid sample.
    """

    item: str
    sample_index: int
    valid: bool
    reason: str
    n_oscillations: int
    swing: int
    measured: SampleMeasurement | None = None


@dataclass(frozen=True)
class InertiaWithU:
    """An inertia with its standard uncertainty and 95 % interval (all kg·m²)."""

    inertia_kg_m2: float
    u_kg_m2: float
    ci95_low_kg_m2: float
    ci95_high_kg_m2: float


@dataclass(frozen=True)
class PartInertia:
    """A part's own inertia from its latest series and the platform's (kg·m²).

    Attributes:
        small_angle_kg_m2: I_i by Eq. 36 from the mean periods (small angle).
        corrected_kg_m2: I_i = I_p-i - I_p, amplitude-corrected.
        platform_series_index: The platform series it was taken against.
        exact: Uncertainty addition: I_p-i - I_p of the exact damped fits, with u =
            sqrt(u_p-i² + u_p²) (independent swings); None without both fits.
    """

    small_angle_kg_m2: float
    corrected_kg_m2: float
    platform_series_index: int
    exact: InertiaWithU | None = None


@dataclass(frozen=True)
class SeriesRow:
    """The latest series of one item: a row of the Table 6 analogue.

    Attributes:
        item: The platform or a part of the catalog.
        series_index: The series of this item (1, 2, ...).
        n_oscillations: n, oscillations per sample.
        mass_kg: Mass that swings (kg): m_p or m_p-i.
        periods_s: The samples' periods (s).
        mean_period_s: Mean period (s, Eq. 34).
        period_std_s: Standard deviation of the periods (s; NaN below two samples).
        mean_amplitude_deg: Mean angular amplitude (deg).
        inertia_small_angle_kg_m2: I_p or I_p-i by Eq. 35 (kg·m², small angle).
        inertia_corrected_kg_m2: The same, amplitude-corrected (kg·m²).
        fit: Uncertainty addition: the exact damped fit (pendulum_fit), None if it failed.
        part_mass_kg: m_i of a part (kg); None for the platform.
        part: The part's own inertia; None for the platform and while no platform series
            exists.
    """

    item: str
    series_index: int
    n_oscillations: int
    mass_kg: float
    periods_s: tuple[float, ...]
    mean_period_s: float
    period_std_s: float
    mean_amplitude_deg: float
    inertia_small_angle_kg_m2: float
    inertia_corrected_kg_m2: float
    fit: PendulumFitResult | None = None
    part_mass_kg: float | None = None
    part: PartInertia | None = None

    @property
    def samples(self) -> int:
        """Samples of the series."""
        return len(self.periods_s)


@dataclass(frozen=True)
class ReducedGroup:
    """One group of the reduction: the running gear (I_pr, Eq. 26, at the sprocket) or the
    engine side (I_EP, Eq. 27, at the pump).

    Attributes:
        parts: The catalog's parts of the group.
        missing: Those not measured yet.
        inertia_kg_m2: The reduced inertia from the amplitude-corrected part inertias
            (kg·m²); None until every part is measured, or when the reduction failed.
        small_angle_kg_m2: The same from the small-angle part inertias (kg·m²).
    """

    parts: tuple[str, ...]
    missing: tuple[str, ...]
    inertia_kg_m2: float | None = None
    small_angle_kg_m2: float | None = None


@dataclass(frozen=True)
class Reduction:
    """I_pr (Eq. 26) and I_EP (Eq. 27) from the parts measured so far.

    Attributes:
        sprocket_radius_m: r_rm of the catalog (m), I_pr's reference radius.
        reducer_ratio, reducer_efficiency: i_R and η_R of the catalog's reducer.
        running_gear: I_pr.
        engine_side: I_EP.
        status: One line: each group's value, what it waits for, or why it failed.
    """

    sprocket_radius_m: float
    reducer_ratio: float
    reducer_efficiency: float
    running_gear: ReducedGroup
    engine_side: ReducedGroup
    status: str


class PendulumEventKind(StrEnum):
    """What a :class:`PendulumEvent` carries."""

    PERIOD = 'period'      # the running period: ``period_s``
    SAMPLE = 'sample'      # a sample (valid or not): ``sample``
    SERIES = 'series'      # a completed series: ``series``
    TABLE = 'table'        # every item measured: ``table``, one row per item
    REDUCED = 'reduced'    # I_pr and I_EP: ``reduction``


@dataclass(frozen=True)
class PendulumEvent:
    """One output, of the :class:`PendulumEventKind` ``kind``, with the field of its kind set.
    ``ok`` False for an invalid sample; ``message`` is a one-line summary; ``stamp_ns`` the IMU
    stamp that produced it."""

    kind: PendulumEventKind
    stamp_ns: int
    sample: PendulumSample | None = None
    series: SeriesRow | None = None
    table: tuple[SeriesRow, ...] = ()
    reduction: Reduction | None = None
    period_s: float | None = None
    ok: bool = True
    message: str = ''


@dataclass
class SessionCounts:
    """Counters for /diagnostics."""

    imu_messages: int = 0
    item_messages: int = 0
    swings: int = 0
    nan_rates: int = 0
    gaps: int = 0
    faults_at_rest: int = 0
    samples_valid: int = 0
    samples_invalid: int = 0
    partial_discarded: int = 0
    series_complete: int = 0
    last_invalid_reason: str = ''
    # sensor faults
    saturation_events: int = 0
    saturated_samples: int = 0
    bias_steps: int = 0
    bias_steps_at_rest: int = 0

    def as_dict(self) -> dict[str, object]:
        """Counters by name."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class SensorFaults:
    """The sensor faults detected so far.

    Attributes:
        dropout: Gaps longer than max_gap_s (in a swing or at rest).
        nan: NaN/inf rates.
        saturation: Flat-top runs judged saturated.
        bias_step: Gyro bias steps (in a sample or at rest).
        total: Every fault (:meth:`PendulumSession.fault_total`).
        since_last_sample: Faults detected since the latest sample.
        last_sample_fault: The latest sample's reason when a fault made it invalid, else ''.
    """

    dropout: int
    nan: int
    saturation: int
    bias_step: int
    total: int
    since_last_sample: int
    last_sample_fault: str


@dataclass(frozen=True)
class _Sample:
    period_s: float
    rate_amplitudes: tuple[float, ...]
    stamp_ns: int
    stderr_s: float = math.nan     # uncertainty addition: pendulum_fit.period_stderr


@dataclass(frozen=True)
class _Series:
    item: str
    index: int
    mass_kg: float
    periods: tuple[float, ...]
    mean_period_s: float
    inertia_small: float
    inertia_corrected: float
    mean_amplitude_deg: float
    n_oscillations: int
    fit: PendulumFitResult | None = None    # uncertainty addition: exact fit with u, CI


class PendulumSession:
    """The estimator's state: current item, the swing's tracker, samples and series per item."""

    def __init__(self, config: SessionConfig) -> None:
        self.config = config
        self.item: str | None = None
        self.counts = SessionCounts()
        self._tracker = PeriodTracker(config.period)
        self._moving = False
        self._quiet_since: int | None = None
        self._last_ns: int | None = None
        self._swing_samples = 0
        self._swing_osc = 0.0
        self._sample_index = 0
        self._pending: dict[str, list[_Sample]] = {}
        self._series: dict[str, _Series] = {}
        self._series_count: dict[str, int] = {}
        # sensor faults
        self._flat = FlatTopDetector(config.motion_threshold_rad_s, config.gyro_range_rad_s)
        self._saturated: list[tuple[int, int, float, int]] = []     # this swing's flat tops
        self._rest_bias = RestBiasMonitor(config.bias_step_min_rad_s)
        self._faults_at_sample = 0
        self._last_sample_fault = ''

    @property
    def moving(self) -> bool:
        """True while a swing is being measured."""
        return self._moving

    # -- inputs ------------------------------------------------------------------------------
    def set_item(self, item: str) -> list[PendulumEvent]:
        """What is on the platform from now on. A swing in progress is abandoned if the item
        changes; the first item (nothing known before) is adopted by it."""
        self.counts.item_messages += 1
        if item == self.item:
            return []
        events: list[PendulumEvent] = []
        if self._moving and self._last_ns is not None and self.item is not None:
            events += self._end_swing(self._last_ns, 'before the item changed')
        self.item = item
        return events

    def feed_rate(self, stamp_ns: int, rate_rad_s: float) -> list[PendulumEvent]:
        """One gyro-z sample: stamp (ns), rate (rad/s)."""
        c = self.counts
        c.imu_messages += 1
        finite = math.isfinite(rate_rad_s)
        if not finite:
            c.nan_rates += 1
        gap = self._last_ns is not None and \
            (stamp_ns - self._last_ns) * 1e-9 > self.config.period.max_gap_s
        if gap:
            c.gaps += 1
        self._last_ns = stamp_ns
        thr = self.config.motion_threshold_rad_s
        if not self._moving:
            if not (finite and abs(rate_rad_s) > thr):
                if not finite or gap:
                    c.faults_at_rest += 1
                elif self._rest_bias.update(stamp_ns, rate_rad_s) is not None:
                    c.bias_steps_at_rest += 1
                return []
            self._start_swing()
        if finite:
            for run in self._flat.update(stamp_ns, rate_rad_s):
                self._saturated.append(run)
                c.saturation_events += 1
                c.saturated_samples += run[3]
        events = self._handle(self._tracker.feed(stamp_ns, rate_rad_s), stamp_ns)
        if finite and abs(rate_rad_s) < thr:
            if self._quiet_since is None:
                self._quiet_since = stamp_ns
            elif (stamp_ns - self._quiet_since) * 1e-9 >= self.config.rest_duration_s:
                events += self._end_swing(stamp_ns, 'before the platform came to rest')
        else:
            self._quiet_since = None
        return events

    def finish(self) -> list[PendulumEvent]:
        """End of the data: a swing still in progress ends here."""
        if self._moving and self._last_ns is not None:
            return self._end_swing(self._last_ns, 'before the end of the data')
        return []

    # -- swings ------------------------------------------------------------------------------
    def _start_swing(self) -> None:
        self._moving = True
        self._tracker.reset()
        self._flat.reset()
        self._saturated = []
        self._rest_bias.pause()
        self._quiet_since = None
        self._swing_samples = 0
        self._swing_osc = 0.0
        self.counts.swings += 1

    def _end_swing(self, stamp_ns: int, why: str) -> list[PendulumEvent]:
        self._moving = False
        self._quiet_since = None
        if self._swing_samples == 0:
            n = self.config.period.n_oscillations
            return [self._invalid(stamp_ns, f'too few oscillations: {self._swing_osc:g} of {n} '
                                  f'{why}')]
        if self._swing_osc > 0:
            self.counts.partial_discarded += 1
        return []

    def _handle(self, tracked: list[PeriodLive | PeriodSample],
                stamp_ns: int) -> list[PendulumEvent]:
        events: list[PendulumEvent] = []
        for e in tracked:
            if isinstance(e, PeriodLive):
                self._swing_osc = e.oscillations
                events.append(PendulumEvent(PendulumEventKind.PERIOD, e.stamp_ns,
                                            period_s=e.period_s,
                                            message=f'{e.oscillations:g} oscillations'))
            else:
                self._swing_samples += 1
                self._swing_osc = 0.0
                events += self._sample(e, stamp_ns)
        return events

    # -- samples and series ------------------------------------------------------------------
    def _new_sample(self, valid: bool, reason: str,
                    measured: SampleMeasurement | None = None) -> PendulumSample:
        sample = PendulumSample(self.item or '', self._sample_index, valid, reason,
                                self.config.period.n_oscillations, self.counts.swings,
                                measured)
        self._sample_index += 1
        return sample

    def _invalid(self, stamp_ns: int, reason: str) -> PendulumEvent:
        self.counts.samples_invalid += 1
        self.counts.last_invalid_reason = reason
        self._mark_sample(reason if self.fault_total() > self._faults_at_sample else '')
        sample = self._new_sample(False, reason)
        return PendulumEvent(PendulumEventKind.SAMPLE, stamp_ns, sample=sample, ok=False,
                             message=f'invalid sample of {sample.item or "?"}: {reason}')

    def _sample(self, ps: PeriodSample, stamp_ns: int) -> list[PendulumEvent]:
        cfg, item = self.config, self.item
        if not ps.valid:
            return [self._invalid(stamp_ns, ps.reason)]
        fault = self._sample_fault(ps)
        if fault:
            return [self._invalid(stamp_ns, fault)]
        if item is None:
            return [self._invalid(stamp_ns, f'no item known (nothing received on {ITEM_TOPIC})')]
        try:
            mass = cfg.mass_of(item)
        except ConfigError:
            return [self._invalid(stamp_ns, f'item {item!r} is neither {PLATFORM_ITEM!r} nor '
                                  'a part of the catalog')]
        assert ps.period_s is not None and ps.t_n_s is not None
        try:
            corr = corrected_inertia_from_rate(ps.period_s, mass, ps.rate_amplitudes_rad_s,
                                               cfg.geometry)
        except ConfigError as err:
            return [self._invalid(stamp_ns, f'amplitude correction failed: {err}')]
        pending = self._pending.setdefault(item, [])
        pending.append(_Sample(ps.period_s, ps.rate_amplitudes_rad_s, stamp_ns,
                               period_stderr(ps.crossing_stamps_ns)))
        self.counts.samples_valid += 1
        self._mark_sample('')
        measured = SampleMeasurement(
            series_index=self._series_count.get(item, 0) + 1, series_sample=len(pending),
            samples_per_series=cfg.samples_per_series, start_ns=ps.start_ns,
            end_ns=ps.end_ns, t_n_s=ps.t_n_s, period_s=ps.period_s,
            period_endpoint_s=ps.period_endpoint_s or 0.0,
            period_stderr_s=(ps.period_stderr_s if ps.period_stderr_s is not None
                             else math.nan),
            rate_amplitude_rad_s=ps.mean_rate_amplitude_rad_s or 0.0,
            amplitude_deg=corr.mean_amplitude_deg, mass_kg=mass,
            inertia_small_angle_kg_m2=corr.small_angle_inertia_kg_m2,
            inertia_corrected_kg_m2=corr.inertia_kg_m2)
        sample = self._new_sample(True, '', measured)
        events = [PendulumEvent(PendulumEventKind.SAMPLE, stamp_ns, sample=sample,
                                message=f'{item}: T = {ps.period_s:.6f} s '
                                f'({len(pending)} of {cfg.samples_per_series})')]
        if len(pending) >= cfg.samples_per_series:
            events += self._complete_series(item, mass, stamp_ns)
        return events

    def _complete_series(self, item: str, mass: float, stamp_ns: int) -> list[PendulumEvent]:
        cfg = self.config
        samples = self._pending.pop(item)
        periods = tuple(s.period_s for s in samples)
        t_mean = mean_period(periods)                                        # Eq. 34
        rates = [w for s in samples for w in s.rate_amplitudes]
        try:
            corr = corrected_inertia_from_rate(t_mean, mass, rates, cfg.geometry)
        except ConfigError as err:   # pragma: no cover - each sample's own solve succeeded
            return [self._invalid(stamp_ns, f'series correction failed: {err}')]
        # --- uncertainty addition (pendulum_fit): exact damped inversion with u(I), 95 % CI
        try:
            u_t = mean_period_u(periods, [s.stderr_s for s in samples])
            fit: PendulumFitResult | None = fit_inertia(
                t_mean, mass, rates, cfg.geometry, u_period_s=u_t,
                u_rate_scale=cfg.u_rate_scale, n_oscillations=cfg.period.n_oscillations)
        except ConfigError:   # pragma: no cover - the corrected inversion above succeeded
            fit = None
        # --- end of the uncertainty addition
        index = self._series_count.get(item, 0) + 1
        self._series_count[item] = index
        self._series[item] = _Series(item, index, mass, periods, t_mean,
                                     small_angle_inertia(t_mean, mass, cfg.geometry),  # Eq. 35
                                     corr.inertia_kg_m2, corr.mean_amplitude_deg,
                                     cfg.period.n_oscillations, fit)
        self.counts.series_complete += 1
        events = [PendulumEvent(PendulumEventKind.SERIES, stamp_ns, series=self._row(item),
                                message=f'{item}: series {index} T = {t_mean:.6f} s, '
                                f'I = {corr.inertia_kg_m2:.5g} kg m^2')]
        events.append(PendulumEvent(PendulumEventKind.TABLE, stamp_ns, table=self.table_rows(),
                                    message=f'{len(self._series)} items measured'))
        reduction = self.reduction()
        if reduction is not None:
            events.append(PendulumEvent(PendulumEventKind.REDUCED, stamp_ns,
                                        reduction=reduction, message=reduction.status))
        return events

    def _row(self, item: str) -> SeriesRow:
        """The latest series of ``item`` (a part against the latest platform series)."""
        s = self._series[item]
        std = statistics.stdev(s.periods) if len(s.periods) > 1 else math.nan
        part_mass: float | None = None
        part: PartInertia | None = None
        if item != PLATFORM_ITEM:
            part_mass = s.mass_kg - self.config.platform_mass_kg
            inertias = self.part_inertias(item)
            if inertias is not None:
                part = PartInertia(inertias[0], inertias[1], self._series[PLATFORM_ITEM].index,
                                   self._part_exact(item))
        return SeriesRow(item, s.index, s.n_oscillations, s.mass_kg, s.periods,
                         s.mean_period_s, std, s.mean_amplitude_deg, s.inertia_small,
                         s.inertia_corrected, s.fit, part_mass, part)

    # -- sensor faults -----------------------------------------------------------
    def _sample_fault(self, ps: PeriodSample) -> str:
        """Why a sample the tracker found valid is not (saturation, bias step), or ''."""
        start, end = ps.start_ns or 0, ps.end_ns or 0
        hit = [r for r in self._saturated if r[1] >= start and r[0] <= end]
        if hit:
            n = sum(r[3] for r in hit)
            return (f'gyro saturated: {n} readings flat at +-{hit[0][2]:.6g} rad/s in the '
                    'sample (clipped peaks: amplitude and correction unknown)')
        step = peak_bias_step(ps.half_wave_peaks_rad_s, self.config.bias_step_min_rad_s)
        if step is not None:
            self.counts.bias_steps += 1
            return (f'gyro bias step of {step[0]:+.4g} rad/s at oscillation {step[2] + 1} of '
                    f'the sample ({abs(step[1]):.1f} standard errors; half-wave peak asymmetry)')
        return ''

    def _mark_sample(self, fault: str) -> None:
        self._faults_at_sample = self.fault_total()
        self._last_sample_fault = fault

    def fault_total(self) -> int:
        """Every sensor fault detected so far: dropouts, NaN rates, saturation events and bias
        steps (the kinds of :meth:`faults`)."""
        c = self.counts
        return c.gaps + c.nan_rates + c.saturation_events + c.bias_steps + c.bias_steps_at_rest

    def faults(self) -> SensorFaults:
        """The sensor faults detected so far (on /diagnostics: its sensor-fault keys)."""
        c = self.counts
        total = self.fault_total()
        return SensorFaults(dropout=c.gaps, nan=c.nan_rates, saturation=c.saturation_events,
                            bias_step=c.bias_steps + c.bias_steps_at_rest, total=total,
                            since_last_sample=total - self._faults_at_sample,
                            last_sample_fault=self._last_sample_fault)

    # -- uncertainty addition (pendulum_fit) ------------------------------------------------
    def _part_exact(self, item: str) -> InertiaWithU | None:
        """I_i = I_p-i - I_p of the exact damped fits (pendulum_fit) of a part's series and the
        platform's, with u = sqrt(u_p-i^2 + u_p^2) (independent swings) and the 95 % interval;
        None without both fits."""
        f = self._series[item].fit
        plat = self._series.get(PLATFORM_ITEM)
        if f is None or item == PLATFORM_ITEM or plat is None or plat.fit is None:
            return None
        val = f.inertia_kg_m2 - plat.fit.inertia_kg_m2
        u = math.hypot(f.u_kg_m2, plat.fit.u_kg_m2)
        return InertiaWithU(val, u, val - Z95 * u, val + Z95 * u)

    # -- results -----------------------------------------------------------------------------
    def part_inertias(self, item: str) -> tuple[float, float] | None:
        """(Eq. 36 small-angle, amplitude-corrected) inertia of a measured part (kg m^2), or
        None while the part or the platform has no series."""
        plat, assy = self._series.get(PLATFORM_ITEM), self._series.get(item)
        if plat is None or assy is None or item == PLATFORM_ITEM:
            return None
        small = part_inertia(plat.mean_period_s, plat.mass_kg, assy.mean_period_s,
                             assy.mass_kg, self.config.geometry)
        return small, assy.inertia_corrected - plat.inertia_corrected

    def table_rows(self) -> tuple[SeriesRow, ...]:
        """Table 6 analogue: the latest series of every item (platform first)."""
        order = sorted(self._series, key=lambda i: (i != PLATFORM_ITEM,
                                                    list(self._series).index(i)))
        return tuple(self._row(item) for item in order)

    def reduction(self) -> Reduction | None:
        """I_pr (Eq. 26) and I_EP (Eq. 27) from the measured parts, or None before any part
        inertia is known."""
        cat = self.config.catalog
        measured = {p.name: v for p in cat.parts if (v := self.part_inertias(p.name))}
        if not measured:
            return None
        groups: dict[str, ReducedGroup] = {}
        notes = []
        for key, kinds in (('I_pr', _RUNNING_GEAR), ('I_EP', (PartKind.ENGINE_SIDE,))):
            parts = [p for k in kinds for p in cat.of_kind(k)]
            missing = [p.name for p in parts if p.name not in measured]
            names = tuple(p.name for p in parts)
            groups[key] = ReducedGroup(names, tuple(missing))
            if not parts:
                notes.append(f'{key}: no such parts in the catalog')
                continue
            if missing:
                notes.append(f'{key}: waiting for {", ".join(missing)}')
                continue
            try:
                totals: list[float] = []
                for col in (1, 0):      # amplitude-corrected, then small angle
                    if key == 'I_pr':
                        def groups_of(kind: PartKind, col: int = col) -> list[WheelGroup]:
                            return [WheelGroup(measured[p.name][col], p.radius_m, p.count)
                                    for p in cat.of_kind(kind)]
                        total = reduce_running_gear(cat.sprocket_radius_m,          # Eq. 26
                                                    *(groups_of(k) for k in _RUNNING_GEAR))
                    else:
                        total = reduce_engine_side(                                 # Eq. 27
                            [ChainPart(measured[p.name][col] * p.count, p.chain, p.name)
                             for p in parts], cat.reducer)
                    totals.append(total)
                groups[key] = ReducedGroup(names, tuple(missing), totals[0], totals[1])
                notes.append(f'{key} = {float(totals[0]):.5g} kg m^2')
            except ConfigError as err:
                notes.append(f'{key}: {err}')
        return Reduction(cat.sprocket_radius_m, cat.reducer.ratio, cat.reducer.efficiency,
                         groups['I_pr'], groups['I_EP'], '; '.join(notes))


@dataclass
class PendulumAnalysis:
    """Everything an offline run produced: events in order, and the final state."""

    events: list[PendulumEvent]
    samples: list[PendulumSample]
    series: list[SeriesRow]
    table: tuple[SeriesRow, ...]
    reduction: Reduction | None
    counts: SessionCounts

    @classmethod
    def of(cls, events: list[PendulumEvent], session: PendulumSession) -> PendulumAnalysis:
        """The samples and series of ``events`` (in order) and the session's final table,
        reduction and counters."""
        return cls(events, [e.sample for e in events if e.sample is not None],
                   [e.series for e in events if e.series is not None],
                   session.table_rows(), session.reduction(), session.counts)
