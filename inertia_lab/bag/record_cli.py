"""The options of the ``recorder`` node and of ``inertia-lab bag record`` (no rclpy).

:func:`add_arguments` adds them to a parser, :func:`check_arguments` validates them (regexes
compiled into ``args.include`` / ``args.exclude``, absolute ``--topics``, split size, an output
that does not exist yet), :func:`parse_args` does both for the node's own argv (a usage error is
one ``ERROR:`` line and exit code 1) and :func:`recording_options` turns the checked options
into :class:`~inertia_lab.bag.recording.RecordingOptions`.
"""

from __future__ import annotations

import argparse
import datetime
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from inertia_lab.bag.recording import DEFAULT_CHUNK_INTERVAL_S, RecordingOptions, TopicSelection
from inertia_lab.bag.writer import COMPRESSIONS, MIN_SPLIT_SIZE
from inertia_lab.params.argtypes import LabArgumentParser, non_negative_float, non_negative_int

__all__ = ['add_arguments', 'check_arguments', 'default_output', 'parse_args',
           'recording_options']


class _Parser(LabArgumentParser):
    def error(self, message: str) -> NoReturn:
        print(f'ERROR: {message}', file=sys.stderr)
        raise SystemExit(1)


def default_output(now: datetime.datetime | None = None) -> Path:
    """The default bag directory: ``bags/inertia_lab_YYYYmmdd_HHMMSS`` (local time)."""
    now = now or datetime.datetime.now()
    return Path('bags') / now.strftime('inertia_lab_%Y%m%d_%H%M%S')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the recorder's options to ``parser`` (the node's and ``bag record``'s)."""
    parser.add_argument('-o', '--output', type=Path, default=None,
                        help='bag directory to create (must not exist); default '
                             'bags/inertia_lab_YYYYmmdd_HHMMSS')
    sel = parser.add_mutually_exclusive_group()
    sel.add_argument('-a', '--all', action='store_true',
                     help='also record /rosout and /parameter_events (default: the lab topics '
                          'and every further discovered topic except those two)')
    sel.add_argument('--topics', nargs='+', metavar='T', default=None,
                     help='record only these topics')
    parser.add_argument('-e', '--regex', metavar='R', default=None,
                        help='record only topics whose name matches R (re.search)')
    parser.add_argument('-x', '--exclude-regex', metavar='R', default=None,
                        help='do not record topics whose name matches R (re.search)')
    parser.add_argument('-b', '--max-bag-size', type=non_negative_int, default=0,
                        metavar='BYTES',
                        help='start a new file of the bag once the current one is this big '
                             '(bytes; 0 = no split, else at least 4096)')
    parser.add_argument('-d', '--max-bag-duration', type=non_negative_float, default=0.0,
                        metavar='S',
                        help='start a new file of the bag every S seconds of log time '
                             '(0 = no split)')
    parser.add_argument('--max-chunk-interval', type=non_negative_float,
                        default=DEFAULT_CHUNK_INTERVAL_S, metavar='S',
                        help='write the open chunk to the file at the latest S seconds of wall '
                             'time after its first message, or at its size limit (1 MiB), '
                             'whichever comes first: a killed recorder loses at most that '
                             f'much (0 = by size only; default {DEFAULT_CHUNK_INTERVAL_S:g})')
    parser.add_argument('--compression-format', choices=COMPRESSIONS, default='none',
                        help='compress each MCAP chunk (zstd, as rosbag2\'s MCAP storage '
                             'presets do; the files stay .mcap)')
    parser.add_argument('--use-sim-time', action='store_true',
                        help='log time from /clock (lab time); same as '
                             '--ros-args -p use_sim_time:=true')


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Validate the options of :func:`add_arguments` (``parser.error`` on a bad one)."""
    args.include = args.exclude = None
    for name in ('regex', 'exclude_regex'):
        text = getattr(args, name)
        if text is not None:
            try:
                pattern = re.compile(text)
            except (re.error, OverflowError, RecursionError) as exc:  # 'a{99999999999}'
                parser.error(f'--{name.replace("_", "-")} {text!r}: {exc}')
            setattr(args, 'include' if name == 'regex' else 'exclude', pattern)
    if args.topics is not None:
        bad = [t for t in args.topics if not t.startswith('/')]
        if bad:
            parser.error('--topics: names must be absolute (start with /): ' + ' '.join(bad))
    if 0 < args.max_bag_size < MIN_SPLIT_SIZE:
        parser.error(f'--max-bag-size {args.max_bag_size}: must be 0 (no split) or at least '
                     f'{MIN_SPLIT_SIZE} bytes')
    if args.output is None:
        args.output = default_output()
    if args.output.exists():
        parser.error(f'output {args.output} exists already; not overwriting it')


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """Parse the recorder's own arguments (ROS arguments removed, no program name)."""
    parser = _Parser(prog='recorder', description='Record lab topics into a rosbag2 MCAP bag.')
    add_arguments(parser)
    args = parser.parse_args(list(argv))
    check_arguments(parser, args)
    return args


def recording_options(args: argparse.Namespace) -> RecordingOptions:
    """The options checked by :func:`check_arguments` as :class:`RecordingOptions`."""
    selection = TopicSelection(
        listed=tuple(args.topics) if args.topics is not None else None,
        include_infra=bool(args.all), exclude=args.exclude, include=args.include)
    return RecordingOptions(args.output, selection, compression=args.compression_format,
                            max_bag_size=args.max_bag_size,
                            max_bag_duration_s=args.max_bag_duration,
                            max_chunk_interval_s=args.max_chunk_interval,
                            use_sim_time=bool(args.use_sim_time))
