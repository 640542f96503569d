"""argparse value types shared by the CLI commands (numbers parsed, never evaluated), and
the lab's ArgumentParser."""

from __future__ import annotations

import argparse
import math
from typing import Any

__all__ = ['LabArgumentParser', 'non_negative_float', 'non_negative_int', 'positive_float',
           'positive_int']


class LabArgumentParser(argparse.ArgumentParser):
    """ArgumentParser without Python 3.11's slip on an option's value ``--``.

    Given attached (``-x--``, ``--opt=--``), 3.11 drops the ``--`` as if it separated
    positionals and stores ``[]`` as the option's value -- a list where a string or number
    belongs, which the command then trips over (found by fuzzing). Here that is the usage
    error ``-x --`` already gives: "expected one argument". Subparsers inherit the class.
    """

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> Any:
        if action.option_strings and action.nargs is None and arg_strings == ['--']:
            raise argparse.ArgumentError(action, 'expected one argument')
        return super()._get_values(action, arg_strings)


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'must be finite: {text!r}')
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f'must be > 0: {text!r}')
    return value


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f'must be >= 0: {text!r}')
    return value


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None


def positive_int(text: str) -> int:
    """An integer > 0."""
    value = _int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'must be > 0: {text!r}')
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be >= 0: {text!r}')
    return value
