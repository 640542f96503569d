"""Usage errors of the bag and topic tools are one line even when the user's text holds line
breaks (found by fuzzing: argparse quotes some arguments as they are)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

from inertia_lab.cli.main import build_parser


def _error_of(argv: list[str], tmp_path: Path) -> tuple[object, str]:
    from inertia_lab.bag import record_cli as recorder
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            args = build_parser().parse_args(argv)
            if args.command == 'bag' and args.bag_command == 'record':
                recorder.check_arguments(args.parser, args)
        except SystemExit as exc:
            return exc.code, err.getvalue()
    return None, err.getvalue()


@pytest.mark.parametrize('argv', [
    ['bag', 'record', '--topics', 'a\nb', '-o', 'OUT'],
    ['bag', 'record', '--topics', 'x\u2028y\rz', '-o', 'OUT'],
    ['topic', 'echo', '--qos-depth', '1\n2', '/x'],
])
def test_a_line_break_in_an_argument_is_printed_escaped(tmp_path: Path,
                                                        argv: list[str]) -> None:
    argv = [str(tmp_path / 'new') if a == 'OUT' else a for a in argv]
    code, err = _error_of(argv, tmp_path)
    assert code == 1
    assert err.startswith('ERROR: inertia-lab ') and err.endswith('\n')
    assert len(err.splitlines()) == 1, err
    assert re.search(r'\\n|\\r|\\u2028', err), err


def test_a_regex_with_a_huge_repeat_count_is_a_clean_error(tmp_path: Path) -> None:
    code, err = _error_of(['bag', 'record', '-e', 'a{99999999999}', '-o',
                           str(tmp_path / 'new')], tmp_path)
    assert code == 1 and err.startswith('ERROR: '), err
    from inertia_lab.bag.play_cli import compile_pattern
    from inertia_lab.errors import InertiaLabError
    with pytest.raises(InertiaLabError, match=r'a\{99999999999\}'):   # bag play -e
        compile_pattern('-e', 'a{99999999999}')


@pytest.mark.parametrize('argv', [
    ['campaign', '--params-file=--'], ['analyze', 'b', '--params-file=--'],
    ['bag', 'record', '-x--'], ['bag', 'play', 'b', '-e--'],
    ['topic', 'echo', '/x', '--field=--'], ['topic', 'hz', '/x', '--duration=--'],
])
def test_an_option_whose_value_is_the_separator_is_a_usage_error(
        tmp_path: Path, argv: list[str]) -> None:
    # Python 3.11's argparse stored [] as the value (campaign then ran on the default file)
    code, err = _error_of(argv, tmp_path)
    assert code in (1, 2) and 'expected one argument' in err, (code, err)


def test_the_recorder_node_refuses_an_option_whose_value_is_the_separator() -> None:
    from inertia_lab.bag import record_cli as recorder
    with pytest.raises(SystemExit):
        recorder.parse_args(['-x--'])
