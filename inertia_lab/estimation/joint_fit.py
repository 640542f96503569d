"""Gravitational joint fit: one non-linear model over the whole drop, fitted to the counts.

The paper (Alexa et al. 2020, 5.1.2) fits a straight line to the speed of each phase, drops
the non-linear tail of the run-down and assumes the same constant friction in both phases.
This module fits instead the model the rig obeys, over the whole run (tail included)::

    falling (t0 <= t < tL):   (I + m r²) ω̇ = m g r − M_c − c ω
    running down (t >= tL):    I ω̇        = −M_c − c ω       until ω = 0, then at rest

to the encoder *positions* (count × q, in the fall direction), with parameters

* shared by every run of a gear: ``I`` (kg·m²), ``M_c`` (N·m), ``c`` (N·m·s/rad);
* per run: release instant ``t0``, landing instant ``tL`` (s, free: H is not used) and the
  position offset ``b`` (rad: the unknown angle within the rest count, about −q/2 under the
  floor quantisation).

The model is written here from the equations (closed form of both phases, with its analytic
Jacobian); it does not import the simulator (``inertia_lab.physics.rig``), and the tests compare
the two. One run is the special case of :func:`fit_runs` with one element; several runs of one
gear (of one mass or several) are fitted jointly with shared I, M_c, c.

Noise model: each position carries the count quantisation, white with variance q²/12, plus
an optional extra position noise (``position_noise_rad``); the fit is weighted least squares
(:func:`scipy.optimize.least_squares`, ``trf``, analytic Jacobian). The reported covariance
propagates the actual quantisation sawtooth of the fitted trajectory through the linearised fit
for 256 sub-count offsets (the count error is deterministic in the angle and averages better
than white noise over a smooth motion), adds the white part and is scaled by the reduced
chi-square when that exceeds 1. The 95 % intervals come from that propagated distribution
(:func:`coverage_half_width`), which is lighter-tailed than a normal one. ``crb_*`` is the
Cramér–Rao bound of white noise of variance q²/12 (+ extra noise): σ²(JᵀJ)⁻¹.

Identifiability and failures are reported, never hidden (``valid`` False plus ``reason``):
too few samples in a phase, a non-converged fit, a singular or ill-conditioned Jacobian, a
speed range too small to separate M_c from c (|corr(M_c, c)| above ``max_corr``), or an
estimate with a relative standard uncertainty of I above ``max_rel_se``. Callers then keep the
paper's Eq. 22 result, labelled as the fallback.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.angle_harmonics import amplitudes, coefficient_names, columns, \
    score_chi2
from inertia_lab.estimation.gravitational import eq22

__all__ = ['JointFitConfig', 'JointFitResult', 'RunData', 'coverage_half_width', 'drop_model',
           'fit_runs', 'initial_guess', 'prepare_run']

_NS = 1_000_000_000
_SMALL = 1e-2          # |x| below: series of the auxiliary functions
_N_PHASE = 256         # sub-count offsets of the quantisation propagation

F64 = NDArray[np.float64]


# -- auxiliary functions of x = k·t, stable at x → 0 ----------------------------------------
def _safe(x: F64) -> F64:
    return np.where(np.abs(x) < _SMALL, 1.0, x)


def _e1(x: F64) -> F64:
    """E1(x) = (1 − e^{−x}) / x."""
    s = np.abs(x) < _SMALL
    xs = _safe(x)
    series = 1 - x / 2 + x**2 / 6 - x**3 / 24 + x**4 / 120 - x**5 / 720
    return np.where(s, series, -np.expm1(-xs) / xs)


def _f(x: F64) -> F64:
    """F(x) = (x − 1 + e^{−x}) / x²."""
    s = np.abs(x) < _SMALL
    xs = _safe(x)
    series = 0.5 - x / 6 + x**2 / 24 - x**3 / 120 + x**4 / 720 - x**5 / 5040
    return np.where(s, series, (xs + np.expm1(-xs)) / (xs * xs))


def _de1(x: F64) -> F64:
    """E1'(x) = (e^{−x} − E1(x)) / x."""
    s = np.abs(x) < _SMALL
    xs = _safe(x)
    series = -0.5 + x / 3 - x**2 / 8 + x**3 / 30 - x**4 / 144 + x**5 / 840
    return np.where(s, series, (np.exp(-xs) - _e1(xs)) / xs)


