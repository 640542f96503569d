"""Numbers as the text of ``diagnostic_msgs/KeyValue`` values (the estimates' published form)."""

from __future__ import annotations

from typing import Any

__all__ = ['value_text']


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
