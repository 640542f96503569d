"""The online fits equal batch numpy least squares, with and without downdates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.estimation.line_fit import RecursiveLineFit, RecursiveQuadraticFit

Q = 2.0 * math.pi / 4096.0


def _samples(n: int = 3000, t0: float = 5000.0, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = t0 + np.arange(n) * 0.01 + rng.uniform(-1e-3, 1e-3, n)
    u = t - t0
    theta = 3.0 + 0.5 * u + 0.5 * 0.05 * u * u
    return t, np.floor(theta / Q) * Q


def test_line_fit_after_adds_and_removes_equals_batch_least_squares():
    t, y = _samples()
    v = np.diff(y) / np.diff(t) + np.random.default_rng(2).normal(0.0, 0.05, t.size - 1)
    t = t[1:]
    fit = RecursiveLineFit()
    for a, b in zip(t, v):
        fit.add(float(a), float(b))
    for a, b in zip(t[:700], v[:700]):
        fit.remove(float(a), float(b))
    tt, vv = t[700:], v[700:]
    tc = tt - tt.mean()
    slope, icpt = np.polyfit(tc, vv, 1)
    res = vv - (icpt + slope * tc)
    s = math.sqrt(res @ res / (vv.size - 2))
    sst = ((vv - vv.mean()) ** 2).sum()
    assert fit.n == vv.size
    assert fit.slope == pytest.approx(slope, rel=1e-9)
    assert fit.value_at(float(tt.mean())) == pytest.approx(icpt, rel=1e-9)
    assert fit.residual_se == pytest.approx(s, rel=1e-9)
    assert fit.slope_se == pytest.approx(s / math.sqrt(tc @ tc), rel=1e-9)
    assert fit.r2 == pytest.approx(1.0 - res @ res / sst, rel=1e-9)
    assert fit.c_cor == pytest.approx(np.corrcoef(tt, vv)[0, 1], rel=1e-9)
    assert fit.se_pct == pytest.approx(100.0 * s / np.abs(vv).mean(), rel=1e-9)


def test_quadratic_fit_after_adds_and_removes_equals_batch_least_squares():
    t, y = _samples()
    fit = RecursiveQuadraticFit()
    for a, b in zip(t, y):
        fit.add(float(a), float(b))
    for a, b in zip(t[:500], y[:500]):
        fit.remove(float(a), float(b))
    tt, yy = t[500:], y[500:]
    tm = float(tt.mean())
    x = np.column_stack([np.ones(tt.size), tt - tm, (tt - tm) ** 2])
    beta, *_ = np.linalg.lstsq(x, yy, rcond=None)
    res = yy - x @ beta
    s = math.sqrt(res @ res / (yy.size - 3))
    cov = s * s * np.linalg.inv(x.T @ x)
    assert fit.acceleration == pytest.approx(2.0 * beta[2], rel=1e-9)
    assert fit.velocity_at(tm) == pytest.approx(beta[1], rel=1e-9)
    assert fit.value_at(tm) == pytest.approx(beta[0], rel=1e-9)
    assert fit.residual_se == pytest.approx(s, rel=1e-9)
    assert fit.acceleration_se == pytest.approx(2.0 * math.sqrt(cov[2, 2]), rel=1e-9)
    assert fit.velocity_se_at(tm) == pytest.approx(math.sqrt(cov[1, 1]), rel=1e-9)
    assert fit.r2 == pytest.approx(1.0 - res @ res / ((yy - yy.mean()) ** 2).sum(), rel=1e-12)


def test_quadratic_coefficients_match_polyfit_in_the_callers_time():
    t, y = _samples(n=400, t0=100.0)
    fit = RecursiveQuadraticFit()
    for a, b in zip(t, y):
        fit.add(float(a), float(b))
    c2, c1, c0 = np.polyfit(t, y, 2)
    got = fit.coefficients
    assert got[2] == pytest.approx(c2, rel=1e-7)
    assert got[1] == pytest.approx(c1, rel=1e-7)
    assert got[0] == pytest.approx(c0, rel=1e-7)


def test_fits_report_nan_until_enough_points_and_reset_when_emptied():
    line, quad = RecursiveLineFit(), RecursiveQuadraticFit()
    assert math.isnan(line.slope) and math.isnan(quad.acceleration)
    line.add(1.0, 2.0)
    line.remove(1.0, 2.0)
    assert line.n == 0
    for k in range(3):
        line.add(10.0 + k, 2.0 * k)
    assert line.slope == pytest.approx(2.0, rel=1e-12)
    assert math.isnan(line.slope_se) is False
