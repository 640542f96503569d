#!/usr/bin/env python3
"""Benchmark of the offline analysis of a campaign bag: ``inertia-lab analyze BAG --json`` and
``inertia-lab report BAG`` with every usable CPU (independent steps side by side) beside the
same commands pinned to one core (the steps one after the other), in one run.

    .venv/bin/python scripts/bench_offline.py BAG [--repeat 3]

BAG: a bag of the default campaign (``scripts/run-campaign.sh`` writes one under ``bags/``).
Both variants must print the same JSON; the script says so, and exits 1 if not.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, '-m', 'inertia_lab.cli.main']


def _timed(cmd: list[str]) -> tuple[float, str]:
    t0 = time.monotonic()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    return time.monotonic() - t0, proc.stdout


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('bag', type=Path)
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args()
    same = True
    with tempfile.TemporaryDirectory() as tmp:
        for name, sub in (('analyze --json', ['analyze', str(args.bag), '--json']),
                          ('report', ['report', str(args.bag), '-o', f'{tmp}/report'])):
            walls: dict[str, list[float]] = {'all CPUs': [], 'one core': []}
            outputs: dict[str, str] = {}
            for _ in range(args.repeat):
                for label, prefix in (('all CPUs', []), ('one core', ['taskset', '-c', '0'])):
                    wall, out = _timed([*prefix, *CLI, *sub])
                    walls[label].append(wall)
                    outputs[label] = out.replace(tmp, 'TMP')
            same &= outputs['all CPUs'] == outputs['one core']
            a, b = (statistics.median(walls[k]) for k in ('all CPUs', 'one core'))
            print(f'{name:16s} all CPUs median {a:6.2f} s, one core median {b:6.2f} s, '
                  f'ratio {b / a:4.2f}x ({args.repeat} runs each, alternating)')
    print('same output on one core and on all CPUs: ' + ('yes' if same else 'NO'))
    return 0 if same else 1


if __name__ == '__main__':
    raise SystemExit(main())
