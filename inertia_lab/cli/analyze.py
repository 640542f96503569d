"""``inertia-lab analyze BAG``: the lab's estimators run offline over a recorded bag.

The bag is read once (only the topics the analyzers need), in log-time order -- the order in
which the recorder received the messages, i.e. the order a live node got them -- and every
message goes to the analyzer that wants its topic, as fast as it can. The gravitational analyzer
feeds the very :class:`~inertia_lab.estimation.gravitational_session.GravitationalSession` the
live ``gravitational_estimator`` node feeds, so both give the same results.

Extension point: :data:`ANALYZERS` lists analyzer factories ``(params_file) -> Analyzer``; an
analyzer names its ``topics``, takes each :class:`~inertia_lab.bag.reader.BagMessage` in
``feed`` and returns a JSON-able dict from ``finish``; ``format_text(result, truth)`` renders it.
Its result lands in ``analyze_bag(...)[analyzer.name]``. An analyzer may also have
``handlers``, a mapping topic → callable(message): those are called instead of ``feed``
(a shortcut for the hot topics; ``feed`` must still accept every topic).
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
from inertia_lab.errors import BagError, ConfigError
from inertia_lab.estimation.gravitational_session import (
    GravitationalSession,
    drop_config_from,
    joint_fit_config_from,
)
from inertia_lab.params import load_node_parameters, resolve
from inertia_lab.params.gravitational import GRAVITATIONAL_SPECS
from inertia_lab.ros import cdr

__all__ = ['ANALYZERS', 'Analyzer', 'GravitationalAnalyzer', 'add_arguments', 'analyze_bag',
           'decode_imu_rate', 'decode_joint_state', 'main_analyze', 'truth_from_bag']

DEFAULT_PARAMS = Path('config/lab.yaml')
#: Name of the effective parameter file a campaign stores in its bag directory.
BAG_PARAMS_NAME = 'lab_params.yaml'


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
    :func:`inertia_lab.bag.reader.decode` (which raises BagError if it cannot read it).

    The messages of one topic share a layout (frame_id, names, array lengths): the last one
    decoded is kept as ``(bytes[12:end], Struct, ...)``; a message whose bytes 12..end are
    the same has the same offsets, so one precompiled unpack reads it (several times
    faster than parsing the layout again, with the same values)."""
    b = raw if type(raw) is bytes else bytes(raw)
    layout = _JS_LAYOUT
    if layout is not None:
        prefix, st, k, names, k_vel = layout
        try:
            if b[1] == 1 and b.startswith(prefix, 12):
                v = st.unpack_from(b, 4)
                if v[k + 2] == k_vel:
                    return v[0], v[1], list(names), v[2:k + 2], v[k + 3:]
        except (IndexError, struct.error):
            pass
    return _decode_joint_state_parse(b, raw)


_JS_LAYOUT: tuple[bytes, struct.Struct, int, tuple[str, ...], int] | None = None


def _decode_joint_state_parse(b: bytes, raw: bytes | memoryview
                              ) -> tuple[int, int, list[str], tuple[float, ...],
                                         tuple[float, ...]]:
    global _JS_LAYOUT  # noqa: PLW0603 - a one-entry cache of the last layout seen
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
        marks = []                            # (offset of the count, offset of the data)
        for _ in range(2):
            o += -(o - 4) % 4
            k = _U32.unpack_from(b, o)[0]
            c = o
            o += 4
            if k:
                o += -(o - 4) % 8
            marks.append((c, o, k))
            arrays.append(struct.unpack_from(f'<{k}d', b, o))
            o += 8 * k
        if o > len(b):
            raise ValueError('truncated')
        (c0, d0, k0), (c1, d1, k1) = marks
        end = c0 + 4                          # bytes 12..end fix every offset up to the data
        fmt = (f'<iI{c0 + 4 - 12}x' + f'{d0 - c0 - 4}x{k0}d' + f'{c1 - d0 - 8 * k0}x'
               + f'I{d1 - c1 - 4}x{k1}d')
        _JS_LAYOUT = (b[12:end], struct.Struct(fmt), k0, tuple(names), k1)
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
        # the bag is read to its end: each gear's joint fit once, at the end (the same numbers)
        self.session = GravitationalSession(drop_config_from(p),
                                            joint_fit=joint_fit_config_from(p),
                                            eager_gear_fits=False)
        self.params_file = path
        sample = self.session.on_sample
        self._dispatch: dict[str, Callable[[BagMessage], None]] = {
            '/drive_wheel/joint_states': lambda m: sample(*decode_joint_state(m.data)),
            '/transmission/gear': lambda m: self.session.on_gear(
                decode(m.msgtype, m.data).data),
            '/rig/drop_mass': self._on_mass,
        }
        #: Per-topic handlers, called by analyze instead of :meth:`feed` (one call less).
        self.handlers = self._dispatch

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


