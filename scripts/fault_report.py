#!/usr/bin/env python3
"""Fault report: run the fault suite's scenarios and print what the lab did with each fault.

Rows come from three groups (each the code path its automated tests exercise):

- sensor faults, offline (:mod:`inertia_lab.scenarios.sensor_faults`): the rig + RS-38 or the
  pendulum + 3DM-GX1 with one injected fault, fed through the estimator core the live node
  uses, compared with the same run without the fault;
- crashes and time (:mod:`inertia_lab.scenarios.crash_time`): the real nodes as processes,
  one SIGKILL / restart / clock stall / jump back / campaign signal each (ROS_DOMAIN_ID 98);
- bad input (the fuzz harness, ``test/fuzz/fuzz_harness.py``): a seeded, bounded atheris run
  per input surface; a row is "detected" when every input was either accepted or refused with
  the project's one-line error.

Columns: fault, detected (yes/no), estimate (invalid / widened / unaffected, or '-' where no
estimate is involved), messages lost (published but not recorded or not received; '-' where
nothing is recorded). ``--only sensor|crash|input`` runs one group; ``--markdown`` prints a
Markdown table.

Usage: python scripts/fault_report.py [--only sensor|crash|input] [--markdown]
       [--fuzz-runs 300]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEADER = ('fault', 'detected', 'estimate', 'messages lost')


def sensor_rows() -> list[tuple[str, str, str, str]]:
    """One row per sensor-fault scenario (offline)."""
    from inertia_lab.scenarios.sensor_faults import run_fault_scenarios
    return [(f'{o.instrument}: {o.fault}', 'yes' if o.detected else 'no', o.estimate_marking,
             str(o.messages_lost)) for o in run_fault_scenarios()]


def crash_rows() -> list[tuple[str, str, str, str]]:
    """One row per crash / time fault (processes on ROS_DOMAIN_ID 98)."""
    os.environ['ROS_DOMAIN_ID'] = os.environ.get('INERTIA_LAB_FAULT_DOMAIN', '98')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    from inertia_lab.scenarios.crash_time import run_all
    with tempfile.TemporaryDirectory(prefix='fault_report_') as tmp:
        return [o.row() for o in run_all(Path(tmp))]


def input_rows(runs: int) -> list[tuple[str, str, str, str]]:
    """One row per fuzzed input surface: a seeded run of ``runs`` inputs each."""
    harness = ROOT / 'test' / 'fuzz' / 'fuzz_harness.py'
    rows = []
    with tempfile.TemporaryDirectory(prefix='fault_fuzz_') as tmp:
        seeds = Path(tmp) / 'seeds'
        subprocess.run([sys.executable, str(harness), 'seeds', str(seeds)], check=True,
                       capture_output=True)
        for target, label in (('bag', 'corrupt / truncated bag files'),
                              ('params', 'malformed parameter files'),
                              ('cli', 'malformed command lines')):
            out = Path(tmp) / target
            out.mkdir()
            proc = subprocess.run(
                [sys.executable, str(harness), target, f'-runs={runs}', '-seed=1',
                 f'-artifact_prefix={out}/', str(seeds / target)],
                capture_output=True, text=True)
            crashes = list(out.glob('crash-*'))
            clean = proc.returncode == 0 and not crashes
            rows.append((f'{label} ({runs} fuzzed inputs)', 'yes' if clean else 'no', '-',
                         '-'))
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--only', choices=('sensor', 'crash', 'input'), default=None)
    parser.add_argument('--markdown', action='store_true')
    parser.add_argument('--fuzz-runs', type=int, default=300)
    args = parser.parse_args()
    rows: list[tuple[str, str, str, str]] = []
    if args.only in (None, 'sensor'):
        rows += sensor_rows()
    if args.only in (None, 'crash'):
        rows += crash_rows()
    if args.only in (None, 'input'):
        rows += input_rows(args.fuzz_runs)
    if args.markdown:
        print('| ' + ' | '.join(HEADER) + ' |')
        print('| --- | --- | --- | --- |')
        for row in rows:
            print('| ' + ' | '.join(row) + ' |')
    else:
        width = max(len(r[0]) for r in rows) if rows else 10
        print(f'{HEADER[0]:<{width}}  {HEADER[1]:>8}  {HEADER[2]:>10}  {HEADER[3]:>13}')
        for fault, detected, estimate, lost in rows:
            print(f'{fault:<{width}}  {detected:>8}  {estimate:>10}  {lost:>13}')
    undetected = [r[0] for r in rows if r[1] != 'yes']
    print(f'\n{len(rows)} faults, {len(rows) - len(undetected)} detected'
          + (f'; NOT detected: {", ".join(undetected)}' if undetected else ''))
    return 0 if not undetected else 1


if __name__ == '__main__':
    sys.exit(main())
