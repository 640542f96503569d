"""GUM uncertainty budgets of the lab's results, with a Monte Carlo check (beyond Alexa et al.
2020, which states no uncertainties).

A :class:`Budget` lists, per input, its value, standard uncertainty u(x_i), sensitivity
coefficient c_i = df/dx_i (central differences, step u_i / 100) and contribution |c_i| u(x_i);
u(y) = sqrt(sum contributions^2) (first order, uncorrelated inputs - correlated fit
parameters enter through a single 'fit' input holding the fit's own standard error). The
95 % interval is y +- 2 u (k = 2). The Monte Carlo check (GUM Supplement 1) draws every input
from a normal N(x_i, u_i^2) with a caller-supplied seeded :class:`numpy.random.Generator` and
reports the std and the 2.5 / 97.5 % percentiles of f.

Quantities (:func:`lab_uncertainty` builds them all from ``inertia-lab analyze`` results):

* I_echiv per gear by Eq. 22 (inputs m, r, g, eps1 and eps2 of every run with the fits' slope
  standard errors; the repeat scatter across runs s / sqrt(n) is a further input, and the larger
  of the two random terms is used, so that each is counted once);
* the joint fit's I per gear (inputs m, r, and the fit's standard error; sensitivities to m and
  r from Eq. 22 at the joint fit's point, eps2 = -M_c / I);
* each part's I_i = I_p-i - I_p by the exact pendulum inversion at the series' mean amplitude
  (inputs R, r, L, g, m_p, m_i, T_p, T_p-i, amplitudes);
* I_pr (Eq. 26) and I_EP (Eq. 27) from the part budgets (parts taken as independent) and radii;
* delta per gear through :func:`inertia_lab.estimation.delta_session.delta_from_results`
  (inputs I_TR, I_pr, I_EP, M_a, m_s, r_rm).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from inertia_lab.errors import ConfigError, InertiaLabError
from inertia_lab.estimation.delta import delta_gear
from inertia_lab.estimation.gravitational import eq22, eq22_sensitivities
from inertia_lab.estimation.parts import PartKind
from inertia_lab.estimation.pendulum_fit import Geometry, eq35_inertia, period_terms
from inertia_lab.gears import DRIVING_GEARS
from inertia_lab.vehicle_data import DeltaUnavailable

__all__ = ['Budget', 'Input', 'Term', 'UncertaintySettings', 'budget_delta', 'budget_eq22',
           'budget_joint_fit', 'budget_part', 'budget_reduced', 'lab_uncertainty',
           'part_inertia_vec', 'propagate']

K95 = 2.0


@dataclass(frozen=True)
class Input:
    """An input quantity: name, value, standard uncertainty (same unit)."""

    name: str
    value: float
    u: float


@dataclass(frozen=True)
class Term:
    """One line of a budget."""

    name: str
    value: float
    u: float
    sensitivity: float
    contribution: float


@dataclass(frozen=True)
class Budget:
    """Result y with u(y), the k = 2 interval, the budget lines and the Monte Carlo check."""

    quantity: str
    value: float
    u: float
    ci95_low: float
    ci95_high: float
    terms: tuple[Term, ...]
    mc_u: float | None = None
    mc_ci95_low: float | None = None
    mc_ci95_high: float | None = None
    mc_draws: int = 0

    def largest(self, n: int = 3) -> list[str]:
        """Names of the n largest contributions (largest first)."""
        return [t.name for t in sorted(self.terms, key=lambda t: -t.contribution)[:n]
                if t.contribution > 0]

    def to_dict(self) -> dict[str, Any]:
        return {'value': self.value, 'u': self.u, 'ci95_low': self.ci95_low,
                'ci95_high': self.ci95_high, 'k': K95, 'largest_terms': self.largest(),
                'mc_u': self.mc_u, 'mc_ci95_low': self.mc_ci95_low,
                'mc_ci95_high': self.mc_ci95_high, 'mc_draws': self.mc_draws,
                'budget': [dataclasses.asdict(t) for t in self.terms]}


def propagate(quantity: str, func: Callable[..., Any], inputs: Sequence[Input], *,
              rng: np.random.Generator | None = None, draws: int = 0,
              vectorized: bool = False) -> Budget:
    """First-order GUM propagation of ``func(*values)`` and, if ``rng`` and ``draws`` are
    given, a Monte Carlo check. ``vectorized``: func accepts arrays (one draw per element);
    otherwise it is called once per draw."""
    x0 = [float(i.value) for i in inputs]
    y0 = float(func(*x0))
    terms = []
    for k, inp in enumerate(inputs):
        if inp.u <= 0:
            terms.append(Term(inp.name, inp.value, 0.0, 0.0, 0.0))
            continue
        h = inp.u / 100.0
        xp, xm = list(x0), list(x0)
        xp[k] += h
        xm[k] -= h
        c = (float(func(*xp)) - float(func(*xm))) / (2 * h)
        terms.append(Term(inp.name, inp.value, inp.u, c, abs(c) * inp.u))
    u = math.sqrt(sum(t.contribution ** 2 for t in terms))
    mc_u = lo = hi = None
    if rng is not None and draws > 1:
        samples = [rng.normal(i.value, i.u, draws) if i.u > 0 else np.full(draws, i.value)
                   for i in inputs]
        if vectorized:
            y = np.asarray(func(*samples), dtype=float)
        else:
            y = np.array([float(func(*(s[j] for s in samples))) for j in range(draws)])
        y = y[np.isfinite(y)]
        if y.size > 1:                  # else no Monte Carlo check: no draw gave a value
            mc_u = float(np.std(y, ddof=1))
            lo, hi = (float(v) for v in np.percentile(y, [2.5, 97.5]))
    return Budget(quantity, y0, u, y0 - K95 * u, y0 + K95 * u, tuple(terms), mc_u, lo, hi,
                  draws if mc_u is not None else 0)


# -- gravitational ---------------------------------------------------------------------------
def budget_eq22(quantity: str, runs: Sequence[Mapping[str, float]], *, u_mass_kg: float,
                r_m: float, u_r_m: float, g: float, u_g: float,
                rng: np.random.Generator | None = None, draws: int = 0) -> Budget:
    """Mean I_echiv of ``runs`` (each: mass_kg, eps1, u_eps1, eps2, u_eps2) by Eq. 22.

    Systematic inputs m (a common offset of every drop mass), r, g; random inputs the slopes
    (their standard errors, averaged over the n runs) and the repeat scatter s / sqrt(n); the
    larger random term is kept, the other listed with contribution 0."""
    n = len(runs)
    if n == 0:
        raise ConfigError('no valid runs')
    m = np.array([r_['mass_kg'] for r_ in runs])
    e1 = np.array([r_['eps1'] for r_ in runs])
    e2 = np.array([r_['eps2'] for r_ in runs])
    vals = eq22(m, r_m, g, e1, e2)
    # random part: slopes
    d1, d2 = eq22_sensitivities(m, r_m, g, e1, e2, vals)
    u_slope = math.sqrt(float(np.sum((d1 * [r_['u_eps1'] for r_ in runs]) ** 2
                                     + (d2 * [r_['u_eps2'] for r_ in runs]) ** 2))) / n
    u_rep = float(np.std(vals, ddof=1)) / math.sqrt(n) if n > 1 else 0.0
    use_slope = u_slope >= u_rep

    def f(dm: Any, r: Any, gg: Any, rnd_s: Any, rnd_r: Any) -> Any:
        mm = m[:, None] + np.asarray(dm)[None, ...] if np.ndim(dm) else m + dm
        e1_, e2_ = (e1[:, None], e2[:, None]) if np.ndim(dm) else (e1, e2)
        return np.mean(eq22(mm, r, gg, e1_, e2_), axis=0) + rnd_s + rnd_r

    inputs = [Input('drop mass m (common offset)', 0.0, u_mass_kg), Input('drum radius r', r_m,
              u_r_m), Input('gravity g', g, u_g),
              Input('eps1, eps2 slope fits', 0.0, u_slope if use_slope else 0.0),
              Input('repeat scatter across runs', 0.0, 0.0 if use_slope else u_rep)]
    b = propagate(quantity, f, inputs, rng=rng, draws=draws, vectorized=True)
    # list the unused random term with its size for information
    terms = tuple(Term(t.name, t.value, u_rep if t.name.startswith('repeat') else u_slope,
                       1.0, 0.0) if t.u == 0 and t.name in (inputs[3].name, inputs[4].name)
                  else t for t in b.terms)
    return dataclasses.replace(b, terms=terms)


def budget_joint_fit(quantity: str, fit: Mapping[str, Any], *, u_mass_kg: float, r_m: float,
                     u_r_m: float, g: float, rng: np.random.Generator | None = None,
                     draws: int = 0) -> Budget:
    """Joint-fit I (kg m^2): the fit's standard error (its covariance, marginalised) plus m and
    r with Eq. 22's sensitivities at the fit's point (eps2 = -M_c / I, eps1 from Eq. 22)."""
    i0 = float(fit['i_kg_m2'])
    m = float(np.mean(fit['masses_kg']))
    e2 = -float(fit['coulomb_nm']) / i0
    e1 = (m * r_m * g + i0 * e2) / (i0 + m * r_m * r_m)
    se = float(fit['se']['I'])

    def f(mm: Any, r: Any, d: Any) -> Any:
        return eq22(mm, r, g, e1, e2) - eq22(m, r_m, g, e1, e2) + i0 + d

    return propagate(quantity, f, [Input('drop mass m', m, u_mass_kg),
                                   Input('drum radius r', r_m, u_r_m),
                                   Input('joint fit (covariance)', 0.0, se)],
                     rng=rng, draws=draws, vectorized=True)


# -- pendulum --------------------------------------------------------------------------------
def _invert_vec(t: Any, m: Any, big_r: Any, r: Any, length: Any, g: Any, a: Any) -> Any:
    """I with T(I) = t at fixed amplitudes ``a`` (the exact period of
    :func:`inertia_lab.estimation.pendulum_fit.period_terms`), every argument broadcast, by
    the fixed point I <- I (t / T(I))^2 (contracts by the small share m z'^2 / I of the
    effective inertia; 40 steps reach < 1e-15)."""
    t = np.asarray(t, dtype=float)
    z0 = np.sqrt(np.asarray(length) ** 2 - (np.asarray(big_r) - np.asarray(r)) ** 2)
    # the start: Eq. 35 with the vertical height z0 (the small-angle limit), every draw
    i = eq35_inertia(t, m, Geometry(big_r, r, length, g), z0)
    terms = period_terms(m, big_r, r, length, g, a)
    for _ in range(60):
        i_new = i * (t / terms.period(i)) ** 2
        if np.all(np.abs(i_new - i) <= 1e-15 * np.abs(i)):
            return i_new
        i = i_new
    return i


def part_inertia_vec(big_r: Any, r: Any, length: Any, g: Any, m_p: Any, m_i: Any, t_p: Any,
                     t_a: Any, a_p: Any, a_a: Any) -> Any:
    """I_i = I_p-i - I_p (kg m^2) by the exact inversion at fixed amplitudes (rad)."""
    return (_invert_vec(t_a, np.asarray(m_p) + m_i, big_r, r, length, g, a_a)
            - _invert_vec(t_p, m_p, big_r, r, length, g, a_p))


@dataclass(frozen=True)
class UncertaintySettings:
    """Input standard uncertainties (SI; ``u_part_mass_rel`` and ``u_rate_scale`` relative)."""

    u_drop_mass_kg: float = 0.05
    u_drum_radius_m: float = 0.0002
    u_gravity_m_s2: float = 0.0005
    u_platform_radius_m: float = 0.0005
    u_disk_radius_m: float = 0.0005
    u_wire_length_m: float = 0.002
    u_platform_mass_kg: float = 0.01
    u_part_mass_rel: float = 0.001
    u_part_radius_m: float = 0.001
    u_rate_scale: float = 0.0
    u_vehicle_mass_rel: float = 0.01
    u_track_mass_rel: float = 0.01
    u_sprocket_radius_m: float = 0.001
    draws: int = 2000


def budget_part(quantity: str, *, big_r: float, r: float, length: float, g: float,
                m_p: float, m_i: float, t_p: float, u_t_p: float, t_a: float, u_t_a: float,
                a_p: float, a_a: float, s: UncertaintySettings,
                rng: np.random.Generator | None = None, draws: int = 0) -> Budget:
    """A part's I_i by the exact inversion (amplitudes in rad)."""
    ins = [Input('platform radius R', big_r, s.u_platform_radius_m),
           Input('disk radius r', r, s.u_disk_radius_m),
           Input('wire length L', length, s.u_wire_length_m),
           Input('gravity g', g, s.u_gravity_m_s2),
           Input('platform mass m_p', m_p, s.u_platform_mass_kg),
           Input('part mass m_i', m_i, s.u_part_mass_rel * m_i),
           Input('platform period T_p', t_p, u_t_p), Input('assembly period T_p-i', t_a, u_t_a),
           Input('platform amplitude', a_p, s.u_rate_scale * a_p),
           Input('assembly amplitude', a_a, s.u_rate_scale * a_a)]
    return propagate(quantity, part_inertia_vec, ins, rng=rng, draws=draws, vectorized=True)


