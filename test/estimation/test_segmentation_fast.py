"""The optimised per-sample pieces give exactly (bit for bit) what the straightforward code
gave: the batched landing-kink search, the incremental running median of the sample screen."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest

from inertia_lab.estimation import segmentation
from inertia_lab.estimation.segmentation import SampleScreen, locate_kink


def _locate_kink_reference(t_s, theta, min_side=5):  # type: ignore[no-untyped-def]
    """The original one-lstsq-per-candidate search."""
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


@pytest.mark.parametrize('n', [13, 14, 30, 64, 73, 138, 200, 401])
def test_batched_kink_search_is_bit_identical(n: int) -> None:
    rng = np.random.default_rng(n)
    q = 2 * math.pi / 4096
    for trial in range(4):
        t = 1700.0 + np.arange(n) * 0.01 + rng.uniform(0, 1e-4, n) * (trial % 2)
        tl = t[0] + rng.uniform(0.2, 0.8) * (t[-1] - t[0])
        w0, e1, e2 = rng.uniform(1, 30), rng.uniform(1, 10), -rng.uniform(1, 20)
        u = t - t[0]
        ul = tl - t[0]
        theta = np.where(u < ul, w0 * u + 0.5 * e1 * u * u,
                         w0 * ul + 0.5 * e1 * ul * ul + (w0 + e1 * ul) * (u - ul)
                         + 0.5 * e2 * (u - ul) ** 2)
        if trial >= 2:
            theta = np.round(theta / q) * q          # quantised like the encoder
        ts, th = list(t), list(theta)
        got = locate_kink(ts, th)
        want = _locate_kink_reference(ts, th)
        assert got[0] == want[0]
        assert (math.isnan(got[1]) and math.isnan(want[1])) or got[1] == want[1]


def test_kink_search_falls_back_without_the_gufunc(monkeypatch: pytest.MonkeyPatch) -> None:
    t = [0.01 * i for i in range(50)]
    th = [min(x, 0.3) * 5 + 0.5 * x * x for x in t]
    fast = locate_kink(t, th)
    monkeypatch.setattr(segmentation, '_LSTSQ', None)
    assert locate_kink(t, th) == fast == _locate_kink_reference(t, th)


def test_running_median_matches_sorting() -> None:
    rng = np.random.default_rng(1)
    screen = SampleScreen(1e9)                          # no gaps: every interval counts
    window: deque[int] = deque(maxlen=31)
    stamp = 10
    assert screen.screen(stamp, 0.0, 0.0) is None      # the first sample: no interval yet
    for i in range(3000):
        dt = int(rng.choice([10, 10, 10, 11, 9, 25, 3])) if i % 400 < 300 else 10
        stamp += dt
        assert screen.screen(stamp, 0.0, 0.0) is None
        window.append(dt)
        if len(window) >= 5:
            assert screen.median_interval_ns == sorted(window)[len(window) // 2]
        else:
            assert screen.median_interval_ns == 0
