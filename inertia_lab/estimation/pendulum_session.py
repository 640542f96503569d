"""A three-wire-pendulum measuring session from the 3DM-GX1 stream (Alexa et al. 2020,
Section 5.2, Eq. 33-36, Table 6; reduction by Eq. 26 and Eq. 27). Pure: no rclpy.

:class:`PendulumSession` consumes, in stamp order, the IMU messages of ``/pendulum/imu/data``
and the item messages of ``/pendulum/item``. It is duck-typed on the fields it reads
(``msg.header.stamp.sec`` / ``.nanosec``, ``msg.angular_velocity.z``, ``msg.data``), so rclpy
messages and rosbags-decoded ones work alike; :meth:`PendulumSession.feed_rate` takes plain
numbers. The node ``pendulum_estimator`` and the offline :func:`analyze_pendulum` share it, so
both give the same numbers.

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
:mod:`~inertia_lab.estimation.pendulum_fit` (``inertia_exact_kg_m2``) with u(I) and its 95 %
interval (``inertia_corrected_u_kg_m2``, ``inertia_corrected_ci95_low/high_kg_m2``; for a part
``part_inertia_exact_kg_m2``, ``part_inertia_corrected_u_kg_m2`` and ci95), from the period's
u (samples' scatter vs standard error) and the amplitude's.

Sensor faults (:mod:`~inertia_lab.estimation.stream_faults`). A dropout (gap longer
than ``max_gap_s``) or a NaN rate in a sample makes it invalid (the tracker's reason); a
saturated gyro (flat tops at the clip level, or at ``gyro_range_rad_s``) anywhere between a
sample's first and last crossing, or a step of the gyro bias inside it (the per-oscillation
mean of the signed half-wave peaks steps by more than ``bias_step_min_rad_s`` and 6 standard
errors), makes a sample that the tracker found valid invalid, with the fault in ``reason``. At
rest a bias step is seen in the means of 1 s blocks of readings (also across a swing) and
counted; it affects no sample (the period detector cancels a constant bias). Counters:
:class:`SessionCounts`; the /diagnostics keys: :meth:`PendulumSession.fault_values`.

Output layouts (DiagnosticStatus key/value text; floats as ``repr``) are listed in
:data:`SAMPLE_KEYS`, :data:`SERIES_KEYS`, :data:`REDUCED_KEYS`.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.text import value_text
from inertia_lab.estimation.parts import PartKind, PartsCatalog
from inertia_lab.estimation.pendulum_fit import (Z95, Geometry, PendulumFitResult,
                                                 combine_period, fit_inertia, period_stderr)
from inertia_lab.estimation.period import PeriodConfig, PeriodLive, PeriodSample, PeriodTracker
from inertia_lab.estimation.reduction import (ChainPart, WheelGroup, reduce_engine_side,
                                              reduce_running_gear)
from inertia_lab.estimation.stream_faults import (FlatTopDetector, RestBiasMonitor,
                                                  peak_bias_step)
from inertia_lab.estimation.trifilar import (corrected_inertia_from_rate, mean_period,
                                             part_inertia, small_angle_inertia)

__all__ = ['GYRO_RANGE_RAD_S', 'IMU_TOPIC', 'INPUT_TOPICS', 'ITEM_TOPIC', 'PLATFORM_ITEM',
           'REDUCED_KEYS',
           'SAMPLE_KEYS', 'SERIES_KEYS', 'PendulumAnalysis', 'PendulumEvent', 'PendulumEventKind',
           'PendulumSession', 'SessionConfig', 'SessionCounts', 'analyze_pendulum']

IMU_TOPIC = '/pendulum/imu/data'
ITEM_TOPIC = '/pendulum/item'
#: The only topics the session reads (never /sim/...).
INPUT_TOPICS: tuple[str, ...] = (IMU_TOPIC, ITEM_TOPIC)
PLATFORM_ITEM = 'platform'
_RUNNING_GEAR = (PartKind.TENSIONING_WHEEL, PartKind.ROAD_WHEEL, PartKind.SUPPORT_ROLLER)
#: The 3DM-GX1 gyro range (+-300 deg/s) in rad/s: the estimator's default saturation level.
GYRO_RANGE_RAD_S = math.radians(300.0)

#: Keys of a sample. An invalid sample has only the first six (no numbers).
SAMPLE_KEYS: tuple[str, ...] = (
    'item', 'sample_index', 'valid', 'reason', 'n_oscillations', 'swing',
    'series_index', 'series_sample', 'start_ns', 'end_ns', 't_n_s', 'period_s',
    'period_endpoint_s', 'period_stderr_s', 'rate_amplitude_rad_s', 'amplitude_deg',
    'mass_kg', 'inertia_small_angle_kg_m2', 'inertia_corrected_kg_m2')
#: Keys of a series (and of a table row). The part_* keys only for a part; its inertias only
#: once a platform series exists (else ``part_inertia_status`` says so).
SERIES_KEYS: tuple[str, ...] = (
    'item', 'series_index', 'samples', 'n_oscillations', 'mass_kg', 'periods_s',
    'mean_period_s', 'period_std_s', 'mean_amplitude_deg', 'inertia_small_angle_kg_m2',
    'inertia_corrected_kg_m2', 'part_mass_kg', 'part_inertia_status',
    'part_inertia_small_angle_kg_m2', 'part_inertia_corrected_kg_m2', 'platform_series_index',
    # uncertainty addition (pendulum_fit): exact damped fit, u(I), 95 % interval
    'period_u_s', 'inertia_exact_kg_m2', 'inertia_corrected_u_kg_m2',
    'inertia_corrected_ci95_low_kg_m2', 'inertia_corrected_ci95_high_kg_m2', 'damping_ratio',
    'part_inertia_exact_kg_m2', 'part_inertia_corrected_u_kg_m2',
    'part_inertia_corrected_ci95_low_kg_m2', 'part_inertia_corrected_ci95_high_kg_m2')
#: Keys of the reduction. ``I_pr_*`` / ``I_EP_*`` numbers only when every part of the group
#: is measured; ``*_missing`` lists the others.
REDUCED_KEYS: tuple[str, ...] = (
    'sprocket_radius_m', 'reducer_ratio', 'reducer_efficiency', 'I_pr_parts', 'I_pr_missing',
    'I_pr_kg_m2', 'I_pr_small_angle_kg_m2', 'I_EP_parts', 'I_EP_missing', 'I_EP_kg_m2',
    'I_EP_small_angle_kg_m2', 'status')


_f = value_text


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


class PendulumEventKind(StrEnum):
    """What a :class:`PendulumEvent` carries."""

    PERIOD = 'period'      # the running period: ``period_s``
    SAMPLE = 'sample'      # a sample (valid or not): ``values``
    SERIES = 'series'      # a completed series: ``values``
    TABLE = 'table'        # every item measured: ``rows``, one per item
    REDUCED = 'reduced'    # I_pr and I_EP: ``values``


@dataclass(frozen=True)
class PendulumEvent:
    """One output, of the :class:`PendulumEventKind` ``kind``. ``ok`` False for an invalid
    sample; ``message`` is a one-line summary; ``stamp_ns`` the IMU stamp that produced it."""

    kind: PendulumEventKind
    stamp_ns: int
    values: dict[str, str] = field(default_factory=dict)
    rows: tuple[dict[str, str], ...] = ()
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

    # -- message inputs ----------------------------------------------------------------------
    def feed_item(self, msg: Any) -> list[PendulumEvent]:
        """A ``std_msgs/String`` of /pendulum/item (``msg.data``)."""
        return self.set_item(str(msg.data))

    def feed_imu(self, msg: Any) -> list[PendulumEvent]:
        """A ``sensor_msgs/Imu`` of /pendulum/imu/data (stamp and angular_velocity.z)."""
        stamp = msg.header.stamp
        return self.feed_rate(int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec),
                              float(msg.angular_velocity.z))

    def feed(self, topic: str, msg: Any) -> list[PendulumEvent]:
        """Dispatch a message of one of :data:`INPUT_TOPICS`; others are ignored."""
        if topic == IMU_TOPIC:
            return self.feed_imu(msg)
        if topic == ITEM_TOPIC:
            return self.feed_item(msg)
        return []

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
    def _head(self, valid: bool, reason: str) -> dict[str, str]:
        values = {'item': self.item or '', 'sample_index': str(self._sample_index),
                  'valid': str(valid), 'reason': reason,
                  'n_oscillations': str(self.config.period.n_oscillations),
                  'swing': str(self.counts.swings)}
        self._sample_index += 1
        return values

    def _invalid(self, stamp_ns: int, reason: str) -> PendulumEvent:
        self.counts.samples_invalid += 1
        self.counts.last_invalid_reason = reason
        self._mark_sample(reason if self.fault_total() > self._faults_at_sample else '')
        values = self._head(False, reason)
        return PendulumEvent(PendulumEventKind.SAMPLE, stamp_ns, values, ok=False,
                             message=f'invalid sample of {values["item"] or "?"}: {reason}')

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
        values = self._head(True, '')
        values.update({
            'series_index': str(self._series_count.get(item, 0) + 1),
            'series_sample': f'{len(pending)} of {cfg.samples_per_series}',
            'start_ns': str(ps.start_ns), 'end_ns': str(ps.end_ns), 't_n_s': _f(ps.t_n_s),
            'period_s': _f(ps.period_s), 'period_endpoint_s': _f(ps.period_endpoint_s or 0.0),
            'period_stderr_s': _f(ps.period_stderr_s if ps.period_stderr_s is not None
                                  else math.nan),
            'rate_amplitude_rad_s': _f(ps.mean_rate_amplitude_rad_s or 0.0),
            'amplitude_deg': _f(corr.mean_amplitude_deg), 'mass_kg': _f(mass),
            'inertia_small_angle_kg_m2': _f(corr.small_angle_inertia_kg_m2),
            'inertia_corrected_kg_m2': _f(corr.inertia_kg_m2),
        })
        events = [PendulumEvent(PendulumEventKind.SAMPLE, stamp_ns, values,
                                message=f'{item}: T = {ps.period_s:.6f} s '
                                f'({values["series_sample"]})')]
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
            _, u_t = combine_period(periods, [s.stderr_s for s in samples])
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
        row = self._row(item)
        events = [PendulumEvent(PendulumEventKind.SERIES, stamp_ns, row,
                                message=f'{item}: series {index} T = {t_mean:.6f} s, '
                                f'I = {corr.inertia_kg_m2:.5g} kg m^2')]
        events.append(PendulumEvent(PendulumEventKind.TABLE, stamp_ns, rows=self.table_rows(),
                                    message=f'{len(self._series)} items measured'))
        reduced = self.reduced_values()
        if reduced is not None:
            events.append(PendulumEvent(PendulumEventKind.REDUCED, stamp_ns, reduced,
                                        message=reduced['status']))
        return events

    def _row(self, item: str) -> dict[str, str]:
        s = self._series[item]
        std = statistics.stdev(s.periods) if len(s.periods) > 1 else math.nan
        row = {'item': item, 'series_index': str(s.index), 'samples': str(len(s.periods)),
               'n_oscillations': str(s.n_oscillations), 'mass_kg': _f(s.mass_kg),
               'periods_s': ','.join(_f(p) for p in s.periods),
               'mean_period_s': _f(s.mean_period_s), 'period_std_s': _f(std),
               'mean_amplitude_deg': _f(s.mean_amplitude_deg),
               'inertia_small_angle_kg_m2': _f(s.inertia_small),
               'inertia_corrected_kg_m2': _f(s.inertia_corrected)}
        row.update(self._uncertainty_keys(item))    # uncertainty addition
        if item != PLATFORM_ITEM:
            row['part_mass_kg'] = _f(s.mass_kg - self.config.platform_mass_kg)
            part = self.part_inertias(item)
            if part is None:
                row['part_inertia_status'] = 'waiting for a platform series'
            else:
                row['part_inertia_status'] = 'ok'
                row['part_inertia_small_angle_kg_m2'] = _f(part[0])
                row['part_inertia_corrected_kg_m2'] = _f(part[1])
                row['platform_series_index'] = str(self._series[PLATFORM_ITEM].index)
        return row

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
        """Every sensor fault detected so far (sum of :meth:`fault_values` counts)."""
        c = self.counts
        return c.gaps + c.nan_rates + c.saturation_events + c.bias_steps + c.bias_steps_at_rest

    def fault_values(self) -> dict[str, str]:
        """The sensor-fault keys of the estimator's /diagnostics status: ``fault_dropout``
        (gaps > max_gap_s, in a swing or at rest), ``fault_nan`` (NaN/inf rates),
        ``fault_saturation`` (flat-top runs judged saturated), ``fault_bias_step`` (in a sample
        or at rest), ``faults_total``, ``faults_since_last_sample`` and ``last_sample_fault``
        (the latest sample's reason when a fault made it invalid, else '')."""
        c = self.counts
        total = self.fault_total()
        return {'fault_dropout': str(c.gaps), 'fault_nan': str(c.nan_rates),
                'fault_saturation': str(c.saturation_events),
                'fault_bias_step': str(c.bias_steps + c.bias_steps_at_rest),
                'faults_total': str(total),
                'faults_since_last_sample': str(total - self._faults_at_sample),
                'last_sample_fault': self._last_sample_fault}

    def fault_status(self) -> str:
        """'' when no sensor fault touches the current state, else a summary for the status
        message (the node then reports WARN): faults since the latest sample, or a fault made
        the latest sample invalid."""
        v = self.fault_values()
        if v['faults_since_last_sample'] == '0' and not v['last_sample_fault']:
            return ''
        parts = [f'{k[6:]} {v[k]}' for k in ('fault_dropout', 'fault_nan', 'fault_saturation',
                                             'fault_bias_step') if v[k] != '0']
        return 'sensor faults: ' + ', '.join(parts)

    # -- uncertainty addition (pendulum_fit) ------------------------------------------------
    def _uncertainty_keys(self, item: str) -> dict[str, str]:
        """u(I) and the 95 % interval of the exact damped fit (pendulum_fit) of a series, and
        for a part I_i = I_p-i - I_p with u = sqrt(u_p-i^2 + u_p^2) (independent swings)."""
        s = self._series[item]
        if s.fit is None:
            return {}
        f = s.fit
        out = {'period_u_s': _f(f.u_period_s), 'inertia_exact_kg_m2': _f(f.inertia_kg_m2),
               'inertia_corrected_u_kg_m2': _f(f.u_kg_m2),
               'inertia_corrected_ci95_low_kg_m2': _f(f.ci95_low_kg_m2),
               'inertia_corrected_ci95_high_kg_m2': _f(f.ci95_high_kg_m2),
               'damping_ratio': _f(f.zeta)}
        plat = self._series.get(PLATFORM_ITEM)
        if item != PLATFORM_ITEM and plat is not None and plat.fit is not None:
            val = f.inertia_kg_m2 - plat.fit.inertia_kg_m2
            u = math.hypot(f.u_kg_m2, plat.fit.u_kg_m2)
            out.update({'part_inertia_exact_kg_m2': _f(val),
                        'part_inertia_corrected_u_kg_m2': _f(u),
                        'part_inertia_corrected_ci95_low_kg_m2': _f(val - Z95 * u),
                        'part_inertia_corrected_ci95_high_kg_m2': _f(val + Z95 * u)})
        return out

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

    def table_rows(self) -> tuple[dict[str, str], ...]:
        """Table 6 analogue: the latest series of every item (platform first)."""
        order = sorted(self._series, key=lambda i: (i != PLATFORM_ITEM,
                                                    list(self._series).index(i)))
        return tuple(self._row(item) for item in order)

    def reduced_values(self) -> dict[str, str] | None:
        """I_pr (Eq. 26) and I_EP (Eq. 27) from the measured parts, or None before any part
        inertia is known."""
        cat = self.config.catalog
        measured = {p.name: v for p in cat.parts if (v := self.part_inertias(p.name))}
        if not measured:
            return None
        values = {'sprocket_radius_m': _f(cat.sprocket_radius_m),
                  'reducer_ratio': _f(cat.reducer.ratio),
                  'reducer_efficiency': _f(cat.reducer.efficiency)}
        notes = []
        for key, kinds in (('I_pr', _RUNNING_GEAR), ('I_EP', (PartKind.ENGINE_SIDE,))):
            parts = [p for k in kinds for p in cat.of_kind(k)]
            missing = [p.name for p in parts if p.name not in measured]
            values[f'{key}_parts'] = ','.join(p.name for p in parts)
            values[f'{key}_missing'] = ','.join(missing)
            if not parts:
                notes.append(f'{key}: no such parts in the catalog')
                continue
            if missing:
                notes.append(f'{key}: waiting for {", ".join(missing)}')
                continue
            try:
                for which, col in (('', 1), ('_small_angle', 0)):
                    if key == 'I_pr':
                        def groups(kind: PartKind, col: int = col) -> list[WheelGroup]:
                            return [WheelGroup(measured[p.name][col], p.radius_m, p.count)
                                    for p in cat.of_kind(kind)]
                        total = reduce_running_gear(cat.sprocket_radius_m,          # Eq. 26
                                                    *(groups(k) for k in _RUNNING_GEAR))
                    else:
                        total = reduce_engine_side(                                 # Eq. 27
                            [ChainPart(measured[p.name][col] * p.count, p.chain, p.name)
                             for p in parts], cat.reducer)
                    values[f'{key}{which}_kg_m2'] = _f(total)
                notes.append(f'{key} = {float(values[f"{key}_kg_m2"]):.5g} kg m^2')
            except ConfigError as err:
                values.pop(f'{key}_kg_m2', None)
                notes.append(f'{key}: {err}')
        values['status'] = '; '.join(notes)
        return values


@dataclass
class PendulumAnalysis:
    """Everything an offline run produced: events in order, and the final state."""

    events: list[PendulumEvent]
    samples: list[dict[str, str]]
    series: list[dict[str, str]]
    table: tuple[dict[str, str], ...]
    reduced: dict[str, str] | None
    counts: SessionCounts


def analyze_pendulum(messages: Iterable[tuple[str, Any]],
                     config: SessionConfig) -> PendulumAnalysis:
    """Run a session over ``(topic, decoded message)`` pairs in stamp order (e.g. from a bag;
    topics other than :data:`INPUT_TOPICS` are skipped) and return what it found."""
    session = PendulumSession(config)
    events: list[PendulumEvent] = []
    for topic, msg in messages:
        events += session.feed(topic, msg)
    events += session.finish()
    return PendulumAnalysis(events,
                            [e.values for e in events if e.kind is PendulumEventKind.SAMPLE],
                            [e.values for e in events if e.kind is PendulumEventKind.SERIES],
                            session.table_rows(), session.reduced_values(), session.counts)
