"""``inertia-lab report BAG``: a markdown report with figures of one recorded bag.

See :mod:`inertia_lab.report.builder` for the layout. Estimates come from what the
instruments published; the ``/sim/...`` truth only fills the comparison columns.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from inertia_lab.report.pipeline import build_report

__all__ = ['add_arguments', 'main_report']


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``inertia-lab report``."""
    parser.add_argument('bag', type=Path, help='bag directory (or one .mcap file)')
    parser.add_argument('-o', '--output', type=Path, default=None, metavar='DIR',
                        help='report directory (default: <bag>_report beside the bag)')
    parser.add_argument('--params-file', type=Path, default=None,
                        help='parameter file (default: config/lab.yaml): the estimators read '
                             'their own sections, the rig constants come from it')


def main_report(args: argparse.Namespace) -> int:
    """``inertia-lab report``: write the report, print the path of report.md; 0 on success."""
    path = build_report(args.bag, args.output, args.params_file)
    figures = sorted(p.name for p in path.parent.glob('*.png'))
    print(f'report {path} ({len(figures)} figure(s): {", ".join(figures) or "none"})')
    return 0
