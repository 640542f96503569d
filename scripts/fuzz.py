#!/usr/bin/env python3
"""Fuzz the lab's input surfaces for longer than the test suite does (atheris, seeded).

Targets (``test/fuzz/fuzz_harness.py`` says what each allows): ``bag`` (bag files: reader,
``bag info``, decode, salvage, recover), ``params`` (parameter files: safe_load,
load_node_parameters, resolve against every node's specs, the nodes' ``--params-file``
check), ``cli`` (argv of ``inertia-lab`` and its subcommands, the recorder node, the
``--params-file`` check; parsed only, never run). Each target runs ``--seconds`` s in a child
process, from its seed corpus (valid inputs, the real rosbag2's bags in shared/peer-bags among
them) or from ``--corpus DIR/TARGET`` (kept: the run adds what it found there). Prints one line
per target -- inputs run, wall time, result -- and, for a crash, the input file and the command
that reproduces it (the input is kept in ``--corpus`` or the current directory). Exit code 1
if any target crashed.

Usage: python scripts/fuzz.py [--seconds 60] [--seed 1] [--targets bag params cli]
       [--corpus DIR] [--runs N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test' / 'fuzz'))

from fuzz_harness import TARGETS, run_target  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    """Run the targets; 0 if none crashed."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=60.0, help='per target (default 60)')
    parser.add_argument('--runs', type=int, default=None,
                        help='stop a target after this many inputs (default: no limit)')
    parser.add_argument('--seed', type=int, default=1, help='libFuzzer -seed (default 1)')
    parser.add_argument('--targets', nargs='+', choices=TARGETS, default=list(TARGETS))
    parser.add_argument('--corpus', type=Path, default=None,
                        help='keep the corpora in DIR/TARGET (default: a temporary directory)')
    args = parser.parse_args(argv)
    crashed = 0
    with tempfile.TemporaryDirectory(prefix='inertia_lab_fuzz_') as tmp:
        work = Path(tmp)
        for target in args.targets:
            corpus = args.corpus / target if args.corpus else None
            if corpus is not None:
                corpus.mkdir(parents=True, exist_ok=True)
            result = run_target(target, work, runs=args.runs, seconds=args.seconds,
                                seed=args.seed, corpus=corpus)
            if result.clean:
                print(f'{target:7s} {result.runs:8d} inputs in {result.seconds:6.1f} s: '
                      'no crash', flush=True)
                continue
            crashed += 1
            kept = (args.corpus or Path.cwd()) / f'{target}-{result.crash_file.name}' \
                if result.crash_file else None
            if kept is not None:
                kept.write_bytes(result.crash_file.read_bytes())
            print(f'{target:7s} {result.runs:8d} inputs in {result.seconds:6.1f} s: CRASH '
                  f'{result.error}\n        input: {kept}\n        reproduce: python '
                  f'test/fuzz/fuzz_harness.py {target} {kept}', flush=True)
            print(result.log[-4000:], file=sys.stderr)
    return 1 if crashed else 0


if __name__ == '__main__':
    raise SystemExit(main())