# -- the pendulum analyzer --------------------------------------------------------------------
def decode_imu_rate(raw: bytes | memoryview) -> tuple[int, float]:
    """(stamp ns, angular_velocity.z rad/s) of a little-endian CDR sensor_msgs/Imu
    (:func:`inertia_lab.ros.cdr.decode_imu_rate`).

    Raises:
        BagError: not a little-endian CDR Imu of plausible size.
    """
    try:
        return cdr.decode_imu_rate(raw)
    except cdr.ImuCdrError as err:
        raise BagError(str(err)) from err


class PendulumAnalyzer:
    """Three-wire pendulum (Eq. 33-36, amplitude-corrected, Eq. 26/27) over a bag: the same
    :class:`~inertia_lab.estimation.pendulum_session.PendulumSession` the live
    ``pendulum_estimator`` node feeds."""

    name = 'pendulum'
    topics = ('/pendulum/imu/data', '/pendulum/item')

    def __init__(self, params_file: str | Path | None = None) -> None:
        from inertia_lab.estimation.pendulum_session import PendulumSession, SessionConfig
        from inertia_lab.params.pendulum import PENDULUM_ESTIMATOR_SPECS
        path = _params_file(params_file)
        given = load_node_parameters(path, 'pendulum_estimator')
        p = resolve(PENDULUM_ESTIMATOR_SPECS, given, node='pendulum_estimator',
                    ignore=('use_sim_time',))
        self.session = PendulumSession(SessionConfig.from_params(p))
        self.events: list[Any] = []

    def feed(self, msg: BagMessage) -> None:
        """One message of :attr:`topics`."""
        if msg.topic == '/pendulum/imu/data':
            events = self.session.feed_rate(*decode_imu_rate(msg.data))
        else:
            events = self.session.feed_item(decode(msg.msgtype, msg.data))
        if events:
            self.events += events

    def finish(self) -> dict[str, Any]:
        """End of the bag; samples, series, the Table 6 analogue, reduction and counters."""
        self.events += self.session.finish()
        return {
            'samples': [e.values for e in self.events if e.kind == 'sample'],
            'series': [e.values for e in self.events if e.kind == 'series'],
            'table': list(self.session.table_rows()),
            'reduced': self.session.reduced_values(),
            'counts': self.session.counts.as_dict(),
        }

    def format_text(self, result: Mapping[str, Any],
                    truth: Mapping[str, float] | None = None) -> str:
        """Table 6 analogue."""
        from inertia_lab.report.tables import format_table6
        return format_table6(result, truth)


#: Analyzer factories, in output order.
ANALYZERS: list[Callable[[str | Path | None], Analyzer]] = [
    GravitationalAnalyzer, PendulumAnalyzer]


def analyze_bag(path: str | Path, params_file: str | Path | None = None,
                analyzers: list[Callable[[str | Path | None], Analyzer]] | None = None
                ) -> dict[str, Any]:
    """Run every analyzer over the bag at ``path``; return ``{'bag': str, 'messages': int,
    <analyzer.name>: <its result>...}``.

    Raises:
        BagError: the bag cannot be read (or holds fewer messages than its metadata says).
        ConfigError: the parameter file is invalid.
    """
    return run_analyzers(path, params_file, analyzers)[0]


def bag_params_file(bag: str | Path) -> Path | None:
    """The parameter file the lab ran with, stored in the bag directory by the campaign
    (:data:`BAG_PARAMS_NAME`), if there is one."""
    candidate = Path(bag) / BAG_PARAMS_NAME
    return candidate if candidate.is_file() else None


def run_analyzers(path: str | Path, params_file: str | Path | None,
                  analyzers: list[Callable[[str | Path | None], Analyzer]] | None
                  ) -> tuple[dict[str, Any], list[Analyzer]]:
    """Run the analyzers over the bag; without ``params_file``, the one stored in the bag
    (if any) or the default config."""
    if params_file is None:
        params_file = bag_params_file(path)
    active = [make(params_file) for make in (analyzers if analyzers is not None else ANALYZERS)]
    route: dict[str, list[Callable[[BagMessage], None]]] = {}
    for a in active:
        handlers: Mapping[str, Callable[[BagMessage], None]] = getattr(a, 'handlers', None) or {}
        for t in a.topics:
            route.setdefault(t, []).append(handlers.get(t, a.feed))
    count = 0
    for msg in read_messages(path, topics=list(route)):
        count += 1
        for feed in route[msg.topic]:
            feed(msg)
    out: dict[str, Any] = {'bag': str(path), 'messages': count}
    for a in active:
        out[a.name] = a.finish()
    if 'gravitational' in out and 'pendulum' in out:
        delta = DeltaStage(params_file)
        out[delta.name] = delta.compute(out['gravitational'], out['pendulum'])
        active.append(delta)  # type: ignore[arg-type]
    if 'gravitational' in out or 'pendulum' in out:
        unc = UncertaintyStage(params_file)
        out[unc.name] = unc.compute(out.get('gravitational'), out.get('pendulum'))
        active.append(unc)  # type: ignore[arg-type]
    return out, active


