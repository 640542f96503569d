#!/usr/bin/env python3
"""Benchmark the three-wire-pendulum chain: simulator -> 3DM-GX1 model -> period -> inertia.

Prints, per catalog part and release angle, the period error against the simulated truth and
the part-inertia error of the paper's small-angle Eq. 35/36 and of the amplitude-corrected
inversion; then the period scatter over seeded noisy runs next to the Cramer-Rao bound.

Usage: python scripts/bench_pendulum.py [--runs 50] [--catalog config/parts_catalog.yaml]
"""

from __future__ import annotations

import argparse

import numpy as np

from inertia_lab.estimation.parts import DEFAULT_CATALOG, load_parts_catalog
from inertia_lab.estimation.period import PeriodSample, crb_period_std, estimate_period
from inertia_lab.estimation.trifilar import corrected_inertia_from_rate, small_angle_inertia
from inertia_lab.instruments.gx1 import Gx1Config, Gx1Model
from inertia_lab.physics.trifilar import TrifilarConfig, simulate

FS = 100.0
DURATION_S = 75.0


def _true_period(cfg: TrifilarConfig, sample: PeriodSample) -> float:
    """Eq. 33 on the noiseless crossings (1 kHz, interpolated) of the same oscillations."""
    t = np.arange(0.0, DURATION_S, 1e-3)
    w = simulate(cfg, t).phi_dot
    i = np.where(np.sign(w[:-1]) * np.sign(w[1:]) < 0)[0]
    cross = t[i] - w[i] * (t[i + 1] - t[i]) / (w[i + 1] - w[i])
    start = (sample.start_ns or 0) * 1e-9
    j = int(np.argmin(np.abs(cross - start)))
    n = sample.n_oscillations
    return float((cross[j + 2 * n] - cross[j]) / n)


def _measure(cfg: TrifilarConfig, seed: int, traj=None) -> tuple[PeriodSample, object]:
    t = np.arange(0.0, DURATION_S, 1.0 / FS)
    tr = traj if traj is not None else simulate(cfg, t)
    imu = Gx1Model(Gx1Config(rate_hz=FS), np.random.default_rng(seed)).sample(
        tr.phi, tr.phi_dot, -tr.z_ddot)
    s = estimate_period(np.round(t * 1e9).astype(np.int64), imu.gyro_rad_s[:, 2])
    if not s.valid:
        raise SystemExit(f'period detection failed: {s.reason}')
    return s, tr


def _inertias(cfg: TrifilarConfig, seed: int) -> tuple[float, float, float, PeriodSample]:
    s, _ = _measure(cfg, seed)
    corr = corrected_inertia_from_rate(s.period_s, cfg.total_mass_kg, s.rate_amplitudes_rad_s,
                                       cfg.geometry)
    return s.period_s, corr.small_angle_inertia_kg_m2, corr.inertia_kg_m2, s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--runs', type=int, default=50)
    ap.add_argument('--catalog', default=str(DEFAULT_CATALOG))
    args = ap.parse_args()
    catalog = load_parts_catalog(args.catalog)

    print('Paper formula vs truth (undamped, exact period), bare platform:')
    for deg in (20.0, 25.0):
        cfg = TrifilarConfig(initial_twist_deg=deg, viscous_damping_n_m_s=0.0,
                             drag_damping_n_m_s2=0.0)
        truth = cfg.total_inertia_kg_m2
        total = small_angle_inertia(float(cfg.exact_period()), 13.7) / truth - 1
        l_only = small_angle_inertia(cfg.small_angle_period(), 13.7) / truth - 1
        print(f'  {deg:4.1f} deg: Eq.35 error {100 * total:+.3f} %  (L-vs-z0 alone '
              f'{100 * l_only:+.3f} %, amplitude {100 * ((1 + total) / (1 + l_only) - 1):+.3f} %)')

    print('\nPer part (damped, GX1 noise, seed 1): period error vs simulated truth; '
          'part inertia error of Eq.36 (small-angle) and of the corrected inversion')
    print(f'  {"part":26s} {"deg":>4s} {"dT/T plat":>10s} {"dT/T assy":>10s} '
          f'{"I_i Eq.36":>10s} {"I_i corr":>10s}')
    for deg in (20.0, 25.0):
        plat = TrifilarConfig(initial_twist_deg=deg)
        tp, ip_small, ip_corr, sp = _inertias(plat, 1)
        ep = tp / _true_period(plat, sp) - 1
        for part in catalog.parts:
            assy = TrifilarConfig(initial_twist_deg=deg, part_mass_kg=part.mass_kg,
                                  part_inertia_kg_m2=part.inertia_kg_m2)
            ta, ia_small, ia_corr, sa = _inertias(assy, 2)
            ea = ta / _true_period(assy, sa) - 1
            e_small = (ia_small - ip_small) / part.inertia_kg_m2 - 1
            e_corr = (ia_corr - ip_corr) / part.inertia_kg_m2 - 1
            print(f'  {part.name:26s} {deg:4.0f} {100 * ep:+9.4f}% {100 * ea:+9.4f}% '
                  f'{100 * e_small:+9.3f}% {100 * e_corr:+9.4f}%')

    print(f'\nPeriod scatter over {args.runs} seeded noisy runs:')
    t = np.arange(0.0, DURATION_S, 1.0 / FS)
    for label, cfg in (('undamped 3 deg (~0.1 rad/s)', TrifilarConfig(
            initial_twist_deg=3.0, viscous_damping_n_m_s=0.0, drag_damping_n_m_s2=0.0)),
            ('undamped 9 deg (~0.3 rad/s)', TrifilarConfig(
                initial_twist_deg=9.0, viscous_damping_n_m_s=0.0, drag_damping_n_m_s2=0.0)),
            ('damped 25 deg, platform', TrifilarConfig(initial_twist_deg=25.0))):
        traj = simulate(cfg, t)
        ps, amps = [], []
        for k in range(args.runs):
            s, _ = _measure(cfg, 1000 + k, traj)
            ps.append(s.period_s)
            amps.append(s.mean_rate_amplitude_rad_s)
        truth = _true_period(cfg, s)
        sigma = Gx1Config(rate_hz=FS).gyro_sigma_rad_s
        crb = crb_period_std(truth, 20, FS, sigma, float(np.mean(amps)))
        print(f'  {label:32s} mean err {1e6 * (np.mean(ps) - truth):+7.1f} us  '
              f'({100 * (np.mean(ps) / truth - 1):+.4f} %), std {1e6 * np.std(ps, ddof=1):6.1f}'
              f' us, CRB {1e6 * crb:6.1f} us (ratio {np.std(ps, ddof=1) / crb:.2f})')
    print(f'  CRB reference case (3.2 s, 20 osc, 100 Hz, 0.01 rad/s, 0.3 rad/s): '
          f'{1e6 * crb_period_std(3.2, 20, 100.0, 0.01, 0.3):.1f} us')


if __name__ == '__main__':
    main()
