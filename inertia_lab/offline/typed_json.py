"""``analyze --json`` typed: numbers as JSON numbers, booleans as booleans, absent values as
null.

An analysis holds the estimates as the live nodes publish them: the text of their
``diagnostic_msgs/KeyValue`` values (so that the campaign compares live and offline text for
text). JSON output converts every such text back at this one edge with
:func:`~inertia_lab.estimation.text.text_value`, the exact inverse of the text the estimators
write (floats by ``repr``). ``docs/analyze.schema.json`` describes the result.
"""

from __future__ import annotations

from typing import Any

from inertia_lab.estimation.text import text_value

__all__ = ['LIST_KEYS', 'TEXT_KEYS', 'typed_json']

#: Keys whose value is text whatever it looks like (names, not quantities).
TEXT_KEYS = frozenset({'bag', 'gear', 'item', 'part', 'name', 'reason', 'notes', 'status',
                       'message', 'method', 'equation', 'phase', 'source'})


#: Keys whose text is always a comma-separated list (one item is still a list), and the
#: suffixes of such keys (the parts of a reduced group, those it misses).
LIST_KEYS = frozenset({'periods_s'})
_LIST_SUFFIXES = ('_parts', '_missing')


def typed_json(obj: Any, key: str = '') -> Any:
    """``obj`` (dicts, lists, text, numbers) with each text value typed (:func:`text_value`;
    a comma-separated list of numbers as a list; under :data:`LIST_KEYS` always a list),
    except under a key of :data:`TEXT_KEYS` or ending in ``_source`` (kept as text; '' as
    null)."""
    if isinstance(obj, dict):
        return {k: typed_json(v, str(k)) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [typed_json(v, key) for v in obj]
    if isinstance(obj, str):
        if key in LIST_KEYS or key.endswith(_LIST_SUFFIXES):
            return [text_value(part) for part in obj.split(',')] if obj else []
        if key in TEXT_KEYS or key.endswith('_source'):
            return obj if obj != '' else None
        if ',' in obj:                       # a list of numbers as text: 'a,b,c'
            items = [text_value(part) for part in obj.split(',')]
            if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in items):
                return items
            return obj
        return text_value(obj)
    if isinstance(obj, float) and obj != obj:
        return None
    return obj
