"""RS-38 incremental encoder on the drive sprocket: quadrature counting and sampling.

An incremental encoder with ``pulses_per_rev`` lines, decoded ×4 (both edges of both
channels), counts ``4 · pulses_per_rev`` per revolution. The acquisition samples the counter at
``rate_hz``; the reported position is the count times the resolution and the reported speed is
the count difference over the sample interval (what a frequency meter / counter card gives).
Optional sampling-instant jitter models an irregular acquisition clock: the sample is taken,
and stamped, at the jittered instant.

Systematic errors (all 0 by default, and then without any effect, bit for bit):

- eccentricity (a misaligned coupling, an eccentric code disc): the encoder reads the angle
  θ_m = θ + e·q·sin(θ + φ) + e2·q·sin(2θ + φ2) (:meth:`RS38Encoder.measured_angle`);
- line (graduation) error: edge k of the 4 · pulses_per_rev edges per revolution sits at
  (k + δ_{k mod N})·q, δ drawn once from N(0, σ) with a generator of its own
  (:func:`line_edge_errors`), clipped to ±0.45 count; the count is the index of the last edge
  passed (:meth:`RS38Encoder.counts`);
- acquisition clock drift: the clock runs fast by d ppm, a sample stamped s is really taken
  at t0 + (s − t0)/(1 + d·1e-6), t0 the stamp of the encoder's first sample
  (:meth:`RS38Encoder.true_instants_ns`); the stamp published is s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inertia_lab.errors import ConfigError

__all__ = ['EncoderConfig', 'EncoderSample', 'LINE_ERROR_CLIP_COUNTS', 'RS38Encoder',
           'count_resolution_rad', 'line_edge_errors']

#: Bound (counts) of the edge position errors δ: the edges stay in order.
LINE_ERROR_CLIP_COUNTS = 0.45


def count_resolution_rad(pulses_per_rev: int, quadrature: int = 4) -> float:
    """Angle of one count (rad): 2π / (quadrature · pulses_per_rev)."""
    return 2 * math.pi / (quadrature * pulses_per_rev)


@dataclass(frozen=True)
class EncoderConfig:
    """RS-38 settings.

    Attributes:
        pulses_per_rev: Lines per revolution (≥ 1); counted ×4 in quadrature.
        rate_hz: Sampling rate (Hz), > 0.
        jitter_s: Standard deviation of the sampling instant (s), ≥ 0, < a third of a period.
        eccentricity_counts: Amplitude e (counts) of the once-per-revolution angle error
            e·q·sin(θ + φ), in [0, 64).
        eccentricity_phase_rad: Its phase φ (rad), in [-π, π].
        eccentricity2_counts: Amplitude e2 (counts) of the twice-per-revolution angle error
            e2·q·sin(2θ + φ2), in [0, 64).
        eccentricity2_phase_rad: Its phase φ2 (rad), in [-π, π].
        line_error_counts: Standard deviation σ (counts) of the position error of each edge of
            the code disc, in [0, 0.15].
        line_error_seed: Seed (≥ 0) of the generator of the edge errors (its own; the jitter's
            generator is not drawn from).
        clock_drift_ppm: The acquisition clock runs fast by d (ppm, parts per million), in
            [-1000, 1000].
    """

    pulses_per_rev: int = 1024
    rate_hz: float = 100.0
    jitter_s: float = 0.0
    eccentricity_counts: float = 0.0
    eccentricity_phase_rad: float = 0.0
    eccentricity2_counts: float = 0.0
    eccentricity2_phase_rad: float = 0.0
    line_error_counts: float = 0.0
    line_error_seed: int = 0
    clock_drift_ppm: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.pulses_per_rev, int) and self.pulses_per_rev >= 1):
            raise ConfigError(f'`pulses_per_rev` must be an integer >= 1, got '
                              f'{self.pulses_per_rev!r}')
        if not self.rate_hz > 0:
            raise ConfigError(f'`rate_hz` must be > 0, got {self.rate_hz!r}')
        if not 0 <= self.jitter_s < 1 / (3 * self.rate_hz):
            raise ConfigError(f'`jitter_s` must be in [0, {1 / (3 * self.rate_hz):g}), '
                              f'got {self.jitter_s!r}')
        for name in ('eccentricity_counts', 'eccentricity2_counts'):
            _check_range(name, getattr(self, name), 0.0, 64.0, '[0, 64) counts', high_open=True)
        for name in ('eccentricity_phase_rad', 'eccentricity2_phase_rad'):
            _check_range(name, getattr(self, name), -math.pi, math.pi, '[-pi, pi] rad')
        _check_range('line_error_counts', self.line_error_counts, 0.0, 0.15, '[0, 0.15] counts')
        seed = self.line_error_seed
        if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
            raise ConfigError(f'`line_error_seed` must be an integer in [0, inf), got '
                              f'{self.line_error_seed!r}')
        _check_range('clock_drift_ppm', self.clock_drift_ppm, -1000.0, 1000.0,
                     '[-1000, 1000] ppm')

    @property
    def resolution_rad(self) -> float:
        """Angle per count (rad)."""
        return count_resolution_rad(self.pulses_per_rev)

    @property
    def period_ns(self) -> int:
        """Nominal sampling period (ns)."""
        return round(1e9 / self.rate_hz)


def _check_range(name: str, value: object, low: float, high: float, shown: str,
                 high_open: bool = False) -> None:
    """Raise :class:`ConfigError` naming ``name`` unless ``value`` is a number in the range
    (``shown``: the range as the message gives it)."""
    inside = (isinstance(value, (int, float)) and not isinstance(value, bool)
              and low <= value <= high and not (high_open and value == high))
    if not inside:
        raise ConfigError(f'`{name}` must be a number in {shown}, got {value!r}')


def line_edge_errors(pulses_per_rev: int, sigma_counts: float, seed: int) -> NDArray[np.float64]:
    """Position errors δ_k (counts) of the 4 · ``pulses_per_rev`` edges of one revolution:
    N(0, ``sigma_counts``) from ``np.random.default_rng(seed)``, clipped to
    ±:data:`LINE_ERROR_CLIP_COUNTS`."""
    rng = np.random.default_rng(seed)
    return np.clip(rng.normal(0.0, sigma_counts, size=4 * pulses_per_rev),
                   -LINE_ERROR_CLIP_COUNTS, LINE_ERROR_CLIP_COUNTS)


@dataclass(frozen=True)
class EncoderSample:
    """What the encoder reports at one sampling instant.

    Attributes:
        stamp_ns: Sampling instant (ns of lab time).
        count: Accumulated quadrature count.
        position_rad: count · resolution (rad).
        velocity_rad_s: (Δcount · resolution) / Δt over the last interval (rad/s).
    """

    stamp_ns: int
    count: int
    position_rad: float
    velocity_rad_s: float


class RS38Encoder:
    """Counts and samples a true angle; stateful across calls (the counter is never reset).

    Args:
        config: Encoder settings.
        rng: Random generator for the sampling jitter.
    """

    def __init__(self, config: EncoderConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self._last_count: int | None = None
        self._last_stamp_ns: int | None = None
        #: Edge position errors δ (counts) of one revolution; None without line error.
        self.edge_errors: NDArray[np.float64] | None = None
        if config.line_error_counts != 0:
            self.edge_errors = line_edge_errors(config.pulses_per_rev, config.line_error_counts,
                                                config.line_error_seed)
        #: The stamp t0 (ns) of the first sample, once known (clock drift only).
        self.first_stamp_ns: int | None = None

    def measured_angle(self, angle_rad: NDArray[np.float64]) -> NDArray[np.float64]:
        """The angle the disc presents for true angles θ (rad): θ + e·q·sin(θ + φ) +
        e2·q·sin(2θ + φ2); θ itself (the same array) without eccentricity."""
        cfg = self.config
        q = cfg.resolution_rad
        theta = np.asarray(angle_rad)
        measured = theta
        if cfg.eccentricity_counts != 0:
            measured = measured + cfg.eccentricity_counts * q * np.sin(
                theta + cfg.eccentricity_phase_rad)
        if cfg.eccentricity2_counts != 0:
            measured = measured + cfg.eccentricity2_counts * q * np.sin(
                2 * theta + cfg.eccentricity2_phase_rad)
        return measured

    def counts(self, angle_rad: NDArray[np.float64]) -> NDArray[np.int64]:
        """Quadrature counts of true angles (floor quantisation: the count changes at edges).

        With eccentricity the disc's angle :meth:`measured_angle` is counted; with line error
        the count is the largest k whose edge (k + δ_{k mod N})·q has been passed (δ =
        :attr:`edge_errors`, N = 4 · pulses_per_rev), which differs from the ideal floor by
        at most 1 (at the angle 0 it is -1 if edge 0 lies beyond it, δ_0 > 0).
        """
        # A tiny offset keeps exact multiples (such as the rest angle 0) from flickering.
        x = self.measured_angle(angle_rad) / self.config.resolution_rad + 1e-9
        if self.edge_errors is None:
            return np.floor(x).astype(np.int64)
        delta = self.edge_errors
        n = np.floor(x).astype(np.int64)
        frac = x - n
        # |δ| < 0.5: edge n - 1 is passed, edge n + 2 is not; edges n and n + 1 may be
        i = np.mod(n, delta.size)
        passed_n = delta[i] <= frac
        passed_next = 1.0 + delta[np.mod(i + 1, delta.size)] <= frac
        counts: NDArray[np.int64] = n - 1 + passed_n.astype(np.int64) + passed_next.astype(
            np.int64)
        return counts

    def true_instants_ns(self, stamps_ns: NDArray[np.int64]) -> NDArray[np.int64]:
        """The instants (ns of lab time) at which samples stamped ``stamps_ns`` are really
        taken: t0 + (s − t0)/(1 + d·1e-6), rounded to the ns, t0 the first stamp this encoder
        was given (:attr:`first_stamp_ns`, its first sample's); the stamps themselves (the same
        array) without clock drift."""
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        drift = self.config.clock_drift_ppm
        if drift == 0:
            return stamps
        if self.first_stamp_ns is None:
            if stamps.size == 0:
                return stamps
            self.first_stamp_ns = int(stamps.flat[0])
        t0 = self.first_stamp_ns
        true: NDArray[np.int64] = t0 + np.round((stamps - t0) / (1.0 + drift * 1e-6)).astype(
            np.int64)
        return true

    def sampling_instants_ns(self, nominal_ns: NDArray[np.int64]) -> NDArray[np.int64]:
        """Jittered sampling instants for nominal instants (ns)."""
        if self.config.jitter_s == 0.0:
            return np.asarray(nominal_ns, dtype=np.int64)
        jitter = self._rng.normal(0.0, self.config.jitter_s * 1e9, size=len(nominal_ns))
        return np.asarray(nominal_ns, dtype=np.int64) + np.round(jitter).astype(np.int64)

    def sample(self, stamps_ns: NDArray[np.int64],
               angle_rad: NDArray[np.float64]) -> list[EncoderSample]:
        """Turn true angles at ``stamps_ns`` into encoder samples (in order)."""
        q = self.config.resolution_rad
        out: list[EncoderSample] = []
        for stamp, count in zip(stamps_ns.tolist(), self.counts(angle_rad).tolist()):
            if self._last_count is None or self._last_stamp_ns is None:
                velocity = 0.0
            else:
                velocity = (count - self._last_count) * q / ((stamp - self._last_stamp_ns) * 1e-9)
            out.append(EncoderSample(stamp, count, count * q, velocity))
            self._last_count, self._last_stamp_ns = count, stamp
        return out
