"""``inertia-lab analyze BAG``: the lab's estimators run offline over a recorded bag.

The bag is read once (only the topics the analyzers need), in log-time order -- the order in
which the recorder received the messages, i.e. the order a live node got them -- and every
message goes to the analyzer that wants its topic, as fast as it can. The gravitational analyzer
feeds the very :class:`~inertia_lab.estimation.gravitational_session.GravitationalSession` the
live ``gravitational_estimator`` node feeds, so both give the same results.

Extension point: :data:`ANALYZERS` lists analyzer factories ``(params_file) -> Analyzer``; an
analyzer names its ``topics``, takes each :class:`~inertia_lab.bag.reader.BagMessage` in
``feed`` and returns a JSON-able dict from ``finish``; ``format_text(result, truth)`` renders it.
Its result lands in ``analyze_bag(...)[analyzer.name]``.
"""

from __future__ import annotations

import argparse
import json
import struct
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Protocol

from inertia_lab.bag.reader import BagMessage, decode, read_messages
from inertia_lab.errors import ConfigError
from inertia_lab.estimation.gravitational_session import GravitationalSession, drop_config_from
from inertia_lab.params import load_node_parameters, resolve
from inertia_lab.params.gravitational import GRAVITATIONAL_SPECS

__all__ = ['ANALYZERS', 'Analyzer', 'GravitationalAnalyzer', 'add_arguments', 'analyze_bag',
           'decode_joint_state', 'main_analyze', 'truth_from_params']

DEFAULT_PARAMS = Path('config/lab.yaml')


class Analyzer(Protocol):
    """One offline estimator of ``inertia-lab analyze``."""

    name: str
    topics: tuple[str, ...]

    def feed(self, msg: BagMessage) -> None:
        """Consume one message of one of :attr:`topics` (log-time order)."""

    def finish(self) -> dict[str, Any]:
        """End of the bag; return the JSON-able result."""

    def format_text(self, result: Mapping[str, Any],
                    truth: Mapping[str, float] | None = None) -> str:
        """Human-readable tables of ``result`` (with truth and error % if given)."""


# -- fast JointState decoding ----------------------------------------------------------------
_U32 = struct.Struct('<I')
_TIME = struct.Struct('<iI')


def decode_joint_state(raw: bytes | memoryview) -> tuple[int, int, list[str], tuple[float, ...],
                                                         tuple[float, ...]]:
    """``(sec, nanosec, name, position, velocity)`` of a little-endian CDR
    ``sensor_msgs/msg/JointState``, with :mod:`struct` (≈10x faster than a generic decoder;
    the same IEEE doubles). Big-endian or malformed data falls back to
    :func:`inertia_lab.bag.reader.decode` (which raises BagError if it cannot read it)."""
    b = bytes(raw)
    try:
        if b[1] != 1:                         # not CDR_LE
            raise ValueError('not little-endian CDR')
        sec, nanosec = _TIME.unpack_from(b, 4)
        o = 12                                # frame_id: uint32 length (incl. NUL) + bytes
        n = _U32.unpack_from(b, o)[0]
        o += 4 + n
        o += -(o - 4) % 4
        count = _U32.unpack_from(b, o)[0]
        o += 4
        names = []
        for _ in range(count):
            o += -(o - 4) % 4
            n = _U32.unpack_from(b, o)[0]
            names.append(b[o + 4:o + 3 + n].decode())
            o += 4 + n
        arrays = []
        for _ in range(2):
            o += -(o - 4) % 4
            k = _U32.unpack_from(b, o)[0]
            o += 4
            if k:
                o += -(o - 4) % 8
            arrays.append(struct.unpack_from(f'<{k}d', b, o))
            o += 8 * k
        if o > len(b):
            raise ValueError('truncated')
        return sec, nanosec, names, arrays[0], arrays[1]
    except (ValueError, IndexError, struct.error, UnicodeDecodeError):
        msg = decode('sensor_msgs/msg/JointState', raw)
        st = msg.header.stamp
        return (int(st.sec), int(st.nanosec), list(msg.name), tuple(msg.position.tolist()),
                tuple(msg.velocity.tolist()))


# -- parameters ------------------------------------------------------------------------------
def _params_file(path: str | Path | None) -> Path:
    if path is not None:
        return Path(path)
    if DEFAULT_PARAMS.exists():
        return DEFAULT_PARAMS
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('inertia_lab')) / 'config' / 'lab.yaml'