class UncertaintyStage:
    """GUM budgets with a seeded Monte Carlo check (:mod:`inertia_lab.estimation.uncertainty`)
    of I_echiv, the joint-fit I, every part's I, I_pr, I_EP and δ, from the other results;
    the input uncertainties are the ``u_*`` parameters of the estimators' sections."""

    name = 'uncertainty'
    topics: tuple[str, ...] = ()
    seed = 20200101

    def __init__(self, params_file: str | Path | None) -> None:
        from inertia_lab.estimation.uncertainty import UncertaintySettings
        from inertia_lab.params.pendulum import (PENDULUM_ESTIMATOR_SPECS, catalog_from,
                                                 geometry_from)
        path = _params_file(params_file)
        g = resolve(GRAVITATIONAL_SPECS, load_node_parameters(path, 'gravitational_estimator'),
                    node='gravitational_estimator', ignore=('use_sim_time',))
        p = resolve(PENDULUM_ESTIMATOR_SPECS, load_node_parameters(path, 'pendulum_estimator'),
                    node='pendulum_estimator', ignore=('use_sim_time',))
        self.drum_radius_m = float(g['drum_radius_m'])
        self.gravity_m_s2 = float(g['gravity_m_s2'])
        self.geometry = geometry_from(p)
        self.catalog = catalog_from(p)
        delta = DeltaStage(params_file)
        self.delta_config = delta.config
        d: dict[str, float] = {}
        if delta.config is not None:
            from inertia_lab.params.delta import DELTA_SPECS
            dp = resolve(DELTA_SPECS, load_node_parameters(path, 'delta_estimator'),
                         node='delta_estimator', ignore=('use_sim_time',))
            d = {k: float(dp[k])
                 for k in ('u_vehicle_mass_rel', 'u_track_mass_rel', 'u_sprocket_radius_m')}
        self.settings = UncertaintySettings(
            u_drop_mass_kg=float(g['u_drop_mass_kg']), u_drum_radius_m=float(g['u_drum_radius_m']),
            u_gravity_m_s2=float(g['u_gravity_m_s2']),
            u_platform_radius_m=float(p['u_platform_radius_m']),
            u_disk_radius_m=float(p['u_disk_radius_m']),
            u_wire_length_m=float(p['u_wire_length_m']),
            u_platform_mass_kg=float(p['u_platform_mass_kg']),
            u_part_mass_rel=float(p['u_part_mass_rel']),
            u_part_radius_m=float(p['u_part_radius_m']), u_rate_scale=float(p['u_rate_scale']),
            **d)

    def compute(self, grav: Mapping[str, Any] | None,
                pendulum: Mapping[str, Any] | None) -> dict[str, Any]:
        """The budgets (see :func:`~inertia_lab.estimation.uncertainty.lab_uncertainty`)."""
        import numpy as np

        from inertia_lab.estimation.uncertainty import lab_uncertainty
        return lab_uncertainty(grav, pendulum, self.settings, drum_radius_m=self.drum_radius_m,
                               gravity_m_s2=self.gravity_m_s2, geometry=self.geometry,
                               catalog=self.catalog, delta_config=self.delta_config,
                               rng=np.random.default_rng(self.seed))

    def feed(self, msg: BagMessage) -> None:  # pragma: no cover - reads no topic
        """Nothing: computed from the other results."""

    def finish(self) -> dict[str, Any]:  # pragma: no cover - see compute
        """Nothing to finish."""
        return {}

    def format_text(self, result: Mapping[str, Any],
                    truth: Mapping[str, float] | None = None) -> str:
        """One line per quantity: value ± u, the 95 % interval, MC u, largest terms."""
        lines = ['Uncertainty (GUM, k = 2; Monte Carlo check)',
                 f'{"quantity":34s} {"value":>12s} {"u":>10s} {"95 % interval":>27s} '
                 f'{"u MC":>10s}  largest terms']
        for group in ('I_echiv', 'joint_fit', 'parts', 'reduced', 'delta'):
            for key, b in (result.get(group) or {}).items():
                mc = b.get('mc_u')
                lines.append(f'{group + " " + key:34s} {b["value"]:12.6g} {b["u"]:10.3g} '
                             f'[{b["ci95_low"]:12.6g}, {b["ci95_high"]:12.6g}] '
                             f'{mc if mc is not None else float("nan"):10.3g}  '
                             + ', '.join(b.get('largest_terms', [])))
        for e in result.get('errors', []):
            lines.append(f'not computed: {e}')
        return '\n'.join(lines)