def _df(x: F64) -> F64:
    """F'(x) = (E1(x) − 2 F(x)) / x."""
    s = np.abs(x) < _SMALL
    xs = _safe(x)
    series = -1 / 6 + x / 12 - x**2 / 40 + x**3 / 180 - x**4 / 1008 + x**5 / 6720
    return np.where(s, series, (_e1(xs) - 2 * _f(xs)) / xs)


def _stop_duration(w_l: float, beta: float, k2: float) -> float:
    """Run-down duration until ω = 0 (s); ``inf`` when the model never stops."""
    if not w_l > 0:
        return 0.0
    if beta <= 0:
        return math.inf
    y = k2 * w_l / beta
    if y <= -1:
        return math.inf
    ratio = math.log1p(y) / y if abs(y) > 1e-12 else 1 - y / 2
    return (w_l / beta) * ratio


def drop_model(t_s: ArrayLike, inertia: float, coulomb: float, viscous: float, t0_s: float,
               tl_s: float, mass_kg: float, r_m: float, g: float = 9.81,
               jac: bool = False) -> tuple[F64, F64 | None]:
    """Angle θ(t) (rad, fall direction) of the drop model and optionally its Jacobian.

    Args:
        t_s: Times (s, any origin). Before ``t0_s`` the sprocket is at rest at 0.
        inertia, coulomb, viscous: I (kg·m²), M_c (N·m), c (N·m·s/rad).
        t0_s, tl_s: Release and landing instants (s).
        mass_kg, r_m, g: Drop mass, drum radius, gravity (known).
        jac: Also return ∂θ/∂(I, M_c, c, t0, tL), shape (n, 5).

    Returns:
        (θ, J or None).
    """
    t = np.asarray(t_s, dtype=float)
    mr2 = mass_kg * r_m * r_m
    jj = inertia + mr2
    u = (mass_kg * g * r_m - coulomb) / jj         # initial fall acceleration
    k1 = viscous / jj
    beta = coulomb / inertia
    k2 = viscous / inertia
    big_t = tl_s - t0_s
    tau = t - t0_s
    theta = np.zeros_like(t)
    d_u = np.zeros_like(t)
    d_k1 = np.zeros_like(t)
    d_beta = np.zeros_like(t)
    d_k2 = np.zeros_like(t)
    d_t0 = np.zeros_like(t)
    d_tl = np.zeros_like(t)
    fall = (tau > 0) & (t < tl_s)
    down = t >= tl_s
    if np.any(fall):
        tf = tau[fall]
        x = k1 * tf
        ff = _f(x)
        theta[fall] = u * tf * tf * ff
        d_u[fall] = tf * tf * ff
        d_k1[fall] = u * tf**3 * _df(x)
        d_t0[fall] = -u * tf * _e1(x)
    if np.any(down) and big_t > 0:
        xt = np.array([k1 * big_t])
        th_l = float(u * big_t**2 * _f(xt)[0])
        w_l = float(u * big_t * _e1(xt)[0])
        a_l = u * math.exp(-k1 * big_t)
        dthl_du = float(big_t**2 * _f(xt)[0])
        dthl_dk1 = float(u * big_t**3 * _df(xt)[0])
        dwl_du = float(big_t * _e1(xt)[0])
        dwl_dk1 = float(u * big_t**2 * _de1(xt)[0])
        sig_s = _stop_duration(w_l, beta, k2)
        sd = t[down] - tl_s
        rest = sd >= sig_s
        sig = np.minimum(sd, sig_s)
        y = k2 * sig
        e1 = _e1(y)
        ff = _f(y)
        theta[down] = th_l + w_l * sig * e1 - beta * sig * sig * ff
        omega = np.where(rest, 0.0, w_l * np.exp(-y) - beta * sig * e1)
        d_u[down] = dthl_du + dwl_du * sig * e1
        d_k1[down] = dthl_dk1 + dwl_dk1 * sig * e1
        d_beta[down] = -sig * sig * ff
        d_k2[down] = w_l * sig**2 * _de1(y) - beta * sig**3 * _df(y)
        d_t0[down] = -(w_l + a_l * sig * e1)
        d_tl[down] = w_l + a_l * sig * e1 - omega
    if not jac:
        return theta, None
    out = np.empty((t.size, 5))
    out[:, 0] = -d_u * u / jj - d_k1 * k1 / jj - d_beta * beta / inertia - d_k2 * k2 / inertia
    out[:, 1] = -d_u / jj + d_beta / inertia
    out[:, 2] = d_k1 / jj + d_k2 / inertia
    out[:, 3] = d_t0
    out[:, 4] = d_tl
    return theta, out