def truth_from_params(params_file: str | Path | None = None) -> dict[str, float]:
    """Gear → true inertia (kg·m²) of the simulated rig, from the ``rs38_encoder`` section."""
    from inertia_lab.params.nodes import RIG_SPECS
    given = load_node_parameters(_params_file(params_file), 'rs38_encoder')
    p = resolve(RIG_SPECS, given, node='rs38_encoder', ignore=('use_sim_time',))
    from inertia_lab.params.spec import GEARS
    return {g: float(p[f'gears.{g}.inertia_kg_m2']) for g in GEARS}


# -- the gravitational analyzer ----------------------------------------------------------------
class GravitationalAnalyzer:
    """Computer-assisted and classical gravitational methods (Eq. 22, Eq. 19) over a bag."""

    name = 'gravitational'
    topics = ('/drive_wheel/joint_states', '/transmission/gear', '/rig/drop_mass')

    def __init__(self, params_file: str | Path | None = None) -> None:
        path = _params_file(params_file)
        given = load_node_parameters(path, 'gravitational_estimator')
        p = resolve(GRAVITATIONAL_SPECS, given, node='gravitational_estimator',
                    ignore=('use_sim_time',))
        self.session = GravitationalSession(drop_config_from(p))
        self.params_file = path
        sample = self.session.on_sample
        self._dispatch: dict[str, Callable[[BagMessage], None]] = {
            '/drive_wheel/joint_states': lambda m: sample(*decode_joint_state(m.data)),
            '/transmission/gear': lambda m: self.session.on_gear(
                decode(m.msgtype, m.data).data),
            '/rig/drop_mass': self._on_mass,
        }

    def _on_mass(self, m: BagMessage) -> None:
        try:
            self.session.on_drop_mass(float(decode(m.msgtype, m.data).data))
        except ConfigError:
            pass                              # the live node ignores it too (logs a warning)

    def feed(self, msg: BagMessage) -> None:
        """One message of :attr:`topics`."""
        self._dispatch[msg.topic](msg)

    def finish(self) -> dict[str, Any]:
        """End of the bag (a drop in progress ends invalid); the session's result dict."""
        self.session.finish()
        return self.session.to_dict()

    def format_text(self, result: Mapping[str, Any],
                    truth: Mapping[str, float] | None = None) -> str:
        """Tables 4, 5 and 3 analogues."""
        from inertia_lab.report.tables import format_gravitational
        return format_gravitational(result, truth)


#: Analyzer factories, in output order (the pendulum analyzer is appended here).
ANALYZERS: list[Callable[[str | Path | None], Analyzer]] = [GravitationalAnalyzer]


def analyze_bag(path: str | Path, params_file: str | Path | None = None,
                analyzers: list[Callable[[str | Path | None], Analyzer]] | None = None
                ) -> dict[str, Any]:
    """Run every analyzer over the bag at ``path``; return ``{'bag': str, 'messages': int,
    <analyzer.name>: <its result>...}``.

    Raises:
        BagError: the bag cannot be read (or holds fewer messages than its metadata says).
        ConfigError: the parameter file is invalid.
    """
    return _run(path, params_file, analyzers)[0]


def _run(path: str | Path, params_file: str | Path | None,
         analyzers: list[Callable[[str | Path | None], Analyzer]] | None
         ) -> tuple[dict[str, Any], list[Analyzer]]:
    active = [make(params_file) for make in (analyzers if analyzers is not None else ANALYZERS)]
    route: dict[str, list[Analyzer]] = {}
    for a in active:
        for t in a.topics:
            route.setdefault(t, []).append(a)
    count = 0
    for msg in read_messages(path, topics=list(route)):
        count += 1
        for a in route[msg.topic]:
            a.feed(msg)
    out: dict[str, Any] = {'bag': str(path), 'messages': count}
    for a in active:
        out[a.name] = a.finish()
    return out, active


# -- CLI -------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``inertia-lab analyze``."""
    parser.add_argument('bag', type=Path, help='bag directory (or one .mcap file)')
    parser.add_argument('--params-file', type=Path, default=None,
                        help='parameter file (default: config/lab.yaml); the estimators read '
                             'their own sections')
    parser.add_argument('--json', action='store_true', help='print the result as JSON')
    parser.add_argument('--truth', action='store_true',
                        help="compare with the simulated rig's true inertias (rs38_encoder "
                             'section of the parameter file): truth and error %%')


def main_analyze(args: argparse.Namespace) -> int:
    """``inertia-lab analyze``: print the tables (or JSON); 0 on success."""
    result, active = _run(args.bag, args.params_file, None)
    if args.json:
        json.dump(result, sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write('\n')
        return 0
    truth = truth_from_params(args.params_file) if args.truth else None
    print(f'bag {result["bag"]}: {result["messages"]} messages analysed')
    for a in active:
        print()
        print(a.format_text(result[a.name], truth))
    return 0