class DeltaStage:
    """δ per gear, δ_IVm and the δ(n_t), δ(v) curves (Eq. 9-14, 37) from the offline
    gravitational and pendulum results, through the same function the live
    ``delta_estimator`` applies to the live ones (``delta_from_results``)."""

    name = 'delta'
    topics: tuple[str, ...] = ()

    def __init__(self, params_file: str | Path | None) -> None:
        from inertia_lab.params.delta import DELTA_SPECS, delta_config_from
        given = load_node_parameters(_params_file(params_file), 'delta_estimator')
        self.config = None
        self.error = ''
        try:
            p = resolve(DELTA_SPECS, given, node='delta_estimator', ignore=('use_sim_time',))
            self.config = delta_config_from(p)
        except ConfigError as err:
            # No (valid) vehicle description: the inertias stand, δ is reported as not computed.
            self.error = f'no δ: the vehicle configuration is invalid or missing ({err})'

    def compute(self, grav: Mapping[str, Any], pendulum: Mapping[str, Any]) -> dict[str, Any]:
        """The δ result dict (see ``DeltaResults.to_dict``) plus the inputs used."""
        from inertia_lab.estimation.delta_session import delta_from_results
        if self.config is None:
            return {'error': self.error, 'gears': {}, 'locked': {}, 'curves': {}}
        means = {g: v['mean_kg_m2'] for g, v in grav.get('gears', {}).items()
                 if v.get('mean_kg_m2')}
        reduced = pendulum.get('reduced') or {}

        def number(key: str) -> float | None:
            value = reduced.get(key)
            return float(value) if value not in (None, '') else None

        results = delta_from_results(means, number('I_pr_kg_m2'), number('I_EP_kg_m2'),
                                     self.config)
        return {'inputs': {'I_TR_kg_m2': means, 'I_pr_kg_m2': number('I_pr_kg_m2'),
                           'I_EP_kg_m2': number('I_EP_kg_m2')}, **results.to_dict()}

    def feed(self, msg: BagMessage) -> None:  # pragma: no cover - reads no topic
        """Nothing: δ is computed from the other results."""

    def finish(self) -> dict[str, Any]:  # pragma: no cover - see compute
        """Nothing to finish."""
        return {}

    def format_text(self, result: Mapping[str, Any],
                    truth: Mapping[str, float] | None = None) -> str:
        """δ per gear and locked."""
        from inertia_lab.report.tables import format_delta
        return format_delta(result, truth)


# -- CLI -------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``inertia-lab analyze``."""
    parser.add_argument('bag', type=Path, help='bag directory (or one .mcap file)')
    parser.add_argument('--params-file', type=Path, default=None,
                        help='parameter file (default: config/lab.yaml); the estimators read '
                             'their own sections')
    parser.add_argument('--json', action='store_true', help='print the result as JSON')
    parser.add_argument('--truth', action='store_true',
                        help='add truth and error %% columns from the simulated truth recorded '
                             'in the bag (/sim/rig/run, /sim/pendulum/run)')


def main_analyze(args: argparse.Namespace) -> int:
    """``inertia-lab analyze``: print the tables (or JSON); 0 on success."""
    result, active = run_analyzers(args.bag, args.params_file, None)
    if args.json:
        json.dump(result, sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write('\n')
        return 0
    truth = truth_from_bag(args.bag) if args.truth else {}
    print(f'bag {result["bag"]}: {result["messages"]} messages analysed')
    for a in active:
        print()
        print(a.format_text(result[a.name], truth.get(a.name)))
    return 0


def truth_from_bag(path: str | Path) -> dict[str, dict[str, float]]:
    """The simulated truth recorded in the bag's ``/sim/…`` topics, for comparison columns
    only (no estimate reads it): gear → inertia at the sprocket (``/sim/rig/run``) and item →
    inertia of the part, or of the platform (``/sim/pendulum/run``)."""
    from inertia_lab.report.tables import truth_from_rig_runs
    rig: list[dict[str, str]] = []
    items: dict[str, float] = {}
    for m in read_messages(path, topics=['/sim/rig/run', '/sim/pendulum/run']):
        values = {kv.key: kv.value for kv in decode(m.msgtype, m.data).values}
        if m.topic == '/sim/rig/run':
            rig.append(values)
        elif values.get('item'):
            items['platform'] = float(values['platform_inertia_kg_m2'])
            if values['item'] != 'platform':
                items[values['item']] = float(values['part_inertia_kg_m2'])
    return {'gravitational': truth_from_rig_runs(rig), 'pendulum': items}
