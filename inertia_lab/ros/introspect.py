"""Message and QoS introspection shared by ``inertia-lab topic`` and ``inertia-lab bag``.

- :func:`import_msg_type`: ``pkg/msg/Type`` → the rclpy message class (no eval: importlib +
  getattr on validated identifiers).
- :func:`to_plain` / :func:`to_yaml`: an rclpy message → nested dicts and lists → YAML laid out
  like ``ros2 topic echo`` (block style, fields in declaration order, arrays as lists).
- :func:`get_field`: ``a.b.c`` → getattr walk, each step checked against the message's fields.
- :func:`to_csv`: a value flattened into one comma-separated line (``ros2 topic echo --csv``).
- QoS helpers: rosbags ``Qos`` (as stored in bags) ↔ rclpy ``QoSProfile``, and the policy that
  keeps a publisher and a subscription from connecting.
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Iterable, Sequence
from typing import Any

from inertia_lab.errors import InertiaLabError

__all__ = ['describe_qos', 'get_field', 'import_msg_type', 'incompatibility', 'qos_from_bag',
           'to_csv', 'to_plain', 'to_yaml']

_IDENT = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')


def import_msg_type(msgtype: str) -> type:
    """``pkg/msg/Type`` → the rclpy message class; InertiaLabError if it cannot be found."""
    parts = msgtype.split('/')
    if len(parts) != 3 or parts[1] != 'msg' or not all(_IDENT.match(p) for p in parts):
        raise InertiaLabError(f'not a message type: {msgtype!r}')
    try:
        cls = getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError):
        raise InertiaLabError(f'message type {msgtype} is not installed '
                              f'(cannot import {parts[0]}.msg.{parts[2]})') from None
    return cls


def _fields(msg: Any) -> list[str] | None:
    getter = getattr(type(msg), 'get_fields_and_field_types', None)
    return list(getter()) if callable(getter) else None


def to_plain(value: Any) -> Any:
    """An rclpy message (or field value) → dicts, lists, str, numbers, bool."""
    fields = _fields(value)
    if fields is not None:
        return {name: to_plain(getattr(value, name)) for name in fields}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value
    if hasattr(value, 'tolist'):                    # numpy arrays and scalars
        return to_plain(value.tolist())
    if isinstance(value, Iterable):                 # list, tuple, array.array
        return [to_plain(v) for v in value]
    return str(value)


def _scalar(value: Any) -> str:
    if value is None:
        return 'null'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        if math.isnan(value):
            return '.nan'
        if math.isinf(value):
            return '.inf' if value > 0 else '-.inf'
        return repr(value)
    if isinstance(value, int):
        return str(value)
    text = str(value)
    if text == '' or not re.fullmatch(r'[A-Za-z_/][A-Za-z0-9_ ./:-]*', text) \
            or text.lower() in ('true', 'false', 'null', 'yes', 'no', 'on', 'off', '~') \
            or text != text.strip():
        return "'" + text.replace("'", "''") + "'"
    return text


def _emit(value: Any, indent: int, out: list[str]) -> None:
    pad = '  ' * indent
    if isinstance(value, dict):
        for key, item in value.items():
            if isinstance(item, dict) and item:
                out.append(f'{pad}{key}:')
                _emit(item, indent + 1, out)
            elif isinstance(item, list) and item:
                out.append(f'{pad}{key}:')
                _emit_list(item, indent, out)
            else:
                out.append(f'{pad}{key}: {_inline(item)}')
    elif isinstance(value, list):
        if value:
            _emit_list(value, indent, out)
        else:
            out.append(f'{pad}[]')
    else:
        out.append(f'{pad}{_scalar(value)}')


def _inline(value: Any) -> str:
    if isinstance(value, dict):
        return '{}'
    if isinstance(value, list):
        return '[]'
    return _scalar(value)


def _emit_list(items: list[Any], indent: int, out: list[str]) -> None:
    pad = '  ' * indent
    for item in items:
        if isinstance(item, dict) and item:
            sub: list[str] = []
            _emit(item, indent + 1, sub)
            first = sub[0].lstrip()
            out.append(f'{pad}- {first}')
            out.extend(sub[1:])
        elif isinstance(item, list) and item:
            out.append(f'{pad}-')
            _emit_list(item, indent + 1, out)
        else:
            out.append(f'{pad}- {_inline(item)}')


def to_yaml(value: Any) -> str:
    """YAML text of ``to_plain(value)`` (no trailing newline), as ``ros2 topic echo``."""
    out: list[str] = []
    _emit(to_plain(value), 0, out)
    return '\n'.join(out)


def get_field(msg: Any, path: str) -> Any:
    """The field ``a.b.c`` of ``msg`` (getattr walk; each name must be a field there)."""
    value = msg
    walked: list[str] = []
    for name in path.split('.'):
        fields = _fields(value)
        if not _IDENT.match(name) or fields is None or name not in fields:
            where = '.'.join(walked) or 'the message'
            known = ', '.join(fields) if fields else 'none'
            raise InertiaLabError(f'--field {path}: {where} has no field {name!r} '
                                  f'(fields: {known})')
        value = getattr(value, name)
        walked.append(name)
    return value


def to_csv(value: Any) -> str:
    """Every leaf of ``value`` in order, comma-separated (``ros2 topic echo --csv``)."""
    leaves: list[str] = []

    def walk(item: Any) -> None:
        if isinstance(item, dict):
            for v in item.values():
                walk(v)
        elif isinstance(item, list):
            for v in item:
                walk(v)
        elif isinstance(item, bool):
            leaves.append('True' if item else 'False')
        else:
            leaves.append(str(item))
    walk(to_plain(value))
    return ','.join(leaves)


# -- QoS ------------------------------------------------------------------------------------
def qos_from_bag(qos: Any, depth: int | None = None) -> Any:
    """A rosbags ``Qos`` record (offered QoS stored in a bag) → an rclpy ``QoSProfile``.

    Reliability and durability are kept (system default / unknown → reliable, volatile);
    history keep-last with ``depth`` if given, else the recorded depth (at least 1).
    """
    # rclpy here, not at the top: the bag tools import ros.introspect without ROS
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    rel = int(getattr(qos.reliability, 'value', qos.reliability))
    dur = int(getattr(qos.durability, 'value', qos.durability))
    reliability = ReliabilityPolicy.BEST_EFFORT if rel == 2 else ReliabilityPolicy.RELIABLE
    durability = DurabilityPolicy.TRANSIENT_LOCAL if dur == 1 else DurabilityPolicy.VOLATILE
    keep = depth if depth is not None else max(1, int(qos.depth or 0))
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=keep, reliability=reliability,
                      durability=durability)


_REL = {0: 'system default', 1: 'reliable', 2: 'best effort', 3: 'unknown',
        4: 'best available'}
_DUR = {0: 'system default', 1: 'transient local', 2: 'volatile', 3: 'unknown',
        4: 'best available'}
_HIST = {0: 'system default', 1: 'keep last', 2: 'keep all', 3: 'unknown'}


def describe_qos(qos: Any) -> str:
    """'reliable, transient local, keep last 1' of an rclpy profile or a rosbags Qos."""
    rel = int(getattr(qos.reliability, 'value', qos.reliability))
    dur = int(getattr(qos.durability, 'value', qos.durability))
    hist = int(getattr(qos.history, 'value', qos.history))
    history = _HIST.get(hist, str(hist))
    if hist == 1:
        history += f' {qos.depth}'
    return f'{_REL.get(rel, str(rel))}, {_DUR.get(dur, str(dur))}, {history}'


def incompatibility(offered: Any, requested: Any) -> list[str]:
    """Why a publisher offering ``offered`` and a subscription requesting ``requested``
    cannot connect (empty if they can): the policies that mismatch."""
    reasons = []
    o_rel = int(getattr(offered.reliability, 'value', offered.reliability))
    r_rel = int(getattr(requested.reliability, 'value', requested.reliability))
    if r_rel == 1 and o_rel == 2:
        reasons.append('reliability: publisher offers best_effort, subscription requests '
                       'reliable')
    o_dur = int(getattr(offered.durability, 'value', offered.durability))
    r_dur = int(getattr(requested.durability, 'value', requested.durability))
    if r_dur == 1 and o_dur == 2:
        reasons.append('durability: publisher offers volatile, subscription requests '
                       'transient_local')
    return reasons


def adapted_subscription_qos(offered: Sequence[Any], depth: int = 10) -> Any:
    """Reliable / transient-local only if every publisher offers it (as ``ros2 topic echo``
    adapts to the publishers): always compatible, and latched samples arrive at once."""
    # rclpy here, not at the top: the bag tools import ros.introspect without ROS
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    reliable = bool(offered) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=(ReliabilityPolicy.RELIABLE if reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))
