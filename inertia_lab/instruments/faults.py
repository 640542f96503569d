"""Sensor-fault injection for the simulated instruments. Pure: no ROS;
randomness only from a ``numpy.random.Generator``, so a seed gives the same faults every time.

The faults act on what an instrument produces, in the order a real fault would:

* RS-38 encoder (:class:`EncoderFaults`, :class:`EncoderFaultInjector`):
  the *counter* (``stuck_counts``: the count freezes for ``stuck_s``; ``count_jump``: the
  count gains ``jump_counts`` at once and keeps the offset) acts on the angle before it is
  counted, so the counter card's differenced velocity follows the faulty counts, as a real card
  would; the *link* (``dropout``: no messages for ``dropout_s``; ``stamp_jitter``: the
  header stamp, not the sampling instant, is off by N(0, ``stamp_jitter_s``); ``out_of_order``:
  a message goes out after its successor; ``duplicate``: a message goes out twice) acts on the
  messages.
* 3DM-GX1 (:class:`ImuFaults`, :class:`ImuFaultInjector`): ``bias_step`` (gyro z gains
  ``bias_step_rad_s``), ``saturation`` (every gyro axis clipped to +-``saturation_rad_s``;
  the default is the sensor's range, 300 deg/s, so it never clips the pendulum), ``nan``
  (``nan_samples`` consecutive samples whose gyro reads NaN), ``dropout`` (no messages for
  ``dropout_s``).

Time-placed faults (``*_at_s``) are in seconds after the latest *release* (the drop's for the
rig, the swing's for the pendulum: ``origin_ns``), so each run meets them at the same point;
before the first release there are none. A one-shot fault (count jump, NaN burst) happens once
per release; a bias step holds from ``bias_step_at_s`` after a release until the next release.
Probabilistic faults (out-of-order, duplicate) and stamp jitter act on the whole stream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import cast

import numpy as np
from numpy.typing import NDArray

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.rs38 import EncoderSample

__all__ = ['ENCODER_FAULT_KINDS', 'GX1_GYRO_RANGE_RAD_S', 'IMU_FAULT_KINDS', 'EncoderFaults',
           'EncoderFaultInjector', 'ImuFaults', 'ImuFaultInjector']

#: The 3DM-GX1 gyro range, +-300 deg/s, in rad/s.
GX1_GYRO_RANGE_RAD_S = math.radians(300.0)

#: Encoder fault kinds, as named in the injector's counters and the README.
ENCODER_FAULT_KINDS: tuple[str, ...] = ('dropout', 'stuck_counts', 'count_jump', 'stamp_jitter',
                                        'out_of_order', 'duplicate')
#: IMU fault kinds.
IMU_FAULT_KINDS: tuple[str, ...] = ('dropout', 'saturation', 'bias_step', 'nan')

_NS = 1_000_000_000


def _check(name: str, value: float, ok: bool, allowed: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or not ok:
        raise ConfigError(f'fault_{name} = {value!r} is invalid; allowed: {allowed}')


def _window(t_rel: NDArray[np.float64], at_s: float, duration_s: float) -> NDArray[np.bool_]:
    """Samples with at_s <= t_rel < at_s + duration_s (t_rel NaN: none)."""
    if duration_s <= 0.0:
        return np.zeros(t_rel.shape, dtype=bool)
    with np.errstate(invalid='ignore'):
        return (t_rel >= at_s) & (t_rel < at_s + duration_s)


def _t_rel(stamps_ns: NDArray[np.int64], origin_ns: int | None) -> NDArray[np.float64]:
    """Seconds after ``origin_ns`` (NaN everywhere without an origin)."""
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    if origin_ns is None:
        return np.full(stamps.shape, math.nan)
    return cast('NDArray[np.float64]', (stamps - int(origin_ns)) * 1e-9)


@dataclass(frozen=True)
class EncoderFaults:
    """Faults of the RS-38 and its link (default: none). Times in s after each release.

    Attributes:
        dropout_at_s, dropout_s: No message leaves the instrument for ``dropout_s`` (s) from
            ``dropout_at_s`` (s) after each release (0 = no dropout).
        stuck_at_s, stuck_s: The count stays at its value for ``stuck_s`` (s) from
            ``stuck_at_s`` after each release, then resumes at the true count (0 = none).
        jump_at_s, jump_counts: At ``jump_at_s`` after each release the count gains
            ``jump_counts`` counts (signed, kept from then on; 0 = none).
        stamp_jitter_s: Standard deviation (s) of a random error of the header stamp (the
            sample is still taken on the grid); 0 = none.
        swap_probability: Probability that a message is sent after its successor, in [0, 0.5].
        duplicate_probability: Probability that a message is sent twice, in [0, 0.5].
        swap_indices, duplicate_indices: The same at given sample indices (0 = the first sample
            the injector sees), for tests.
    """

    dropout_at_s: float = 0.0
    dropout_s: float = 0.0
    stuck_at_s: float = 0.0
    stuck_s: float = 0.0
    jump_at_s: float = 0.0
    jump_counts: int = 0
    stamp_jitter_s: float = 0.0
    swap_probability: float = 0.0
    duplicate_probability: float = 0.0
    swap_indices: tuple[int, ...] = ()
    duplicate_indices: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        for name in ('dropout_at_s', 'dropout_s', 'stuck_at_s', 'stuck_s', 'jump_at_s'):
            _check(name, getattr(self, name), getattr(self, name) >= 0, '>= 0 s')
        if isinstance(self.jump_counts, bool) or not isinstance(self.jump_counts, int):
            raise ConfigError(f'fault_jump_counts = {self.jump_counts!r} is invalid; allowed: '
                              'an integer')
        _check('stamp_jitter_s', self.stamp_jitter_s, 0 <= self.stamp_jitter_s <= 0.1,
               '[0, 0.1] s')
        for name in ('swap_probability', 'duplicate_probability'):
            _check(name, getattr(self, name), 0 <= getattr(self, name) <= 0.5, '[0, 0.5]')

    @property
    def active(self) -> tuple[str, ...]:
        """The kinds of fault this configuration injects."""
        on = {'dropout': self.dropout_s > 0, 'stuck_counts': self.stuck_s > 0,
              'count_jump': self.jump_counts != 0, 'stamp_jitter': self.stamp_jitter_s > 0,
              'out_of_order': self.swap_probability > 0 or bool(self.swap_indices),
              'duplicate': self.duplicate_probability > 0 or bool(self.duplicate_indices)}
        return tuple(k for k in ENCODER_FAULT_KINDS if on[k])


class EncoderFaultInjector:
    """Applies :class:`EncoderFaults` to consecutive chunks of an encoder's output.

    Use :meth:`angles` on the true angles before :meth:`RS38Encoder.sample` (counter faults),
    then :meth:`deliver` on its samples (link faults); :meth:`flush` at the end returns a
    message still held back for a swap. :attr:`injected` counts what was done, per kind
    (messages withheld, stuck samples, jumps, jittered stamps, swaps, duplicates).

    Args:
        faults: What to inject.
        rng: Generator of the random faults (jitter, swaps, duplicates).
        resolution_rad: Angle of one count (rad).
    """

    def __init__(self, faults: EncoderFaults, rng: np.random.Generator,
                 resolution_rad: float) -> None:
        self.faults = faults
        self._rng = rng
        self._q = float(resolution_rad)
        self._offset_rad = 0.0
        self._jump_origin: int | None = None        # release whose jump was applied
        self._hold: tuple[int, float] | None = None  # (origin, held angle) while stuck
        self._index = 0
        self._held: EncoderSample | None = None
        self._swap_idx = frozenset(faults.swap_indices)
        self._dup_idx = frozenset(faults.duplicate_indices)
        self.injected = dict.fromkeys(ENCODER_FAULT_KINDS, 0)

    def angles(self, stamps_ns: NDArray[np.int64], angle_rad: NDArray[np.float64],
               origin_ns: int | None) -> NDArray[np.float64]:
        """The angles the counter counts (rad): true angles with the jump offset, held while
        the counter is stuck. ``origin_ns``: the latest release (None: none yet)."""
        f = self.faults
        out = np.array(angle_rad, dtype=float, copy=True)
        t_rel = _t_rel(stamps_ns, origin_ns)
        offset = np.full(out.shape, self._offset_rad)
        if f.jump_counts and origin_ns is not None and self._jump_origin != origin_ns:
            with np.errstate(invalid='ignore'):
                hit = np.nonzero(t_rel >= f.jump_at_s)[0]
            if hit.size:
                self._offset_rad += f.jump_counts * self._q
                self._jump_origin = origin_ns
                offset[hit[0]:] = self._offset_rad
                self.injected['count_jump'] += 1
        out += offset
        stuck = _window(t_rel, f.stuck_at_s, f.stuck_s)
        for i in np.nonzero(stuck)[0].tolist():
            if self._hold is None or self._hold[0] != origin_ns:
                self._hold = (int(origin_ns), float(out[i]))  # type: ignore[arg-type]
            out[i] = self._hold[1]
        self.injected['stuck_counts'] += int(stuck.sum())
        return out

    def deliver(self, samples: list[EncoderSample],
                origin_ns: int | None) -> list[EncoderSample]:
        """The messages that leave the instrument for ``samples`` (in sending order)."""
        f = self.faults
        if not samples:
            return []
        stamps = np.fromiter((s.stamp_ns for s in samples), dtype=np.int64, count=len(samples))
        lost = _window(_t_rel(stamps, origin_ns), f.dropout_at_s, f.dropout_s)
        n = len(samples)
        jitter = (np.round(self._rng.normal(0.0, f.stamp_jitter_s * 1e9, n)).astype(np.int64)
                  if f.stamp_jitter_s > 0 else None)
        swap = self._rng.random(n) < f.swap_probability if f.swap_probability > 0 else None
        dup = (self._rng.random(n) < f.duplicate_probability
               if f.duplicate_probability > 0 else None)
        out: list[EncoderSample] = []
        for i, s in enumerate(samples):
            k = self._index
            self._index += 1
            if lost[i]:
                self.injected['dropout'] += 1
                continue
            if jitter is not None:
                s = replace(s, stamp_ns=s.stamp_ns + int(jitter[i]))
                self.injected['stamp_jitter'] += 1
            copies = 2 if (dup is not None and dup[i]) or k in self._dup_idx else 1
            self.injected['duplicate'] += copies - 1
            if self._held is not None:
                out.extend([s] * copies)
                out.append(self._held)
                self._held = None
                self.injected['out_of_order'] += 1
            elif (swap is not None and swap[i]) or k in self._swap_idx:
                self._held = s                 # sent after the next one
                if copies == 2:
                    out.append(s)
            else:
                out.extend([s] * copies)
        return out

    def flush(self) -> list[EncoderSample]:
        """A message held back for a swap that had no successor (end of the stream)."""
        held, self._held = self._held, None
        return [] if held is None else [held]


@dataclass(frozen=True)
class ImuFaults:
    """Faults of the 3DM-GX1 and its link (default: none). Times in s after each release.

    Attributes:
        dropout_at_s, dropout_s: No message for ``dropout_s`` (s) from ``dropout_at_s``.
        saturation_rad_s: Every gyro axis is clipped to +-this (rad/s); the default is the
            sensor's range (300 deg/s), which the pendulum never reaches.
        bias_step_at_s, bias_step_rad_s: Gyro z reads ``bias_step_rad_s`` (rad/s, signed)
            more from ``bias_step_at_s`` after each release until the next release (0 = none).
        nan_at_s, nan_samples: ``nan_samples`` consecutive samples from ``nan_at_s`` after
            each release read NaN on every gyro axis (0 = none).
    """

    dropout_at_s: float = 0.0
    dropout_s: float = 0.0
    saturation_rad_s: float = GX1_GYRO_RANGE_RAD_S
    bias_step_at_s: float = 0.0
    bias_step_rad_s: float = 0.0
    nan_at_s: float = 0.0
    nan_samples: int = 0

    def __post_init__(self) -> None:
        for name in ('dropout_at_s', 'dropout_s', 'bias_step_at_s', 'nan_at_s'):
            _check(name, getattr(self, name), getattr(self, name) >= 0, '>= 0 s')
        _check('gyro_saturation_rad_s', self.saturation_rad_s,
               0 < self.saturation_rad_s <= 100, '(0, 100] rad/s')
        _check('bias_step_rad_s', self.bias_step_rad_s, abs(self.bias_step_rad_s) <= 5,
               '[-5, 5] rad/s')
        if isinstance(self.nan_samples, bool) or not isinstance(self.nan_samples, int) or \
                self.nan_samples < 0:
            raise ConfigError(f'fault_nan_samples = {self.nan_samples!r} is invalid; allowed: '
                              'an integer >= 0')

    @property
    def active(self) -> tuple[str, ...]:
        """The kinds of fault this configuration injects (saturation: only below the sensor's
        own range)."""
        on = {'dropout': self.dropout_s > 0,
              'saturation': self.saturation_rad_s < GX1_GYRO_RANGE_RAD_S,
              'bias_step': self.bias_step_rad_s != 0, 'nan': self.nan_samples > 0}
        return tuple(k for k in IMU_FAULT_KINDS if on[k])


class ImuFaultInjector:
    """Applies :class:`ImuFaults` to consecutive chunks of 3DM-GX1 gyro readings.

    :attr:`injected` counts per kind: samples withheld, samples clipped, samples with the bias
    step, NaN samples.
    """

    def __init__(self, faults: ImuFaults) -> None:
        self.faults = faults
        self._nan_origin: int | None = None
        self._nan_left = 0
        self.injected = dict.fromkeys(IMU_FAULT_KINDS, 0)

    def apply(self, stamps_ns: NDArray[np.int64], gyro_rad_s: NDArray[np.float64],
              origin_ns: int | None) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
        """(mask of the samples that are sent, faulty gyro readings (n, 3) rad/s) for readings
        at ``stamps_ns``; ``origin_ns`` the latest release (None: none yet)."""
        f = self.faults
        gyro = np.array(gyro_rad_s, dtype=float, copy=True)
        t_rel = _t_rel(stamps_ns, origin_ns)
        if f.bias_step_rad_s:
            with np.errstate(invalid='ignore'):
                step = t_rel >= f.bias_step_at_s
            gyro[step, 2] += f.bias_step_rad_s
            self.injected['bias_step'] += int(step.sum())
        clipped = np.abs(gyro) > f.saturation_rad_s
        if clipped.any():
            np.clip(gyro, -f.saturation_rad_s, f.saturation_rad_s, out=gyro)
            self.injected['saturation'] += int(clipped.any(axis=1).sum())
        if f.nan_samples and origin_ns is not None:
            if self._nan_origin != origin_ns:
                with np.errstate(invalid='ignore'):
                    hit = np.nonzero(t_rel >= f.nan_at_s)[0]
                if hit.size:
                    self._nan_origin = origin_ns
                    self._nan_left = f.nan_samples
                    start = int(hit[0])
                else:
                    start = gyro.shape[0]
            else:
                start = 0
            if self._nan_left:
                stop = min(gyro.shape[0], start + self._nan_left)
                gyro[start:stop, :] = math.nan
                self._nan_left -= max(0, stop - start)
                self.injected['nan'] += max(0, stop - start)
        keep = ~_window(t_rel, f.dropout_at_s, f.dropout_s)
        self.injected['dropout'] += int((~keep).sum())
        return keep, gyro