# -- data -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunData:
    """One run's samples, ready to fit.

    Attributes:
        t_s: Times (s) from ``origin_ns``.
        pos_rad: Positions (rad) in the fall direction, relative to the rest count.
        mass_kg: Drop mass (kg).
        origin_ns: Stamp of t = 0 (ns).
        run_index: Run number (for labels).
        guess: Optional (I, M_c, c, t0, tL) starting point (e.g. from the paper's fit).
        angle_rad: The encoder's own angle of each sample (count × q, rad, not relative to
            the rest), for the once- and twice-per-revolution terms
            (:mod:`~inertia_lab.estimation.angle_harmonics`); None: no such terms.
        direction: +1 or −1, the sign of the fall direction in the encoder's frame.
    """

    t_s: F64
    pos_rad: F64
    mass_kg: float
    origin_ns: int = 0
    run_index: int = 0
    guess: tuple[float, float, float, float, float] | None = None
    angle_rad: F64 | None = None
    direction: float = 1.0


def prepare_run(stamps_ns: Sequence[int] | NDArray[np.int64], positions_rad: ArrayLike,
                resolution_rad: float, mass_kg: float, run_index: int = 0,
                rest_count: int | None = None,
                guess_ns: tuple[float, float, float, int, int] | None = None,
                ) -> RunData | str:
    """Cut a run's raw samples (rest, drop, rest) to the fitted window; or a reason string.

    ``rest_count``: the count at rest before the release (default: the first sample's). The
    direction is that of the net motion. Kept: from the sample after the last one at (or
    behind) the rest count to the first sample of the final count (constant stretches carry
    no information on the motion, only on the quantisation offset). ``guess_ns``: optional
    (I, M_c, c, release stamp ns, landing stamp ns) starting point.
    """
    s = np.asarray(stamps_ns, dtype=np.int64)
    p = np.asarray(positions_rad, dtype=float)
    if s.size < 3:
        return f'run too short ({s.size} samples)'
    counts = np.rint(p / resolution_rad).astype(np.int64)
    rest = int(counts[0]) if rest_count is None else int(rest_count)
    net = int(counts[-1]) - rest
    if net == 0:
        return 'no motion in the run'
    d = 1 if net > 0 else -1
    rel = d * (counts - rest)
    at_rest = np.nonzero(rel <= 0)[0]
    first = int(at_rest[-1]) + 1 if at_rest.size else 0
    final = rel[-1]
    not_final = np.nonzero(rel != final)[0]
    last = int(not_final[-1]) + 1 if not_final.size else s.size - 1
    if last - first < 3:
        return f'run too short ({max(last - first + 1, 0)} samples in motion)'
    sl = slice(first, last + 1)
    origin = int(s[first])
    t = (s[sl] - origin) * 1e-9
    guess = None
    if guess_ns is not None:
        guess = (float(guess_ns[0]), float(guess_ns[1]), float(guess_ns[2]),
                 (int(guess_ns[3]) - origin) * 1e-9, (int(guess_ns[4]) - origin) * 1e-9)
    # int64 arrays times a float: float64
    return RunData(cast(F64, t), cast(F64, rel[sl] * resolution_rad), float(mass_kg), origin,
                   run_index, guess, cast(F64, counts[sl] * resolution_rad), float(d))


def _quad_fit(t: F64, p: F64) -> tuple[float, float, float]:
    c2, c1, c0 = np.polyfit(t - t.mean(), p, 2)
    return float(2 * c2), float(c1), float(c0)


