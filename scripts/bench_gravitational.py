#!/usr/bin/env python3
"""Benchmark the gravitational method: accuracy per gear, and offline ``analyze`` throughput.

1. Accuracy: drops on the default simulated rig (the simulator node's own models,
   :class:`~inertia_lab.physics.rig.DropTrajectory` sampled by
   :class:`~inertia_lab.instruments.rs38.RS38Encoder`), ``--drops`` per gear with the 600 kg
   weight (computer-assisted, Eq. 22) and as many with 500 kg (classical, Eq. 19 needs two
   masses), all fed to one :class:`GravitationalSession`; per gear the error vs the true
   inertia of both methods (and of Eq. 22 with the paper's velocity line fit).
2. Throughput: the same samples written to a synthetic MCAP bag with BagWriter, then
   :func:`inertia_lab.cli.analyze.analyze_bag` timed (samples/s, bag read + decode + session);
   also the session alone.

Usage: python scripts/bench_gravitational.py [--drops 3] [--rate 100] [--repeat 3]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from inertia_lab.bag.writer import BagWriter, default_typestore
from inertia_lab.cli.analyze import analyze_bag
from inertia_lab.estimation.gravitational_session import GravitationalSession, drop_config_from
from inertia_lab.instruments.rs38 import EncoderConfig, RS38Encoder
from inertia_lab.params import load_node_parameters, resolve
from inertia_lab.params.gravitational import GRAVITATIONAL_SPECS
from inertia_lab.params.nodes import RIG_SPECS, drop_from, gear_loads_from
from inertia_lab.params.spec import GEARS
from inertia_lab.physics.rig import DropTrajectory

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / 'config' / 'lab.yaml'
NS = 1_000_000_000
T0_NS = 1_700_000_000 * NS


def campaign_samples(drops: int, rate_hz: float, masses: tuple[float, ...] = (600.0, 500.0),
                     rest_s: float = 2.0) -> list[tuple[str, object]]:
    """The lab's messages of a campaign, in time order: ('gear', label), ('mass', kg) and
    ('js', (stamp_ns, position, velocity))."""
    rig = resolve(RIG_SPECS, load_node_parameters(PARAMS, 'rs38_encoder'), node='rs38_encoder',
                  ignore=('use_sim_time',))
    loads = gear_loads_from(rig)
    enc = RS38Encoder(EncoderConfig(rig['pulses_per_rev'], rate_hz, 0.0),
                      np.random.default_rng(0))
    period = enc.config.period_ns
    out: list[tuple[str, object]] = []
    k = T0_NS // period
    offset = 0.0
    for gear in GEARS:
        out.append(('gear', gear))
        for mass in masses:
            out.append(('mass', mass))
            for _ in range(drops):
                tr = DropTrajectory(drop_from(rig, mass), loads[gear])
                n_rest = int(rest_s * rate_hz)
                release_k = k + n_rest
                n = n_rest + int(math.ceil((tr.stop_time_s + rest_s) * rate_hz))
                ks = np.arange(k, k + n, dtype=np.int64)
                stamps = ks * period
                theta, _, _ = tr.state((ks - release_k) * period * 1e-9)
                for s in enc.sample(stamps, theta + offset):
                    out.append(('js', (s.stamp_ns, s.position_rad, s.velocity_rad_s)))
                offset += tr.stop_angle_rad
                k += n
    return out


def session_config():  # type: ignore[no-untyped-def]
    p = resolve(GRAVITATIONAL_SPECS, load_node_parameters(PARAMS, 'gravitational_estimator'),
                node='gravitational_estimator', ignore=('use_sim_time',))
    return drop_config_from(p)


def feed(session: GravitationalSession, msgs: list[tuple[str, object]]) -> int:
    names = ['drive_sprocket']
    n = 0
    for kind, value in msgs:
        if kind == 'js':
            s, p, v = value  # type: ignore[misc]
            session.on_sample(s // NS, s % NS, names, (p,), (v,))
            n += 1
        elif kind == 'gear':
            session.on_gear(value)  # type: ignore[arg-type]
        else:
            session.on_drop_mass(value)  # type: ignore[arg-type]
    session.finish()
    return n


def write_bag(path: Path, msgs: list[tuple[str, object]]) -> int:
    ts = default_typestore()
    JS = ts.types['sensor_msgs/msg/JointState']
    Header = ts.types['std_msgs/msg/Header']
    Time = ts.types['builtin_interfaces/msg/Time']
    String = ts.types['std_msgs/msg/String']
    Float64 = ts.types['std_msgs/msg/Float64']
    n = 0
    last = T0_NS
    with BagWriter(path) as bag:
        for kind, value in msgs:
            if kind == 'js':
                s, p, v = value  # type: ignore[misc]
                m = JS(header=Header(stamp=Time(sec=s // NS, nanosec=s % NS), frame_id=''),
                       name=['drive_sprocket'], position=np.array([p]),
                       velocity=np.array([v]), effort=np.array([math.nan]))
                bag.write('/drive_wheel/joint_states', 'sensor_msgs/msg/JointState', s,
                          ts.serialize_cdr(m, 'sensor_msgs/msg/JointState'))
                last = s
                n += 1
            elif kind == 'gear':
                bag.write('/transmission/gear', 'std_msgs/msg/String', last,
                          ts.serialize_cdr(String(data=value), 'std_msgs/msg/String'))
            else:
                bag.write('/rig/drop_mass', 'std_msgs/msg/Float64', last,
                          ts.serialize_cdr(Float64(data=float(value)),  # type: ignore[arg-type]
                                           'std_msgs/msg/Float64'))
    return n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--drops', type=int, default=3, help='drops per gear and mass')
    ap.add_argument('--rate', type=float, default=100.0, help='encoder rate, Hz')
    ap.add_argument('--repeat', type=int, default=3, help='timing repetitions (best is kept)')
    args = ap.parse_args()
    rig = resolve(RIG_SPECS, load_node_parameters(PARAMS, 'rs38_encoder'), node='rs38_encoder',
                  ignore=('use_sim_time',))
    truth = {g: float(rig[f'gears.{g}.inertia_kg_m2']) for g in GEARS}
    msgs = campaign_samples(args.drops, args.rate)
    session = GravitationalSession(session_config())
    n = feed(session, msgs)
    d = session.to_dict()
    print(f'Accuracy: {args.drops} drops per gear of 600 kg and of 500 kg, encoder '
          f'{args.rate:g} Hz, {n} samples')
    print(f'{"gear":>4} {"truth":>8} {"Eq.22 pos":>10} {"err %":>7} {"Eq.22 vel":>10} '
          f'{"err %":>7} {"std":>6} {"Eq.19":>8} {"err %":>7}  invalid')
    for gear in GEARS:
        runs = [r for r in d['runs'] if r['gear'] == gear and r['mass_kg'] == 600.0]
        ok = [r for r in runs if r['valid']]
        pos = [r['i_echiv_position_kg_m2'] for r in ok]
        vel = [r['i_echiv_velocity_kg_m2'] for r in ok]
        cl = d['classical'].get(gear, {}).get('i_echiv_kg_m2')
        t = truth[gear]

        def e(x: float | None) -> str:
            return f'{100 * (x - t) / t:+7.2f}' if x is not None else f'{"–":>7}'
        mp = float(np.mean(pos)) if pos else None
        mv = float(np.mean(vel)) if vel else None
        sd = float(np.std(pos, ddof=1)) if len(pos) > 1 else 0.0
        bad = sum(1 for r in d['runs'] if r['gear'] == gear and not r['valid'])
        print(f'{gear:>4} {t:8.1f} {mp or math.nan:10.1f} {e(mp)} {mv or math.nan:10.1f} '
              f'{e(mv)} {sd:6.2f} {cl or math.nan:8.1f} {e(cl)}  {bad}')

    best_s = math.inf
    for _ in range(args.repeat):
        s = GravitationalSession(session_config())
        t0 = time.perf_counter()
        feed(s, msgs)
        best_s = min(best_s, time.perf_counter() - t0)
    print(f'\nSession alone: {n / best_s:,.0f} samples/s')
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        write_bag(bag, msgs)
        best = math.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            out = analyze_bag(bag, PARAMS)
            best = min(best, time.perf_counter() - t0)
        same = [r['i_echiv_kg_m2'] for r in out['gravitational']['runs']] == \
            [r['i_echiv_kg_m2'] for r in d['runs']]
        print(f'Offline analyze (bag read + decode + session): {n} samples in {best:.3f} s = '
              f'{n / best:,.0f} samples/s (target >= 100,000); results equal to the direct '
              f'feed: {same}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
