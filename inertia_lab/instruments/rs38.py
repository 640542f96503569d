"""RS-38 incremental encoder on the drive sprocket: quadrature counting and sampling.

An incremental encoder with ``pulses_per_rev`` lines, decoded ×4 (both edges of both
channels), counts ``4 · pulses_per_rev`` per revolution. The acquisition samples the counter at
``rate_hz``; the reported position is the count times the resolution and the reported speed is
the count difference over the sample interval (what a frequency meter / counter card gives).
Optional sampling-instant jitter models an irregular acquisition clock: the sample is taken,
and stamped, at the jittered instant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inertia_lab.errors import ConfigError

__all__ = ['EncoderConfig', 'EncoderSample', 'RS38Encoder', 'count_resolution_rad']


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
    """

    pulses_per_rev: int = 1024
    rate_hz: float = 100.0
    jitter_s: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.pulses_per_rev, int) and self.pulses_per_rev >= 1):
            raise ConfigError(f'`pulses_per_rev` must be an integer >= 1, got '
                              f'{self.pulses_per_rev!r}')
        if not self.rate_hz > 0:
            raise ConfigError(f'`rate_hz` must be > 0, got {self.rate_hz!r}')
        if not 0 <= self.jitter_s < 1 / (3 * self.rate_hz):
            raise ConfigError(f'`jitter_s` must be in [0, {1 / (3 * self.rate_hz):g}), '
                              f'got {self.jitter_s!r}')

    @property
    def resolution_rad(self) -> float:
        """Angle per count (rad)."""
        return count_resolution_rad(self.pulses_per_rev)

    @property
    def period_ns(self) -> int:
        """Nominal sampling period (ns)."""
        return round(1e9 / self.rate_hz)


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

    def counts(self, angle_rad: NDArray[np.float64]) -> NDArray[np.int64]:
        """Quadrature counts of true angles (floor quantisation: the count changes at edges)."""
        # A tiny offset keeps exact multiples (such as the rest angle 0) from flickering.
        return np.floor(np.asarray(angle_rad) / self.config.resolution_rad + 1e-9).astype(
            np.int64)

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