def initial_guess(run: RunData, r_m: float,
                  g: float) -> tuple[float, float, float, float, float] | str:
    """Rough (I, M_c, c = 0, t0, tL) from the data alone: quadratic fits of both phases
    split at the peak speed (Eq. 22 on them); or a reason string."""
    t, p = run.t_s, run.pos_rad
    if t.size < 12:
        return f'run too short ({t.size} samples off rest)'
    # speed over a few samples: the peak marks the landing
    w = max(1, t.size // 200)
    v = (p[2 * w:] - p[:-2 * w]) / (t[2 * w:] - t[:-2 * w])
    k = int(np.argmax(v)) + w
    if k < 6 or t.size - k < 6:
        return 'no landing inside the run (peak speed at an end)'
    a1, _, _ = _quad_fit(t[:k], p[:k])
    a2, _, _ = _quad_fit(t[k:], p[k:])
    tl = float(t[k])
    if not (a1 > 0 and a2 < 0 and a1 * r_m < g):
        return f'phases not separable (eps1 = {a1:.3g}, eps2 = {a2:.3g})'
    inertia = float(eq22(run.mass_kg, r_m, g, a1, a2))
    coulomb = -inertia * a2
    # release: the parabola through the landing point back to zero speed
    t0 = tl - float(v[k - w]) / a1
    return inertia, coulomb, 0.0, min(t0, float(t[0])), tl


# -- fit -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class JointFitConfig:
    """Settings of :func:`fit_runs`.

    ``r_m``, ``g``: drum radius (m), gravity (m/s²); ``resolution_rad``: count q (rad);
    ``position_noise_rad``: extra white position noise (rad), added to q²/12;
    ``min_phase_samples``: samples each phase needs; ``max_nfev``: evaluations;
    ``max_rel_se``: largest relative standard uncertainty of I accepted;
    ``max_corr``: largest |corr(M_c, c)| accepted (speed range to separate them);
    ``enabled``: run the fit at all; ``harmonics``: test for once- and twice-per-revolution
    angle error (an eccentric encoder) and fit it when the score test's Δχ² exceeds
    ``harmonic_min_chi2`` (runs need ``angle_rad``); ``max_reduced_chi2``: the largest
    reduced chi-square of the final fit accepted: above it the residuals have a structure the
    model does not hold, and no inflation of u by it is trusted to cover the truth.
    """

    r_m: float = 0.2689
    g: float = 9.81
    resolution_rad: float = 2.0 * math.pi / 4096.0
    position_noise_rad: float = 0.0
    min_phase_samples: int = 20
    max_nfev: int = 200
    max_rel_se: float = 0.01
    max_corr: float = 0.9995
    #: False: no joint fit (only the paper's method; what ``joint_fit_enabled: false`` gives).
    enabled: bool = True
    harmonics: bool = True
    harmonic_min_chi2: float = 40.0
    max_reduced_chi2: float = 10.0

    def __post_init__(self) -> None:
        for name in ('r_m', 'g', 'resolution_rad', 'max_rel_se', 'max_corr',
                     'harmonic_min_chi2', 'max_reduced_chi2'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f'`{name}` must be a finite number > 0, got {v!r}')
        if not (math.isfinite(self.position_noise_rad) and self.position_noise_rad >= 0):
            raise ConfigError('`position_noise_rad` must be >= 0')
        if self.min_phase_samples < 3 or self.max_nfev < 1:
            raise ConfigError('`min_phase_samples` must be >= 3 and `max_nfev` >= 1')

    @property
    def sigma_rad(self) -> float:
        """Standard deviation of one position (rad)."""
        return math.sqrt(self.resolution_rad ** 2 / 12 + self.position_noise_rad ** 2)


@dataclass(frozen=True)
class JointFitResult:
    """Outcome of :func:`fit_runs`. When ``valid`` is False, ``reason`` says why and the
    estimates are ``None``; the caller falls back to the paper's Eq. 22 (``fallback``).

    ``names``: the parameter names in ``cov`` order ('I', 'M_c', 'c', then 't0_k', 'tL_k',
    'b_k' per run k, times in s from that run's ``origin_ns``). ``se``: standard
    uncertainties (s²-scaled); ``crb_se``: the same with s² = 1 (quantisation bound);
    ``ci95``: (low, high) of I, M_c, c, the 95 % coverage interval of the propagated error
    distribution (narrower than +-1.96 se when that is light-tailed);
    ``landing_ns``/``release_ns``: per run (stamps). ``harmonic_chi2``: Δχ² of the score
    test for the encoder's once- and twice-per-revolution angle error (None: not tested);
    ``harmonics``: when fitted, their amplitude (counts) and phase (rad) per order
    (:func:`~inertia_lab.estimation.angle_harmonics.amplitudes`), else empty.
    """

    valid: bool
    reason: str
    n_runs: int
    n_samples: int
    masses_kg: tuple[float, ...]
    run_indices: tuple[int, ...]
    inertia_kg_m2: float | None = None
    coulomb_nm: float | None = None
    viscous_nm_s: float | None = None
    landing_ns: tuple[int, ...] = ()
    release_ns: tuple[int, ...] = ()
    se: dict[str, float] = field(default_factory=dict)
    crb_se: dict[str, float] = field(default_factory=dict)
    ci95: dict[str, tuple[float, float]] = field(default_factory=dict)
    corr_mc_c: float | None = None
    rms_residual_rad: float | None = None
    reduced_chi2: float | None = None
    nfev: int = 0
    names: tuple[str, ...] = ()
    params: tuple[float, ...] = ()
    cov: tuple[tuple[float, ...], ...] = ()
    fallback: str = ''
    harmonic_chi2: float | None = None
    harmonics: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, object]:
        """JSON-able dict (no covariance matrix)."""
        return {'valid': self.valid, 'reason': self.reason, 'fallback': self.fallback,
                'n_runs': self.n_runs, 'n_samples': self.n_samples,
                'masses_kg': list(self.masses_kg), 'run_indices': list(self.run_indices),
                'i_kg_m2': self.inertia_kg_m2, 'coulomb_nm': self.coulomb_nm,
                'viscous_nm_s': self.viscous_nm_s, 'landing_ns': list(self.landing_ns),
                'release_ns': list(self.release_ns), 'se': dict(self.se),
                'crb_se': dict(self.crb_se),
                'ci95': {k: list(v) for k, v in self.ci95.items()},
                'corr_mc_c': self.corr_mc_c, 'rms_residual_rad': self.rms_residual_rad,
                'reduced_chi2': self.reduced_chi2, 'nfev': self.nfev,
                'harmonic_chi2': self.harmonic_chi2, 'harmonics': dict(self.harmonics)}


