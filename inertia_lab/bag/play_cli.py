"""The options of ``inertia-lab bag play`` (no rclpy): :func:`add_arguments` adds them to a
parser, :func:`parse_remaps` reads ``--remap`` and :func:`compile_pattern` a ``--regex`` or
``--exclude-regex`` (an error is one :class:`~inertia_lab.errors.InertiaLabError` line)."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from inertia_lab.errors import InertiaLabError
from inertia_lab.params.argtypes import non_negative_float, positive_float

__all__ = ['add_arguments', 'compile_pattern', 'parse_remaps']

_TOPIC = re.compile(r'~?/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*\Z')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``bag play``."""
    parser.add_argument('bag', type=Path, help='bag directory or .mcap file')
    parser.add_argument('-r', '--rate', type=positive_float, default=1.0,
                        help='playback speed factor (default 1.0)')
    parser.add_argument('-l', '--loop', action='store_true', help='play again and again')
    parser.add_argument('--start-offset', type=non_negative_float, default=0.0, metavar='S',
                        help='start S seconds into the bag (latched topics re-sent)')
    parser.add_argument('--playback-duration', type=positive_float, default=None, metavar='S',
                        help='play only S seconds of bag time')
    parser.add_argument('--topics', nargs='+', metavar='T', default=None,
                        help='play only these topics')
    parser.add_argument('-e', '--regex', metavar='R', default=None,
                        help='play only topics whose name matches R (re.search)')
    parser.add_argument('-x', '--exclude-regex', metavar='R', default=None,
                        help='do not play topics whose name matches R (re.search)')
    parser.add_argument('-m', '--remap', nargs='+', metavar='OLD:=NEW', default=[],
                        help='publish topic OLD as NEW')
    parser.add_argument('--clock', type=positive_float, nargs='?', const=40.0, default=None,
                        metavar='HZ', help='publish /clock from the bag time at HZ '
                                           '(default 40 Hz)')
    parser.add_argument('--start-paused', action='store_true',
                        help='wait for ~/resume or ~/play_next before the first message')
    parser.add_argument('-d', '--delay', type=non_negative_float, default=0.0, metavar='S',
                        help='wait S seconds (wall) before playing (discovery)')
    parser.add_argument('--wait-for-subscribers', type=non_negative_float, nargs='?', const=10.0,
                        default=None, metavar='S',
                        help='wait (at most S s, default 10) until every topic played has a '
                             'subscriber')


def parse_remaps(items: list[str]) -> dict[str, str]:
    """``['/a:=/b', ...]`` → ``{'/a': '/b'}``; InertiaLabError on a malformed item."""
    out: dict[str, str] = {}
    for item in items:
        old, sep, new = item.partition(':=')
        if not sep or not _TOPIC.match(old) or not _TOPIC.match(new):
            raise InertiaLabError(f'--remap {item!r}: expected OLD:=NEW with two topic names '
                                  '(e.g. /a:=/b)')
        out[old if old.startswith('/') else '/' + old] = new if new.startswith('/') \
            else '/' + new
    return out


def compile_pattern(option: str, pattern: str | None) -> re.Pattern[str] | None:
    """The regex ``pattern`` given to ``option`` (None: not given); InertiaLabError naming
    the option if it does not compile."""
    if pattern is None:
        return None
    try:
        return re.compile(pattern)
    except (re.error, OverflowError, RecursionError) as exc:   # OverflowError: 'a{99999999999}'
        raise InertiaLabError(f'{option} {pattern!r}: {exc}') from None
