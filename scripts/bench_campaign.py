#!/usr/bin/env python3
"""Benchmark of the default gravitational session: lab time, wall time, their ratio, and
messages published vs recorded per topic (target: >= 20x real time, zero lost).

    .venv/bin/python scripts/bench_campaign.py [--speed 20 40 80] [--drops 3]

Each speed runs the whole default session (gears N, I, II, III, IV; 3 drops of 600 kg) into
a fresh bag under a temporary directory, one speed after the other in one run.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from inertia_lab.bag.reader import read_info
from inertia_lab.cli.campaign import run_campaign
from inertia_lab.cli.summary import published_counts

ROOT = Path(__file__).resolve().parents[1]
STREAMS = ('/drive_wheel/joint_states', '/sim/rig/joint_states', '/transmission/control_pressure')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--speed', type=float, nargs='+', default=[20.0, 40.0, 80.0])
    parser.add_argument('--drops', type=int, default=3)
    args = parser.parse_args()
    print(f'{"speed":>6} {"lab s":>8} {"wall s":>8} {"lab/wall":>9}  '
          + '  '.join(f'{t.split("/")[-2] + "/" + t.split("/")[-1]:>34}' for t in STREAMS))
    with tempfile.TemporaryDirectory() as tmp:
        for speed in args.speed:
            out = Path(tmp) / f'bench_{speed:g}'
            result = run_campaign(argparse.Namespace(
                params_file=ROOT / 'config' / 'lab.yaml', output=out, speed=speed,
                real_time=False, gears=None, drops=args.drops, classical_drops=None,
                quiet=True))
            published = published_counts(out.parent / f'{out.name}_logs')
            recorded = read_info(out).counts
            cells = [f'{published.get(t, 0):>9} pub {recorded.get(t, 0):>9} rec '
                     f'{published.get(t, 0) - recorded.get(t, 0):>5} lost' for t in STREAMS]
            print(f'{speed:>6g} {result.lab_s:>8.1f} {result.wall_s:>8.1f} '
                  f'{result.lab_s / result.wall_s:>9.1f}  ' + '  '.join(cells), flush=True)


if __name__ == '__main__':
    main()