def _fail(runs: Sequence[RunData], n: int, reason: str, nfev: int = 0,
          harmonic_chi2: float | None = None) -> JointFitResult:
    return JointFitResult(False, reason, len(runs), n, tuple(r.mass_kg for r in runs),
                          tuple(r.run_index for r in runs), nfev=nfev,
                          fallback='paper_eq22', harmonic_chi2=harmonic_chi2)


def _harmonic_columns(runs: Sequence[RunData]) -> F64 | None:
    """The runs' stacked angle-error columns (unweighted), or None when a run has no angle."""
    if any(r.angle_rad is None for r in runs):
        return None
    return np.concatenate([columns(cast(F64, r.angle_rad), r.direction) for r in runs])


def _residual_and_jac(x: F64, runs: Sequence[RunData], cfg: JointFitConfig,
                      want_jac: bool, harm: F64 | None = None) -> tuple[F64, F64 | None]:
    """Weighted residuals (and Jacobian) at ``x``; with ``harm`` (the stacked columns of
    :func:`_harmonic_columns`) the last ``harm.shape[1]`` parameters are their
    coefficients."""
    inertia, coulomb, viscous = x[:3]
    n_par = x.size
    res = []
    row = 0
    total = sum(r.t_s.size for r in runs)
    big = np.zeros((total, n_par)) if want_jac else None
    for k, run in enumerate(runs):
        t0, tl, b = x[3 + 3 * k: 6 + 3 * k]
        th, jm = drop_model(run.t_s, inertia, coulomb, viscous, t0, tl, run.mass_kg, cfg.r_m,
                            cfg.g, jac=want_jac)
        n = run.t_s.size
        if harm is not None:
            th = th + harm[row:row + n] @ x[n_par - harm.shape[1]:]
        res.append(th + b - run.pos_rad)
        if big is not None and jm is not None:
            big[row:row + n, 0:3] = jm[:, 0:3]
            big[row:row + n, 3 + 3 * k] = jm[:, 3]
            big[row:row + n, 4 + 3 * k] = jm[:, 4]
            big[row:row + n, 5 + 3 * k] = 1.0
        row += n
    if big is not None and harm is not None:
        big[:, n_par - harm.shape[1]:] = harm
    sigma = cfg.sigma_rad
    r_all = np.concatenate(res) / sigma
    return r_all, (big / sigma if big is not None else None)


