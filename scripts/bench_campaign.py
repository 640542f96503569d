#!/usr/bin/env python3
"""Benchmark of the campaign: lab time, wall time, their ratio, and messages published vs
recorded per stream topic (targets: >= 20x real time for the gravitational session, the full
default campaign under 120 s of wall time, zero lost).

    .venv/bin/python scripts/bench_campaign.py                 # gravitational session
    .venv/bin/python scripts/bench_campaign.py --full          # the full default campaign
    .venv/bin/python scripts/bench_campaign.py --speed 20 30 40

Each case runs into a fresh bag under a temporary directory, one after the other in one run.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from inertia_lab.bag.reader import read_info
from inertia_lab.cli.campaign import run_campaign
from inertia_lab.cli.summary import published_counts

ROOT = Path(__file__).resolve().parents[1]
STREAMS = ('/drive_wheel/joint_states', '/sim/rig/joint_states',
           '/transmission/control_pressure', '/pendulum/imu/data', '/sim/pendulum/state')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--speed', type=float, nargs='+', default=[None],
                        help='gravitational speed factors to try (default: the config)')
    parser.add_argument('--full', action='store_true',
                        help='the full default campaign (gravitational + pendulum + delta)')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for speed in args.speed:
            out = Path(tmp) / f'bench_{speed}'
            result = run_campaign(argparse.Namespace(
                params_file=ROOT / 'config' / 'lab.yaml', output=out, speed=speed,
                real_time=False, gears=None, drops=None, classical_drops=None,
                pendulum_items=None if args.full else [], pendulum_samples=None,
                starting_run=None if args.full else False, quiet=True))
            published = published_counts(out.parent / f'{out.name}_logs')
            recorded = read_info(out).counts
            shown = 'config' if speed is None else f'{speed:g}'
            print(f'speed {shown}: {len(result.runs)} drops, lab {result.lab_s:.1f} s, '
                  f'wall {result.wall_s:.1f} s, lab/wall {result.lab_s / result.wall_s:.1f}',
                  flush=True)
            for topic in STREAMS:
                if topic in published:
                    pub, rec = published[topic], recorded.get(topic, 0)
                    print(f'    {topic:<34} published {pub:>8}  recorded {rec:>8}  '
                          f'lost {pub - rec}', flush=True)


if __name__ == '__main__':
    main()