def budget_reduced(quantity: str, parts: Sequence[tuple[str, Budget, float, int]],
                   factor: Callable[[Sequence[float]], Sequence[float]], *, radius_u: float,
                   rng: np.random.Generator | None = None, draws: int = 0,
                   with_radii: bool = True) -> Budget:
    """sum_j count_j I_j f_j (I_pr: f = (r_rm / r_j)^2, radii uncertain; I_EP: fixed ratios).
    ``parts``: (name, budget of I_j, radius r_j, count); ``factor(radii) -> f_j``."""
    names = [p[0] for p in parts]
    ins = [Input(f'I {n}', p[1].value, p[1].u) for n, p in zip(names, parts)]
    if with_radii:
        ins += [Input(f'radius {n}', p[2], radius_u) for n, p in zip(names, parts)]
    k = len(parts)

    def f(*x: Any) -> Any:
        radii = x[k:] if with_radii else [p[2] for p in parts]
        fac = factor(list(radii))
        return sum(parts[j][3] * x[j] * fac[j] for j in range(k))

    return propagate(quantity, f, ins, rng=rng, draws=draws, vectorized=True)


def budget_delta(quantity: str, gear: str, i_tr: Budget, i_pr: Budget, i_ep: Budget,
                 config: Any, s: UncertaintySettings, *,
                 rng: np.random.Generator | None = None, draws: int = 0) -> Budget:
    """delta of ``gear`` at the configured operating point (Eq. 37 through
    :func:`inertia_lab.estimation.delta.delta_gear`, as ``delta_from_results`` evaluates it)
    with I_TR, I_pr, I_EP, M_a, m_s, r_rm; a Monte Carlo draw that gives no δ counts as NaN.

    Raises:
        InertiaLabError: the gear has no δ at the input values (DeltaUnavailable: no
            converter characteristic, a gear the vehicle lacks; ConfigError: bad inertias).
    """
    v = config.vehicle
    n_t = config.turbine_speed_rpm()
    if n_t is None:
        raise DeltaUnavailable(v.converter_missing)
    delta_gear(v, gear, i_pr.value, i_ep.value, i_tr.value, n_t)   # raises if no δ at all

    def f(tr: float, pr: float, ep: float, ma: float, ms: float, rrm: float) -> float:
        veh = dataclasses.replace(v, mass_kg=ma, track_mass_kg=ms, sprocket_radius_m=rrm)
        try:
            return float(delta_gear(veh, gear, pr, ep, tr, n_t).delta)
        except (InertiaLabError, ValueError):
            return math.nan

    ins = [Input('I_TR (gravitational)', i_tr.value, i_tr.u), Input('I_pr', i_pr.value, i_pr.u),
           Input('I_EP', i_ep.value, i_ep.u),
           Input('vehicle mass M_a', v.mass_kg, s.u_vehicle_mass_rel * v.mass_kg),
           Input('track mass m_s', v.track_mass_kg, s.u_track_mass_rel * v.track_mass_kg),
           Input('sprocket radius r_rm', v.sprocket_radius_m, s.u_sprocket_radius_m)]
    return propagate(quantity, f, ins, rng=rng, draws=draws)