def coverage_half_width(samples: ArrayLike, white_var: float = 0.0, p: float = 0.95) -> float:
    """Half-width h of the symmetric interval that holds the fraction ``p`` of the error
    e = d + w, ``d`` equally likely among ``samples`` (zero-mean, e.g. the propagated count
    errors of one parameter) and w ~ N(0, ``white_var``) independent of it: the root of
    mean_j [Φ((h − d_j)/s) − Φ((−h − d_j)/s)] = p with s² = ``white_var`` (for s = 0 the
    ``p``-quantile of |d|). A Gaussian d gives h ≈ 1.96 sd, a uniform one 0.95·√3 sd.

    Reference: JCGM 101:2008 (GUM Supplement 1), 7.7, probabilistically symmetric coverage
    interval from the distribution of the output quantity.
    """
    d = np.abs(np.asarray(samples, dtype=float).ravel())
    if not (0 < p < 1) or not (math.isfinite(white_var) and white_var >= 0) or d.size == 0 \
            or not np.all(np.isfinite(d)):
        raise ConfigError('coverage_half_width needs finite samples, white_var >= 0 and '
                          '0 < p < 1')
    if white_var == 0:
        return float(np.quantile(d, p))
    sd = math.sqrt(white_var)
    # imported here: a node that never fits starts faster
    from scipy.optimize import brentq
    from scipy.special import ndtr

    def held(h: float) -> float:
        return float(np.mean(ndtr((h - d) / sd) - ndtr((-h - d) / sd))) - p

    return float(brentq(held, 0.0, float(d.max()) + 10.0 * sd, xtol=1e-12 * (d.max() + sd)))


