"""Numbers as the text of ``diagnostic_msgs/KeyValue`` values (the estimates' published form),
and back: :func:`value_text` writes it, :func:`text_value` reads it."""

from __future__ import annotations

import math
import re
from typing import Any

__all__ = ['TextValue', 'finite_number', 'text_value', 'value_text']

#: What :func:`text_value` gives.
TextValue = float | int | bool | str | None
_INT = re.compile(r'[+-]?\d+')
_BOOL = {'true': True, 'false': False, 'True': True, 'False': False}


def value_text(x: Any) -> str:
    """``x`` as text: floats (numpy's too) by ``repr`` of the Python float (an exact round
    trip through ``float()``), ``None`` as '' (never 'nan' for "not determined"), booleans as
    'true'/'false', anything else by ``str``."""
    if x is None:
        return ''
    if isinstance(x, bool):
        return 'true' if x else 'false'
    if isinstance(x, float):
        return repr(float(x))       # numpy 2's repr of np.float64 is 'np.float64(...)'
    return str(x)


def text_value(text: str) -> TextValue:
    """The inverse of :func:`value_text`, for JSON: '' → None; ``true``/``false`` (either case
    of the first letter) → bool; an integer literal → int; a float literal → float (not
    finite: None, as JSON has no NaN); any other text → itself."""
    if text == '':
        return None
    if text in _BOOL:
        return _BOOL[text]
    if _INT.fullmatch(text):
        return int(text)
    try:
        x = float(text)
    except ValueError:
        return text
    return x if math.isfinite(x) else None


def finite_number(value: object) -> float | None:
    """A finite number, given as such or as its text (a published value); None for anything
    else ('' and 'nan' included)."""
    if not isinstance(value, (str, int, float)) or value == '':
        return None
    try:
        x = float(value)
    except ValueError:
        return None
    return x if math.isfinite(x) else None
