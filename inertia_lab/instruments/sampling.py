"""The sampling grid of an instrument driven by a lab clock that may jump."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ['SampleGrid']


class SampleGrid:
    """Sample instants k · period (ns of lab time) that fall due as lab time advances.

    A faster-than-real-time clock advances in jumps; every instant passed since the last call
    is returned, so an instrument publishes the same samples however the clock jumps. The
    first call starts the grid at the current instant (no samples before the node saw time).

    Args:
        period_ns: Sampling period (ns), > 0.
    """

    def __init__(self, period_ns: int) -> None:
        if period_ns <= 0:
            raise ValueError(f'`period_ns` must be > 0, got {period_ns!r}')
        self.period_ns = int(period_ns)
        self._next_k: int | None = None

    def due(self, now_ns: int) -> NDArray[np.int64]:
        """Indices k of the instants in (last call, now_ns]; empty before lab time starts."""
        if now_ns <= 0:
            return np.empty(0, dtype=np.int64)
        last_k = now_ns // self.period_ns
        if self._next_k is None:
            self._next_k = last_k
        if last_k < self._next_k:
            return np.empty(0, dtype=np.int64)
        ks = np.arange(self._next_k, last_k + 1, dtype=np.int64)
        self._next_k = last_k + 1
        return ks