# -- everything from analyze's results ---------------------------------------------------------
def _num(d: Mapping[str, Any], key: str) -> float | None:
    v = d.get(key)
    if v in (None, ''):
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def lab_uncertainty(grav: Mapping[str, Any] | None, pendulum: Mapping[str, Any] | None,
                    settings: UncertaintySettings, *, drum_radius_m: float, gravity_m_s2: float,
                    geometry: Any = None, catalog: Any = None, delta_config: Any = None,
                    rng: np.random.Generator | None = None) -> dict[str, Any]:
    """Per quantity: value, u, 95 % interval, largest terms, Monte Carlo check, budget."""
    s = settings
    rng = rng if rng is not None else np.random.default_rng(0)
    out: dict[str, Any] = {'k': K95, 'mc_draws': s.draws, 'settings': dataclasses.asdict(s),
                           'I_echiv': {}, 'joint_fit': {}, 'parts': {}, 'reduced': {},
                           'delta': {}, 'errors': []}
    grav_b: dict[str, Budget] = {}
    for gear, g in ((grav or {}).get('gears') or {}).items():
        runs = []
        for r_ in g.get('runs', []):
            if not r_.get('valid') or r_.get('eps1_rad_s2') is None:
                continue
            fall, rd = r_.get('fall') or {}, r_.get('rundown') or {}

            def se(fit: Mapping[str, Any], eps: float) -> float:
                pos = fit.get('eps_position')
                key = 'eps_position_se' if pos is not None and abs(pos - eps) <= 1e-12 * \
                    max(abs(eps), 1.0) else 'eps_velocity_se'
                return float(fit.get(key) or 0.0)

            runs.append({'mass_kg': float(r_['mass_kg']), 'eps1': float(r_['eps1_rad_s2']),
                         'eps2': float(r_['eps2_rad_s2']),
                         'u_eps1': se(fall, float(r_['eps1_rad_s2'])),
                         'u_eps2': se(rd, float(r_['eps2_rad_s2']))})
        if not runs:
            continue
        try:
            b = budget_eq22(f'I_echiv gear {gear}', runs, u_mass_kg=s.u_drop_mass_kg,
                            r_m=drum_radius_m, u_r_m=s.u_drum_radius_m, g=gravity_m_s2,
                            u_g=s.u_gravity_m_s2, rng=rng, draws=s.draws)
            grav_b[gear] = b
            out['I_echiv'][gear] = b.to_dict()
        except (ConfigError, ValueError, ZeroDivisionError) as err:
            out['errors'].append(f'I_echiv {gear}: {err}')
    jf_b: dict[str, Budget] = {}
    for gear, j in (((grav or {}).get('joint_fit') or {}).get('gears') or {}).items():
        if not j.get('valid'):
            continue
        b = budget_joint_fit(f'I joint fit gear {gear}', j, u_mass_kg=s.u_drop_mass_kg,
                             r_m=drum_radius_m, u_r_m=s.u_drum_radius_m, g=gravity_m_s2,
                             rng=rng, draws=s.draws)
        jf_b[gear] = b
        out['joint_fit'][gear] = b.to_dict()
    part_b: dict[str, Budget] = {}
    rows = {r_['item']: r_ for r_ in (pendulum or {}).get('table', ())} if pendulum else {}
    plat = rows.get('platform')
    if plat is not None and geometry is not None:
        for item, row in rows.items():
            if item == 'platform':
                continue
            need = [_num(x, k) for x in (plat, row) for k in
                    ('mean_period_s', 'period_u_s', 'mean_amplitude_deg', 'mass_kg')]
            if any(v is None for v in need):
                continue
            t_p, u_tp, a_p, m_p, t_a, u_ta, a_a, m_a = cast('list[float]', need)   # no None
            b = budget_part(f'I part {item}', big_r=geometry.platform_radius_m,
                            r=geometry.disk_radius_m, length=geometry.wire_length_m,
                            g=geometry.gravity_m_s2, m_p=m_p, m_i=m_a - m_p, t_p=t_p,
                            u_t_p=u_tp, t_a=t_a, u_t_a=u_ta, a_p=math.radians(a_p),
                            a_a=math.radians(a_a), s=s, rng=rng, draws=s.draws)
            part_b[item] = b
            d = b.to_dict()
            d['series_value_kg_m2'] = _num(row, 'part_inertia_exact_kg_m2')
            out['parts'][item] = d
    reduced_b: dict[str, Budget] = {}
    if catalog is not None and part_b:
        rrm = catalog.sprocket_radius_m
        running = [p for k in (PartKind.TENSIONING_WHEEL, PartKind.ROAD_WHEEL,
                               PartKind.SUPPORT_ROLLER) for p in catalog.of_kind(k)]
        if running and all(p.name in part_b for p in running):
            b = budget_reduced('I_pr (Eq. 26)', [(p.name, part_b[p.name], p.radius_m, p.count)
                                                 for p in running],
                               lambda radii: [(rrm / x) ** 2 for x in radii],
                               radius_u=s.u_part_radius_m, rng=rng, draws=s.draws)
            reduced_b['I_pr'] = b
            out['reduced']['I_pr'] = b.to_dict()
        eng = list(catalog.of_kind(PartKind.ENGINE_SIDE))
        if eng and all(p.name in part_b for p in eng):
            red = catalog.reducer.factor
            facs = [red / math.prod(st.factor for st in p.chain) for p in eng]
            b = budget_reduced('I_EP (Eq. 27)', [(p.name, part_b[p.name], p.radius_m, p.count)
                                                 for p in eng], lambda _r: facs,
                               radius_u=0.0, rng=rng, draws=s.draws, with_radii=False)
            reduced_b['I_EP'] = b
            out['reduced']['I_EP'] = b.to_dict()
    if delta_config is not None and 'I_pr' in reduced_b and 'I_EP' in reduced_b:
        for gear, b in grav_b.items():
            if gear not in DRIVING_GEARS:       # N: no δ (Eq. 37 needs a gear ratio)
                continue
            src = jf_b.get(gear, b)
            try:
                db = budget_delta(f'delta gear {gear}', gear, src, reduced_b['I_pr'],
                                  reduced_b['I_EP'], delta_config, s, rng=rng,
                                  draws=min(s.draws, 300))
            except (InertiaLabError, KeyError, AttributeError, ValueError) as err:
                out['errors'].append(f'delta {gear}: {err}')
                continue
            d = db.to_dict()
            d['I_TR_from'] = 'joint_fit' if gear in jf_b else 'I_echiv (Eq. 22)'
            out['delta'][gear] = d
    return out