def fit_runs(runs: Sequence[RunData], config: JointFitConfig | None = None) -> JointFitResult:
    """Joint fit of I, M_c, c (shared) and t0, tL, b (per run) to one or more runs.

    Never raises on bad data: a result with ``valid`` False and the reason instead.
    """
    cfg = config if config is not None else JointFitConfig()
    runs = list(runs)
    n_total = int(sum(r.t_s.size for r in runs))
    if not runs:
        return _fail(runs, 0, 'no runs to fit')
    shared: list[tuple[float, float, float]] = []
    per_run: list[float] = []
    for run in runs:
        g0 = run.guess if run.guess is not None else initial_guess(run, cfg.r_m, cfg.g)
        if isinstance(g0, str):
            return _fail(runs, n_total, f'run {run.run_index}: {g0}')
        shared.append((g0[0], g0[1], g0[2]))
        per_run += [g0[3], g0[4], -0.5 * cfg.resolution_rad]
    x0 = [float(np.mean([s[i] for s in shared])) for i in range(3)] + per_run
    # phase sample counts (at the starting landing instants)
    for run, k in zip(runs, range(len(runs))):
        tl = per_run[3 * k + 1]
        n_fall = int(np.count_nonzero(run.t_s < tl))
        n_down = int(run.t_s.size - n_fall)
        if n_fall < cfg.min_phase_samples or n_down < cfg.min_phase_samples:
            return _fail(runs, n_total, f'run {run.run_index} too short: {n_fall} fall and '
                         f'{n_down} run-down samples (< {cfg.min_phase_samples})')

    # imported here: a node that never fits starts faster
    from scipy.optimize import least_squares

    def solve(x0a: F64, scale: F64, harm: F64 | None) -> F64 | JointFitResult:
        def fun(x: F64) -> F64:
            return _residual_and_jac(x, runs, cfg, False, harm)[0]

        def jac(x: F64) -> F64:
            j = _residual_and_jac(x, runs, cfg, True, harm)[1]
            assert j is not None
            return j

        try:
            with np.errstate(all='ignore'):
                # Levenberg-Marquardt (MINPACK, QR of the Jacobian): no bounds here, and on a
                # campaign bag 1.7x faster than 'trf', whose every step takes an SVD; the two
                # agree to 1e-10 in I and 1e-9 in c
                sol = least_squares(fun, x0a, jac=jac, method='lm', x_scale=scale,
                                    max_nfev=cfg.max_nfev, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            return _fail(runs, n_total, f'fit failed: {err}', harmonic_chi2=score)
        nfev[0] += int(sol.nfev)
        if sol.status <= 0 or not np.all(np.isfinite(sol.x)):
            return _fail(runs, n_total, f'fit did not converge ({sol.message})', nfev[0], score)
        x = cast(F64, sol.x)
        if not (x[0] > 0 and x[1] >= -abs(x[0]) * 1e-6):
            return _fail(runs, n_total, f'unphysical estimate (I = {x[0]:.4g}, M_c = '
                         f'{x[1]:.4g})', nfev[0], score)
        for k, run in enumerate(runs):
            t0, tl = x[3 + 3 * k], x[4 + 3 * k]
            if not (run.t_s[0] - 1.0 < t0 < tl < run.t_s[-1]):
                return _fail(runs, n_total, f'run {run.run_index}: landing outside the data '
                             f'(t0 = {t0:.3f} s, tL = {tl:.3f} s)', nfev[0], score)
        return x

    def linearised(x: F64, harm: F64 | None) -> tuple[F64, F64, F64, F64, F64, F64] | str:
        """Weighted residuals, Jacobian, its column scales and the SVD of the scaled one."""
        r, jm = _residual_and_jac(x, runs, cfg, True, harm)
        assert jm is not None
        cs = np.sqrt(np.sum(jm * jm, axis=0))
        if not np.all(cs > 0):
            bad = [i for i in range(x.size) if not cs[i] > 0]
            return f'parameter(s) {bad} not identifiable (zero sensitivity)'
        u, sv, vt = np.linalg.svd(jm / cs, full_matrices=False)
        if sv[-1] < 1e-10 * sv[0]:
            return f'parameters not identifiable: singular Jacobian (condition ' \
                   f'{sv[0] / sv[-1]:.3g})'
        return r, jm, cs, u, sv, vt

    x0a = np.asarray(x0, dtype=float)
    # scales: I, M_c, c relative to I (c ~ I/100 s), times ~ 1 ms, offset ~ q
    scale = np.empty_like(x0a)
    scale[0] = abs(x0a[0])
    scale[1] = max(abs(x0a[1]), 1e-3 * abs(x0a[0]))
    scale[2] = max(abs(x0a[0]) * 1e-2, 1e-6)
    scale[3::3] = 1e-2
    scale[4::3] = 1e-2
    scale[5::3] = cfg.resolution_rad
    nfev = [0]
    score: float | None = None
    solved = solve(x0a, scale, None)
    if isinstance(solved, JointFitResult):
        return solved
    x = solved
    lin = linearised(x, None)
    if isinstance(lin, str):
        return _fail(runs, n_total, lin, nfev[0])
    harm = _harmonic_columns(runs) if cfg.harmonics else None
    fitted_harm: F64 | None = None
    if harm is not None:
        # the encoder's once- and twice-per-revolution angle error: tested, fitted if there
        score, h0 = score_chi2(lin[0], harm / cfg.sigma_rad, lin[3])
        if score > cfg.harmonic_min_chi2:
            solved = solve(np.concatenate([x, h0]),
                           np.concatenate([scale, np.full(h0.size, cfg.resolution_rad)]), harm)
            if isinstance(solved, JointFitResult):
                return solved
            x, fitted_harm = solved, harm
            lin = linearised(x, harm)
            if isinstance(lin, str):
                return _fail(runs, n_total, lin, nfev[0], score)
    r, jm, cs, u, sv, vt = lin
    dof = max(n_total - x.size, 1)
    chi2 = float(r @ r) / dof
    # covariance from the column-scaled normal matrix (well conditioned)
    cov_s = (vt.T / sv**2) @ vt
    crb = cov_s / np.outer(cs, cs)
    # Quantisation: the count error is a deterministic sawtooth of the angle, not white noise
    # (over a smooth motion it averages better than q²/12 white noise would). Its effect is
    # propagated through the linearised fit for _N_PHASE evenly spaced sub-count offsets φ of
    # each run (independent between runs, fixed seed: deterministic), giving the covariance of
    # the quantisation part; white extra noise adds position_noise²·(JᵀJ)⁻¹; a reduced
    # chi-square above 1 (misfit or unmodelled noise) scales the whole.
    q = cfg.resolution_rad
    errs = []
    rng = np.random.default_rng(12345)
    row = 0
    for k, run in enumerate(runs):
        th, _ = drop_model(run.t_s, x[0], x[1], x[2], x[3 + 3 * k], x[4 + 3 * k], run.mass_kg,
                           cfg.r_m, cfg.g)
        if fitted_harm is not None:       # the counts quantise the angle the encoder reads
            n_h = fitted_harm.shape[1]
            th = th + fitted_harm[row:row + th.size] @ x[x.size - n_h:]
        row += th.size
        phis = (rng.permutation(_N_PHASE) + rng.uniform()) / _N_PHASE * q
        a = th[None, :] + phis[:, None]
        errs.append(np.floor(a / q) * q - a + 0.5 * q)
    e_all = np.concatenate(errs, axis=1) / cfg.sigma_rad          # (K, n), weighted units
    dx = ((e_all @ u) / sv) @ vt / cs                              # (K, p) linearised errors
    dx -= dx.mean(axis=0)
    cov_q = dx.T @ dx / (dx.shape[0] - 1)
    white = crb * (cfg.position_noise_rad ** 2 / cfg.sigma_rad ** 2)
    inflate = max(chi2, 1.0)
    cov = (cov_q + white) * inflate
    se_all = np.sqrt(np.diag(cov))
    # 95 % intervals from the propagated distribution itself (GUM Supplement 1, 7.7), not
    # +-1.96 u: over a smooth motion the count error of I is light-tailed (kurtosis about 2,
    # 95 % of it within about 1.8 u), so +-1.96 u covered the truth in up to 98 % of runs.
    half = np.array([coverage_half_width(dx[:, i], float(white[i, i]))
                     for i in range(3)]) * math.sqrt(inflate)
    crb_all = np.sqrt(np.diag(crb))
    corr = float(cov[1, 2] / (se_all[1] * se_all[2]))
    names = ['I', 'M_c', 'c']
    for k in range(len(runs)):
        names += [f't0_{k}', f'tL_{k}', f'b_{k}']
    harmonics: dict[str, float] = {}
    if fitted_harm is not None:
        n_h = fitted_harm.shape[1]
        names += list(coefficient_names())
        harmonics = amplitudes(x[x.size - n_h:].tolist(), q)
        harmonics.update({f'u_{nm}_rad': float(v) for nm, v in
                          zip(coefficient_names(), se_all[x.size - n_h:])})
    if chi2 > cfg.max_reduced_chi2:
        after = (f', with the encoder angle error of {harmonics["e1_counts"]:.3g} and '
                 f'{harmonics["e2_counts"]:.3g} counts once and twice per revolution fitted'
                 if harmonics else '')
        return _fail(runs, n_total, f'residuals with structure the model does not hold '
                     f'(reduced chi-square {chi2:.3g} > max_reduced_chi2 '
                     f'{cfg.max_reduced_chi2:g}{after})', nfev[0], score)
    if abs(corr) > cfg.max_corr:
        return _fail(runs, n_total, 'no speed range to separate M_c from c '
                     f'(|corr(M_c, c)| = {abs(corr):.5f} > {cfg.max_corr})', nfev[0], score)
    if se_all[0] > cfg.max_rel_se * x[0]:
        return _fail(runs, n_total, f'I not identified: u(I)/I = {se_all[0] / x[0]:.3g} > '
                     f'max_rel_se {cfg.max_rel_se}', nfev[0], score)
    se = {nm: float(v) for nm, v in zip(names[:3], se_all[:3])}
    crb_se = {nm: float(v) for nm, v in zip(names[:3], crb_all[:3])}
    for k in range(len(runs)):
        se[f'tL_{k}'] = float(se_all[4 + 3 * k])
        crb_se[f'tL_{k}'] = float(crb_all[4 + 3 * k])
    ci = {nm: (float(x[i] - half[i]), float(x[i] + half[i])) for i, nm in enumerate(names[:3])}
    landing = tuple(int(run.origin_ns + round(x[4 + 3 * k] * _NS)) for k, run in
                    enumerate(runs))
    release = tuple(int(run.origin_ns + round(x[3 + 3 * k] * _NS)) for k, run in
                    enumerate(runs))
    return JointFitResult(
        True, '', len(runs), n_total, tuple(r_.mass_kg for r_ in runs),
        tuple(r_.run_index for r_ in runs), float(x[0]), float(x[1]), float(x[2]), landing,
        release, se, crb_se, ci, corr, float(np.sqrt(np.mean((r * cfg.sigma_rad) ** 2))),
        chi2, nfev[0], tuple(names), tuple(float(v) for v in x),
        tuple(tuple(float(v) for v in row) for row in cov), '', score, harmonics)
