"""Once- and twice-per-revolution error of an encoder's angle, as linear terms of a fit.

An eccentric code disc or a misaligned coupling makes an incremental encoder read
θ_m = θ + Σ_j A_j sin(jθ + φ_j) (rad) instead of the sprocket's angle θ: an error fixed in the
angle, the same in every run (the counter is never reset). Over a fall of less than a
revolution it looks like a change of the motion itself; left out of a fit it biases I and
leaves residuals with structure (a reduced chi-square far above 1) that no noise averages
out. Written as a_j sin(jθ_m) + b_j cos(jθ_m) of the *measured* angle the terms are linear in
the coefficients (the error of evaluating them at θ_m instead of θ is of order A_j², about
10⁻⁵ rad for 3 counts of 2π/4096), so a least-squares fit carries them as extra parameters.

:func:`columns` gives the terms' design columns, :func:`score_chi2` the drop of chi-square
that adding them to a converged fit gives (the Lagrange-multiplier or score test: χ²(2k) under
white noise without the error), :func:`amplitudes` the amplitude A_j (counts) and phase φ_j
(rad) of fitted coefficients. Reference for the test: Seber & Wild, *Nonlinear Regression*
(1989), 5.9.1, the Lagrange-multiplier test of added parameters.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia_lab.errors import ConfigError

__all__ = ['ORDERS', 'amplitudes', 'columns', 'coefficient_names', 'score_chi2']

#: Harmonic orders fitted: once and twice per revolution.
ORDERS: tuple[int, ...] = (1, 2)

F64 = NDArray[np.float64]


def coefficient_names(orders: Sequence[int] = ORDERS) -> tuple[str, ...]:
    """Parameter names of the terms: ``a1``, ``b1``, ``a2``, ``b2`` (sine, cosine per order)."""
    return tuple(f'{k}{j}' for j in orders for k in ('a', 'b'))


def columns(angle_rad: ArrayLike, direction: float = 1.0,
            orders: Sequence[int] = ORDERS) -> F64:
    """Design columns (n, 2·len(orders)): ``direction`` · (sin jθ_m, cos jθ_m) per order j.

    Args:
        angle_rad: Measured angle θ_m of each sample (rad), in the encoder's own frame
            (count × resolution, not relative to a rest).
        direction: +1 or −1: the sign of the fall direction, in which positions are fitted.
    """
    a = np.asarray(angle_rad, dtype=float)
    if any(int(j) < 1 for j in orders):
        raise ConfigError(f'harmonic orders must be >= 1, got {tuple(orders)!r}')
    out = np.empty((a.size, 2 * len(orders)))
    for i, j in enumerate(orders):
        out[:, 2 * i] = direction * np.sin(j * a)
        out[:, 2 * i + 1] = direction * np.cos(j * a)
    return out


def score_chi2(residual: ArrayLike, added: ArrayLike, basis: ArrayLike) -> tuple[float, F64]:
    """How much adding the columns ``added`` would lower the chi-square of a converged fit.

    Args:
        residual: Weighted residuals r (model − data, divided by σ), shape (n,).
        added: Weighted columns H of the new parameters, shape (n, k).
        basis: Orthonormal basis U of the fit's Jacobian columns, shape (n, p).

    Returns:
        (Δχ², h): Δχ² = rᵀH⊥(H⊥ᵀH⊥)⁻¹H⊥ᵀr with H⊥ = H − U UᵀH, and h = −(H⊥ᵀH⊥)⁻¹H⊥ᵀr,
        the coefficients a linearised refit gives (a starting point). Δχ² is 0 when H⊥
        is singular (the terms are not identifiable from these data).
    """
    r = np.asarray(residual, dtype=float)
    h = np.asarray(added, dtype=float)
    u = np.asarray(basis, dtype=float)
    hp = h - u @ (u.T @ h)
    if np.any(np.linalg.norm(hp, axis=0) <= 1e-6 * np.linalg.norm(h, axis=0)):
        return 0.0, np.zeros(h.shape[1])          # a term the fit's columns already hold
    g = hp.T @ hp
    z = hp.T @ r
    try:
        sol = np.linalg.solve(g, z)
    except np.linalg.LinAlgError:
        return 0.0, np.zeros(h.shape[1])
    if not np.all(np.isfinite(sol)) or np.linalg.cond(g) > 1e12:
        return 0.0, np.zeros(h.shape[1])
    return float(z @ sol), -sol


def amplitudes(coefficients: Sequence[float], resolution_rad: float,
               orders: Sequence[int] = ORDERS) -> dict[str, float]:
    """Amplitude (counts) and phase (rad) per order of fitted (a_j, b_j) (rad):
    a sin jθ + b cos jθ = A sin(jθ + φ), A = hypot(a, b), φ = atan2(b, a). Keys
    ``e<j>_counts`` and ``phase<j>_rad``."""
    if len(coefficients) != 2 * len(orders):
        raise ConfigError(f'{len(coefficients)} coefficients for orders {tuple(orders)}')
    out: dict[str, float] = {}
    for i, j in enumerate(orders):
        a, b = float(coefficients[2 * i]), float(coefficients[2 * i + 1])
        out[f'e{j}_counts'] = math.hypot(a, b) / resolution_rad
        out[f'phase{j}_rad'] = math.atan2(b, a)
    return out
