#!/usr/bin/env python3
"""Monte Carlo benchmark of the new estimators against the paper's methods (seeded).

1. Gravitational (``--runs`` drops per gear, default 200): each drop is the pure simulator
   (:class:`~inertia_lab.physics.rig.DropTrajectory`, default speed-dependent friction of
   config/lab.yaml) sampled by :class:`~inertia_lab.instruments.rs38.RS38Encoder` at 100 Hz
   with a random count phase and a random sampling phase, fed to a
   :class:`GravitationalSession` (the live node's and analyze's code path). Per gear: bias and
   standard deviation of I by the paper's Eq. 22 (position fit, tail dropped) and by the joint
   fit, the joint fit's Cramér–Rao bound of the quantisation (q²/12), the ratio std/CRB, the
   coverage of the 95 % interval the fit reports and its mean coverage factor k95 = half-width
   / u (1.96 for a normal error; lower for the light-tailed count error), and beside it the
   coverage that +-1.96 u would have had and the kurtosis of (I - truth)/u (3 if normal).
2. Pendulum (``--swings`` per item, default 200; with ``--only pendulum`` it is ``--runs``):
   the exact-geometry damped simulator with the GX1 gyro model, φ0 = 25°, one sample of 20
   oscillations per seeded noise draw; per item: bias of the total I by the paper's Eq. 35
   and bias/std/u/coverage of the exact damped fit (:mod:`inertia_lab.estimation.pendulum_fit`),
   the period std against its Cramér-Rao bound; per part the same for I_i = I_p-i - I_p.
3. Uncertainty budget (:mod:`inertia_lab.estimation.uncertainty`): analytic vs Monte Carlo
   standard uncertainty of I_echiv, each part's I, I_pr, I_EP and δ.

Usage: python scripts/bench_uncertainty.py [--runs 200] [--swings 200] [--seed 1]
       [--only gravitational|pendulum|budget]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from inertia_lab.estimation.gravitational_session import GravitationalSession
from inertia_lab.instruments.rs38 import EncoderConfig, RS38Encoder
from inertia_lab.params import load_node_parameters, resolve
from inertia_lab.params.nodes import RIG_SPECS, drop_from, gear_loads_from
from inertia_lab.params.spec import GEARS
from inertia_lab.physics.rig import DropTrajectory

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'scripts'))
PARAMS = ROOT / 'config' / 'lab.yaml'
Z95 = 1.959963984540054
NS = 1_000_000_000
T0_NS = 1_700_000_000 * NS


def _rig():  # type: ignore[no-untyped-def]
    return resolve(RIG_SPECS, load_node_parameters(PARAMS, 'rs38_encoder'), node='rs38_encoder',
                   ignore=('use_sim_time',))


def gravitational(runs: int, seed: int) -> bool:
    from bench_gravitational import session_config

    rig = _rig()
    loads = gear_loads_from(rig)
    cfg = session_config()
    q = cfg.resolution_rad
    rate = float(rig['sample_rate_hz'])
    print(f'== gravitational: {runs} drops of 600 kg per gear, 100 Hz, q = 2π/4096, seed '
          f'{seed} ==')
    print(f'{"gear":>4} {"I true":>8} | {"paper bias %":>12} {"std %":>7} | '
          f'{"joint bias %":>12} {"std %":>7} {"CRB %":>7} {"std/CRB":>7} {"cover95":>7} '
          f'{"u(I) %":>7} {"k95":>5} {"1.96u":>6} {"kurt":>5} {"fails":>5}')
    ok_all = True
    for gi, gear in enumerate(GEARS):
        rng = np.random.default_rng([seed, gi])
        load = loads[gear]
        tr = DropTrajectory(drop_from(rig, 600.0), load)
        truth = load.inertia_kg_m2
        session = GravitationalSession(cfg)
        session.on_gear(gear)
        session.on_drop_mass(600.0)
        enc = RS38Encoder(EncoderConfig(rig['pulses_per_rev'], rate, 0.0), rng)
        period = enc.config.period_ns
        names = ['drive_sprocket']
        k = T0_NS // period
        for _ in range(runs):
            n_rest = int(1.5 * rate)
            n = n_rest + int(math.ceil((tr.stop_time_s + 1.5) * rate))
            ks = np.arange(k, k + n, dtype=np.int64)
            stamps = ks * period
            t_rel = (ks - k - n_rest) * period * 1e-9 - rng.uniform(0, 1 / rate)
            theta, _, _ = tr.state(t_rel)
            phi = rng.uniform(0, q)
            counts = enc.counts(theta + phi + session.last_count * q
                                if session.last_count is not None else theta + phi)
            on = session.on_sample
            for s, c in zip(stamps.tolist(), counts.tolist()):
                on(s // NS, s % NS, names, (c * q,), (0.0,))
            k += n
        session.finish()
        paper = np.array([r.i_echiv_kg_m2 if r.valid else np.nan for r in session.results])
        jf = session.joint_fits
        est = np.array([j.inertia_kg_m2 if j.valid else np.nan for j in jf])
        se = np.array([j.se['I'] if j.valid else np.nan for j in jf])
        crb = np.array([j.crb_se['I'] if j.valid else np.nan for j in jf])
        ci = np.array([j.ci95['I'] if j.valid else (np.nan, np.nan) for j in jf])
        good = np.isfinite(est)
        e = est[good]
        # the interval the estimator reports (from its propagated error distribution)
        lo, hi = ci[good, 0], ci[good, 1]
        cover = float(np.mean((lo <= truth) & (truth <= hi)))
        k95 = float(np.mean((hi - lo) / 2 / se[good]))
        normal = float(np.mean(np.abs(e - truth) <= Z95 * se[good]))   # +-1.96 u, side by side
        z = (e - truth) / se[good]
        kurt = float(np.mean(z ** 4) / np.mean(z ** 2) ** 2)   # 3 for a normal error
        bias = (np.mean(e) - truth) / truth * 100
        std = np.std(e, ddof=1) / truth * 100
        crb_pct = float(np.mean(crb[good])) / truth * 100
        pb = (np.nanmean(paper) - truth) / truth * 100
        ps = np.nanstd(paper, ddof=1) / truth * 100
        ratio = std / crb_pct
        print(f'{gear:>4} {truth:8.1f} | {pb:12.4f} {ps:7.4f} | {bias:12.5f} {std:7.4f} '
              f'{crb_pct:7.4f} {ratio:7.3f} {cover:7.3f} '
              f'{float(np.mean(se[good])) / truth * 100:7.4f} {k95:5.2f} {normal:6.3f} '
              f'{kurt:5.2f} {int(np.sum(~good)):5d}')
        ok = abs(bias) <= 0.05 and ratio <= 1.5 and 0.93 <= cover <= 0.97
        ok_all &= ok
    print('criteria (|bias| <= 0.05 %, std <= 1.5 CRB, coverage 93-97 %):',
          'met' if ok_all else 'NOT met')
    return ok_all


def pendulum(runs: int, seed: int) -> bool:
    """Per item at phi0 = 25 deg: one simulated trajectory, ``runs`` seeded GX1 noise draws,
    one sample of 20 oscillations each; total and part inertia by Eq. 35/36 and by the exact
    damped fit (pendulum_fit), period std vs CRB, coverage of the 95 % interval."""
    from inertia_lab.estimation.parts import DEFAULT_CATALOG, load_parts_catalog
    from inertia_lab.estimation.pendulum_fit import fit_inertia, period_dof, period_stderr
    from inertia_lab.estimation.period import crb_period_std, estimate_period
    from inertia_lab.instruments.gx1 import Gx1Config, Gx1Model
    from inertia_lab.physics.trifilar import TrifilarConfig, simulate

    fs, dur = 100.0, 75.0
    t = np.arange(0.0, dur, 1.0 / fs)
    stamps = np.round(t * 1e9).astype(np.int64)
    gx = Gx1Config(rate_hz=fs)
    items = [('platform', 0.0, 0.0)] + [(p.name, p.mass_kg, p.inertia_kg_m2)
                                        for p in load_parts_catalog(DEFAULT_CATALOG).parts]
    print(f'== pendulum: {runs} seeded GX1 noise draws per item, phi0 = 25 deg, damped, one '
          f'sample of 20 oscillations, seed {seed} ==')
    print(f'{"item":>26} {"I true":>8} | {"Eq35 bias %":>11} | {"fit bias %":>10} {"std %":>7} '
          f'{"u %":>7} {"cover95":>7} {"Tstd/CRB":>8} | {"part Eq36 %":>11} {"part fit %":>10} '
          f'{"part std %":>10} {"p.cover":>7}')
    ok_all = True
    plat = None
    for ii, (name, m, inertia) in enumerate(items):
        cfg = TrifilarConfig(initial_twist_deg=25.0, part_mass_kg=m, part_inertia_kg_m2=inertia)
        tr = simulate(cfg, t)
        truth = cfg.total_inertia_kg_m2
        est, u, small, per, amp, kk = [], [], [], [], [], []
        for k in range(runs):
            imu = Gx1Model(gx, np.random.default_rng([seed, ii, k])).sample(
                tr.phi, tr.phi_dot, -tr.z_ddot)
            s = estimate_period(stamps, imu.gyro_rad_s[:, 2])
            if not s.valid:
                est.append(np.nan), u.append(np.nan), small.append(np.nan), kk.append(np.nan)
                continue
            r = fit_inertia(s.period_s, cfg.total_mass_kg, s.rate_amplitudes_rad_s,
                            cfg.geometry, u_period_s=period_stderr(s.crossing_stamps_ns),
                            period_dof=period_dof(len(s.crossing_stamps_ns)))
            est.append(r.inertia_kg_m2), u.append(r.u_kg_m2), kk.append(
                (r.ci95_high_kg_m2 - r.inertia_kg_m2) / r.u_kg_m2)
            small.append(r.small_angle_inertia_kg_m2)
            per.append(s.period_s), amp.append(s.mean_rate_amplitude_rad_s)
        e, uu, sm = np.array(est), np.array(u), np.array(small)
        bias = (np.nanmean(e) - truth) / truth * 100
        std = np.nanstd(e, ddof=1) / truth * 100
        kf = np.array(kk)
        cover = float(np.nanmean(np.abs(e - truth) <= kf * uu))
        crb = crb_period_std(float(np.mean(per)), 20, fs, gx.gyro_sigma_rad_s,
                             float(np.mean(amp)))
        ratio = float(np.std(per, ddof=1)) / crb
        line = (f'{name:>26} {truth:8.4f} | {(np.nanmean(sm) / truth - 1) * 100:11.4f} | '
                f'{bias:10.5f} {std:7.4f} {np.nanmean(uu) / truth * 100:7.4f} {cover:7.3f} '
                f'{ratio:8.3f} |')
        ok = abs(bias) <= 0.05 and ratio <= 1.5 and 0.93 <= cover <= 0.97
        if plat is None:
            plat = (e, uu, sm, truth)
        else:
            pe, pu, psm, _ = plat
            part = e - pe
            pu2 = np.hypot(uu, pu)
            pb = (np.nanmean(part) - inertia) / inertia * 100
            pcov = float(np.nanmean(np.abs(part - inertia) <= kf * pu2))
            line += (f' {(np.nanmean(sm - psm) / inertia - 1) * 100:11.4f} {pb:10.5f} '
                     f'{np.nanstd(part, ddof=1) / inertia * 100:10.4f} {pcov:7.3f}')
            ok &= abs(pb) <= 0.05
        print(line)
        ok_all &= ok
    print('criteria (|bias| <= 0.05 %, period std <= 1.5 CRB, coverage 93-97 %):',
          'met' if ok_all else 'NOT met')
    return ok_all


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--runs', type=int, default=200)
    ap.add_argument('--swings', type=int, default=200)
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--only', choices=('gravitational', 'pendulum', 'budget'))
    a = ap.parse_args(argv)
    t = time.time()
    if a.only in (None, 'gravitational'):
        gravitational(a.runs, a.seed)
    if a.only in (None, 'pendulum'):
        pendulum(a.runs if a.only == 'pendulum' else a.swings, a.seed)
    if a.only in (None, 'budget'):
        try:
            from inertia_lab.estimation.uncertainty import benchmark_budget
        except ImportError:
            benchmark_budget = None
        if benchmark_budget is not None:
            benchmark_budget(a.seed)
    print(f'({time.time() - t:.0f} s)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
