"""``inertia-lab analyze BAG``: the lab's estimators run offline over a recorded bag.

The work is done by :mod:`inertia_lab.offline` (the same sessions the live estimator nodes
feed); this module is the command line: arguments, tables or JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from inertia_lab.offline.run import run_analyzers, truth_from_bag
from inertia_lab.offline.typed_json import typed_json

__all__ = ['add_arguments', 'main_analyze']


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``inertia-lab analyze``."""
    parser.add_argument('bag', type=Path, help='bag directory (or one .mcap file)')
    parser.add_argument('--params-file', type=Path, default=None,
                        help='parameter file (default: the one the campaign stored in the bag, '
                             'else config/lab.yaml); the estimators read their own sections')
    parser.add_argument('--json', action='store_true',
                        help='print the result as JSON (numbers, booleans, null: '
                             'docs/analyze.schema.json)')
    parser.add_argument('--truth', action='store_true',
                        help='add truth and error %% columns from the simulated truth recorded '
                             'in the bag (/sim/rig/run, /sim/pendulum/run)')


def main_analyze(args: argparse.Namespace) -> int:
    """``inertia-lab analyze``: print the tables (or JSON); 0 on success."""
    result, active = run_analyzers(args.bag, args.params_file)
    if args.json:
        json.dump(typed_json(result), sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write('\n')
        return 0
    truth = truth_from_bag(args.bag) if args.truth else {}
    shown = [a for a in active if _holds(a.name, result)]
    absent = [a.name for a in active if a not in shown]
    print(f'bag {result["bag"]}: {result["messages"]} messages analysed'
          + (f' (nothing for the {" or ".join(absent)} method)' if absent else ''))
    for a in shown:
        print()
        print(a.format_text(result[a.name], truth.get(a.name)))
    return 0


def _holds(name: str, result: dict[str, object]) -> bool:
    """True if the bag holds input for the analyzer or stage ``name`` (δ and the budgets
    need one of the two methods)."""
    def has(method: str) -> bool:
        res = result.get(method)
        if not isinstance(res, dict):
            return False
        if method == 'gravitational':
            return bool(res.get('messages'))
        counts = res.get('counts')
        return isinstance(counts, dict) and bool(counts.get('imu_messages'))
    if name in ('gravitational', 'pendulum'):
        return has(name)
    return has('gravitational') or has('pendulum')
