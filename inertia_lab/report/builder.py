"""``inertia-lab report``: a human-readable report of one recorded bag (markdown + PNG figures).

Estimates come only from what the instruments published: the offline analyzers of
:func:`~inertia_lab.offline.run.analyze_bag` (encoder, gear and drop-mass topics for the
gravitational method; the 3DM-GX1 and the item topic for the pendulum), the encoder stream for
the ω(t) figures, the ``/estimates/delta/...`` topics for δ and the ``/vehicle/...`` signals of a
starting run for δ(t) by Eq. 15 (:mod:`inertia_lab.report.starting`). The ``/sim/...`` topics are
read for the truth columns only. Layout of the output directory::

    report.md               header, Tables 3-6 analogues, δ, links to the figures
    omega_<gear>.png        Figures 20/21: ω(t) of every run, the ε1/ε2 lines, the tail
    i_echiv.png             I_echiv per gear: Eq. 22 mean ± std, Eq. 19, truth
    pendulum_periods.png    Figure 26: the sample periods of every item and their mean
    delta_turbine_speed.png, delta_vehicle_speed.png, delta_gears.png   Figures 8, 9, 27
    indirect_delta_t.png    Figure 12: δ(t) by Eq. 15 during the starting run, beside δ from
                            the measured inertias (δ(v), δ per gear as Figure 27, δ_IVm)
    indirect_delta_v.png    the same δ(t) samples against v over the δ(v) curves

Figures whose data are not in the bag are not drawn; the report says so.
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from inertia_lab.bag.reader import BagInfo, decode, log_time_span, read_info, read_messages
from inertia_lab.errors import BagError, ConfigError
from inertia_lab.report.figures import pyplot, save
from inertia_lab.report.markdown import (delta_gears_md, md_table, methods_md, num,
                                         pendulum_periods_md,
                                         table3_md, table4_md, table5_md, table6_md, to_float)
from inertia_lab.report.starting import (FIGURE_T, FIGURE_V, figure_indirect_delta_t,
                                         figure_indirect_delta_v, starting_run_md)
from inertia_lab.estimation.gravitational_session import JOINT
from inertia_lab.estimation.pendulum_session import analyze_pendulum
from inertia_lab.estimation.starting_run import StartingRunResult
from inertia_lab.offline.analyzers import decode_joint_state
from inertia_lab.offline.params import params_file as resolve_params_file
from inertia_lab.offline.starting import read_starting_run, rotating_masses
from inertia_lab.offline.tables import error_pct, truth_from_rig_runs
from inertia_lab.params import node_parameters
from inertia_lab.params.pendulum import PENDULUM_ESTIMATOR_SPECS, session_config_from

__all__ = ['DELTA_CURVE_N_T', 'DELTA_CURVE_V', 'DELTA_GEARS', 'ENCODER_TOPIC', 'ReportData',
           'ReportInputs', 'default_out_dir', 'figure_jobs', 'read_report_inputs', 'report_dir',
           'scan_bag', 'write_report']

ENCODER_TOPIC = '/drive_wheel/joint_states'
RIG_TRUTH_TOPIC = '/sim/rig/run'
PENDULUM_TRUTH_TOPIC = '/sim/pendulum/run'
IMU_TOPIC = '/pendulum/imu/data'
ITEM_TOPIC = '/pendulum/item'
#: δ per gear (DiagnosticArray, one status per gear).
DELTA_GEARS = '/estimates/delta/gears'
#: Prefixes of the δ curves: ``<prefix><gear>``, std_msgs/Float64MultiArray 2×N (x row, δ row).
DELTA_CURVE_N_T = '/estimates/delta/curve/n_t/'
DELTA_CURVE_V = '/estimates/delta/curve/v/'
_NS = 1_000_000_000
_GEAR_ORDER = ('I', 'II', 'III', 'IV', 'N')


def default_out_dir(bag: str | Path) -> Path:
    """``<bag>_report`` beside the bag directory (or beside the ``.mcap`` file, by its stem)."""
    p = Path(bag)
    name = p.stem if p.is_file() else p.name
    return p.parent / f'{name}_report'


@dataclass
class ReportData:
    """What one pass over the bag collected for the report (besides the analyzers)."""

    encoder_t_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    encoder_omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rig_runs: list[dict[str, str]] = field(default_factory=list)
    pendulum_runs: list[dict[str, str]] = field(default_factory=list)
    pendulum_messages: list[tuple[str, Any]] = field(default_factory=list)
    delta_gears: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    delta_n_t: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    delta_v: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    first_ns: int | None = None          # first log time after lab time began (> 0)
    last_ns: int | None = None
    unstamped: int = 0                   # messages logged at time 0 (before /clock started)

    def rig_truth(self) -> dict[str, float]:
        """Gear → true inertia at the sprocket (kg·m²), from ``/sim/rig/run``."""
        return truth_from_rig_runs(self.rig_runs)

    def pendulum_truth(self) -> tuple[dict[str, float], dict[str, float]]:
        """(item → its own true inertia, item → true inertia of what swings with it), kg·m²,
        from ``/sim/pendulum/run``."""
        own: dict[str, float] = {}
        total: dict[str, float] = {}
        for v in self.pendulum_runs:
            item = v.get('item')
            if not item:
                continue
            plat = to_float(v.get('platform_inertia_kg_m2'))
            if plat is not None:
                own['platform'] = plat
            key = 'platform_inertia_kg_m2' if item == 'platform' else 'part_inertia_kg_m2'
            x, t = to_float(v.get(key)), to_float(v.get('total_inertia_kg_m2'))
            if x is not None:
                own[item] = x
            if t is not None:
                total[item] = t
        return own, total


def _curve(msg: Any, topic: str) -> tuple[np.ndarray, np.ndarray]:
    data = np.asarray(msg.data, dtype=float)
    dims = list(msg.layout.dim)
    n = int(dims[1].size) if len(dims) >= 2 else data.size // 2
    if data.size < 2 * n or n == 0:
        raise BagError(f'{topic}: expected a 2×N Float64MultiArray, got {data.size} values')
    off = int(msg.layout.data_offset)
    return data[off:off + n], data[off + n:off + 2 * n]


def scan_bag(path: str | Path, info: BagInfo, *, pendulum_messages: bool = False) -> ReportData:
    """One pass over the bag: encoder velocity, truth runs, δ topics, log-time span; with
    ``pendulum_messages`` also the decoded pendulum inputs (for :func:`analyze_pendulum`)."""
    out = ReportData()
    ts: list[int] = []
    ws: list[float] = []
    wanted = {ENCODER_TOPIC, RIG_TRUTH_TOPIC, PENDULUM_TRUTH_TOPIC, DELTA_GEARS}
    if pendulum_messages:
        wanted |= {IMU_TOPIC, ITEM_TOPIC}
    wanted |= {t for t in info.topics if t.startswith((DELTA_CURVE_N_T, DELTA_CURVE_V))}
    for m in read_messages(path, topics=wanted & set(info.topics)):
        if m.topic == ENCODER_TOPIC:
            sec, nsec, names, _pos, vel = decode_joint_state(m.data)
            if JOINT in names:
                i = names.index(JOINT)
                if i < len(vel):
                    ts.append(sec * _NS + nsec)
                    ws.append(float(vel[i]))
            continue
        msg = decode(m.msgtype, m.data)
        if m.topic in (IMU_TOPIC, ITEM_TOPIC):
            out.pendulum_messages.append((m.topic, msg))
        elif m.topic == RIG_TRUTH_TOPIC:
            out.rig_runs.append({kv.key: kv.value for kv in msg.values})
        elif m.topic == PENDULUM_TRUTH_TOPIC:
            out.pendulum_runs.append({kv.key: kv.value for kv in msg.values})
        elif m.topic == DELTA_GEARS:          # latched: the last array is the complete one
            out.delta_gears = [(s.name, {kv.key: kv.value for kv in s.values})
                               for s in msg.status]
        elif m.topic.startswith(DELTA_CURVE_N_T):
            out.delta_n_t[m.topic[len(DELTA_CURVE_N_T):]] = _curve(msg, m.topic)
        else:
            out.delta_v[m.topic[len(DELTA_CURVE_V):]] = _curve(msg, m.topic)
    out.encoder_t_ns = np.asarray(ts, dtype=np.int64)
    out.encoder_omega = np.asarray(ws, dtype=float)
    span = log_time_span(path)
    out.first_ns, out.last_ns, out.unstamped = span.first_ns, span.last_ns, span.unstamped
    return out


# -- pendulum result ---------------------------------------------------------------------------
def _pendulum_params(params_file: str | Path | None) -> dict[str, Any]:
    return node_parameters(PENDULUM_ESTIMATOR_SPECS, params_file, 'pendulum_estimator')


def _pendulum_result(analysis: Mapping[str, Any], data: ReportData,
                     params: Mapping[str, Any]) -> dict[str, Any]:
    """The analyzer's pendulum result, or (no pendulum analyzer registered) the same layout
    from :func:`analyze_pendulum` over the scanned messages."""
    if 'pendulum' in analysis:
        return dict(analysis['pendulum'])
    a = analyze_pendulum(data.pendulum_messages, session_config_from(params))
    return {'samples': a.samples, 'series': a.series, 'table': list(a.table),
            'reduced': a.reduced, 'counts': a.counts.as_dict()}


# -- figures -----------------------------------------------------------------------------------

def _gear_key(g: str) -> tuple[int, str]:
    return (_GEAR_ORDER.index(g) if g in _GEAR_ORDER else len(_GEAR_ORDER), g)


def _fit_line(t_ns: np.ndarray, w: np.ndarray, fit: Mapping[str, Any] | None,
              t0_ns: int) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The phase's velocity line fit ω = ε t + b over [start_ns, end_ns]: the slope is the
    run's ``eps_velocity``; the least-squares line passes through the centroid of the fitted
    samples, which gives b."""
    if not fit or fit.get('eps_velocity') is None:
        return None
    lo, hi = int(fit['start_ns']), int(fit['end_ns'])
    sel = (t_ns >= lo) & (t_ns <= hi)
    if sel.sum() < 2:
        return None
    eps = float(fit['eps_velocity'])
    t = (t_ns[sel] - t0_ns) * 1e-9
    b = float(np.mean(w[sel]) - eps * np.mean(t))
    tt = np.array([t[0], t[-1]])
    return tt, eps * tt + b, eps


#: Most encoder samples drawn in one panel of :func:`figure_omega` (about its width in pixels;
#: the fits are drawn from every sample).
MAX_PANEL_POINTS = 1500


def figure_omega(gear: str, runs: Sequence[Mapping[str, Any]], data: ReportData,
                 path: Path) -> bool:
    """Figures 20/21 analogue: one subplot per run of ``gear``. False if no encoder data."""
    t_ns, w = data.encoder_t_ns, data.encoder_omega
    panels = []
    for r in runs:
        start = r.get('release_ns') or (r.get('fall') or {}).get('start_ns')
        stop = r.get('stop_ns') or (r.get('rundown') or {}).get('end_ns') or r.get('stamp_ns')
        if start is None or stop is None:
            continue
        sel = (t_ns >= int(start) - _NS) & (t_ns <= int(stop) + _NS)
        if sel.sum() >= 2:
            panels.append((r, int(start), sel))
    if not panels:
        return False
    plt = pyplot()
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 3.2 * len(panels)), squeeze=False,
                             sharex=False)
    for ax, (r, t0, sel) in zip(axes[:, 0], panels):
        t = (t_ns[sel] - t0) * 1e-9
        step = max(1, -(-len(t) // MAX_PANEL_POINTS))     # no more points than pixels
        ax.plot(t[::step], w[sel][::step], '.', ms=1.5, color='0.45',
                label='ω, RS-38 encoder' + (f' (every {step}th sample)' if step > 1 else ''))
        for key, colour, name in (('fall', 'tab:blue', 'ε1'), ('rundown', 'tab:red', 'ε2')):
            line = _fit_line(t_ns, w, r.get(key), t0)
            if line is not None:
                ax.plot(line[0], line[1], '-', color=colour, lw=2,
                        label=f'{name} = {line[2]:+.4f} rad/s² (line fit)')
        tail, stop = r.get('tail_start_ns'), r.get('stop_ns')
        if tail is not None and stop is not None and int(stop) > int(tail):
            ax.axvspan((int(tail) - t0) * 1e-9, (int(stop) - t0) * 1e-9, color='orange',
                       alpha=0.25, label='excluded tail')
        if r.get('landing_ns') is not None:
            ax.axvline((int(r['landing_ns']) - t0) * 1e-9, color='k', ls=':', lw=1,
                       label='landing')
        title = (f'gear {gear}, run {r.get("run_index")}, m = {num(r.get("mass_kg"), ".0f")} '
                 f'kg, I_echiv = {num(r.get("i_echiv_kg_m2"), ".1f")} kg·m²')
        if not r.get('valid'):
            title += f' (invalid: {r.get("reason", "")})'
        ax.set_title(title, fontsize=10)
        ax.set_xlabel('t − release (s)')
        ax.set_ylabel('ω (rad/s)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc='upper right')
    fig.tight_layout()
    save(fig, path)
    return True


def figure_i_echiv(grav: Mapping[str, Any], truth: Mapping[str, float], path: Path) -> bool:
    """I_echiv per gear: Eq. 22 mean ± std, Eq. 19 (classical), truth. False if no gear."""
    gears = sorted(set(grav.get('gears', {})) | set(grav.get('classical', {})), key=_gear_key)
    gears = [g for g in gears if to_float(grav.get('gears', {}).get(g, {}).get('mean_kg_m2'))
             is not None or g in grav.get('classical', {})]
    if not gears:
        return False
    plt = pyplot()
    x = np.arange(len(gears))
    nan = float('nan')
    mean = [to_float(grav['gears'].get(g, {}).get('mean_kg_m2')) or nan for g in gears]
    std = [to_float(grav['gears'].get(g, {}).get('std_kg_m2')) or 0.0 for g in gears]
    cls = [to_float(grav.get('classical', {}).get(g, {}).get('i_echiv_kg_m2')) or nan
           for g in gears]
    tru = [truth.get(g, nan) for g in gears]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    wdt = 0.27
    ax.bar(x - wdt, mean, wdt, yerr=std, capsize=3, label='Eq. 22 (computer-assisted), mean')
    ax.bar(x, cls, wdt, label='Eq. 19 (classical)')
    ax.bar(x + wdt, tru, wdt, color='0.6', label='truth (simulated rig)')
    for k in range(len(gears)):                 # value and error % above each bar
        for dx, v in ((-wdt, mean[k]), (0.0, cls[k]), (wdt, tru[k])):
            if v == v:
                e = error_pct(v, tru[k] if tru[k] == tru[k] else None) if dx != wdt else None
                text = f'{v:.1f}' + (f'\n{e:+.2f} %' if e is not None else '')
                ax.annotate(text, (k + dx, v), ha='center', va='bottom', fontsize=7)
    ax.margins(y=0.15)
    ax.set_xticks(x, [f'gear {g}' for g in gears])
    ax.set_ylabel('I_echiv at the drive sprocket (kg·m²)')
    ax.set_title('Equivalent inertia per gear: estimates vs truth')
    ax.grid(True, axis='y', alpha=0.3)
    ax.legend(fontsize=9)
    fig.tight_layout()
    save(fig, path)
    return True


def figure_periods(pend: Mapping[str, Any], path: Path) -> bool:
    """Figure 26 analogue: per item, each valid sample's period (points) and the mean of its
    latest series (line). False if no valid sample."""
    by_item: dict[str, list[float]] = defaultdict(list)
    for s in pend.get('samples', []):
        p = to_float(s.get('period_s'))
        if s.get('valid') == 'True' and p is not None:
            by_item[str(s.get('item'))].append(p)
    if not by_item:
        return False
    means = {str(r.get('item')): to_float(r.get('mean_period_s'))
             for r in pend.get('table') or []}
    plt = pyplot()
    items = list(by_item)
    fig, axes = plt.subplots(len(items), 1, figsize=(8, 2.8 * len(items)), squeeze=False)
    for ax, item in zip(axes[:, 0], items):
        ps = by_item[item]
        k = np.arange(1, len(ps) + 1)
        ax.plot(k, ps, 'o', color='tab:blue', label='sample period T = t_n / n (Eq. 33)')
        m = means.get(item)
        if m is not None:
            ax.axhline(m, color='tab:red', lw=1.5, label=f'mean (Eq. 34) = {m:.6f} s')
        ax.set_title(f'{item}', fontsize=10)
        ax.set_xlabel('sample')
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.set_ylabel('T (s)')
        ax.ticklabel_format(axis='y', useOffset=False)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path)
    return True


def figure_delta_curves(curves: Mapping[str, tuple[np.ndarray, np.ndarray]], xlabel: str,
                        title: str, path: Path) -> bool:
    """Figures 8/9 analogue: δ against the turbine speed or the vehicle speed, per gear."""
    if not curves:
        return False
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for gear in sorted(curves, key=_gear_key):
        x, d = curves[gear]
        ax.plot(x, d, '-', lw=1.5, label=f'gear {gear}')
    ax.set_xlabel(xlabel)
    ax.set_ylabel('δ (–)')
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    fig.tight_layout()
    save(fig, path)
    return True


def _delta_value(values: Mapping[str, str]) -> float | None:
    for key in ('delta', 'delta_mean', 'delta_experimental'):
        if to_float(values.get(key)) is not None:
            return to_float(values.get(key))
    for key, v in values.items():
        if key.startswith('delta') and to_float(v) is not None:
            return to_float(v)
    return None


def figure_delta_gears(statuses: Sequence[tuple[str, Mapping[str, str]]], path: Path) -> bool:
    """Figure 27 analogue: δ per gear (the first ``delta*`` number of each status)."""
    bars = [(values.get('gear') or name, _delta_value(values)) for name, values in statuses]
    bars = [(g, d) for g, d in bars if d is not None]
    if not bars:
        return False
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.bar([str(g) for g, _ in bars], [d for _, d in bars], color='tab:green')
    for k, (_, d) in enumerate(bars):
        ax.annotate(f'{d:.3f}', (k, d), ha='center', va='bottom', fontsize=9)
    ax.set_xlabel('gear')
    ax.set_ylabel('δ (–)')
    ax.set_title('Coefficient of inertia masses per gear')
    ax.grid(True, axis='y', alpha=0.3)
    fig.tight_layout()
    save(fig, path)
    return True


# -- the report --------------------------------------------------------------------------------
def _duration(info: BagInfo, data: ReportData) -> str:
    if data.first_ns is not None and data.last_ns is not None:
        text = f'{(data.last_ns - data.first_ns) * 1e-9:.3f} s of lab time'
        if data.unstamped:
            text += (f' ({data.unstamped} latched message(s) logged at time 0, before lab '
                     'time began, not counted)')
        return text
    return f'{info.duration_ns * 1e-9:.3f} s'


def _header(bag: Path, info: BagInfo, data: ReportData, params_file: Path,
            grav: Mapping[str, Any], pparams: Mapping[str, Any] | None) -> list[str]:
    out = ['# Inertia lab report', '',
           f'- bag: `{bag}` ({len(info.files)} file(s), {info.message_count} messages)',
           f'- duration: {_duration(info, data)}',
           f'- parameter file: `{params_file}`', '']
    out += ['## Messages per topic', '',
            md_table(['topic', 'type', 'messages'],
                     [[f'`{t.name}`', t.type, t.count]
                      for t in sorted(info.topics.values(), key=lambda t: t.name)]), '']
    cfg = grav.get('config') or {}
    rows = [['drum radius r', num(cfg.get('r_m'), '.4f'), 'm'],
            ['fall height h', num(cfg.get('h_m'), '.3f'), 'm'],
            ['gravity g', num(cfg.get('g'), '.4f'), 'm/s²'],
            ['encoder resolution q', num(cfg.get('resolution_rad'), '.4e'), 'rad'],
            ['ε method', cfg.get('method', '–'), ''],
            ['tail fraction left out', num(cfg.get('tail_fraction'), '.2f'), '']]
    if pparams is not None:
        rows += [['pendulum platform radius R', num(pparams['platform_radius_m'], '.4f'), 'm'],
                 ['pendulum disk radius r', num(pparams['disk_radius_m'], '.4f'), 'm'],
                 ['pendulum wire length L', num(pparams['wire_length_m'], '.4f'), 'm'],
                 ['platform mass m_p', num(pparams['platform_mass_kg'], '.3f'), 'kg'],
                 ['oscillations per sample n', pparams['oscillations_per_sample'], ''],
                 ['samples per series', pparams['samples_per_series'], '']]
    out += ['## Rig constants used', '', md_table(['constant', 'value', 'unit'], rows,
                                                  ['l', 'r', 'l']), '']
    return out


@dataclass
class ReportInputs:
    """What the report reads from the bag besides the analyzers' results."""

    bag: Path
    params_file: Path
    info: BagInfo
    data: ReportData
    start: StartingRunResult | None


def read_report_inputs(bag: str | Path, params_file: str | Path | None = None, *,
                       pendulum_messages: bool = False) -> ReportInputs:
    """The bag's description, one pass over its report topics (:func:`scan_bag`) and its
    starting run; the parameter file as given, else the bag's own, else the default.

    Raises:
        BagError: the bag does not exist or cannot be read.
        ConfigError: the parameter file does not exist or is invalid.
    """
    bag = Path(bag)
    info = read_info(bag)                          # BagError if missing / not a bag
    pfile = resolve_params_file(params_file, bag)
    if not pfile.is_file():
        raise ConfigError(f'parameter file {pfile} does not exist')
    data = scan_bag(bag, info, pendulum_messages=pendulum_messages)
    return ReportInputs(bag, pfile, info, data, read_starting_run(bag, pfile))


def _omega_figure(gear: str) -> str:
    return 'omega_' + (''.join(c if c.isalnum() else '_' for c in gear) or 'unknown') + '.png'


def _runs_by_gear(grav: Mapping[str, Any]) -> dict[str, list[Mapping[str, Any]]]:
    by_gear: dict[str, list[Mapping[str, Any]]] = defaultdict(list)
    for r in grav.get('runs', []):
        by_gear[str(r.get('gear'))].append(r)
    return {g: by_gear[g] for g in sorted(by_gear, key=_gear_key)}


def _pendulum_measured(inputs: ReportInputs, pend: Mapping[str, Any]) -> bool:
    return bool(pend.get('samples') or pend.get('table') or inputs.info.counts.get(IMU_TOPIC))


def _delta_in_bag(data: ReportData) -> bool:
    return bool(data.delta_gears or data.delta_n_t or data.delta_v)


def figure_jobs(inputs: ReportInputs, analysis: Mapping[str, Any],
                out: Path) -> dict[str, Callable[[], bool]]:
    """Every figure of the report as an independent step, by file name (the ω panels, the
    heaviest, first): each draws its PNG into ``out`` and says whether it drew one."""
    data, start = inputs.data, inputs.start
    grav = analysis.get('gravitational') or {}
    pend = _pendulum_result(analysis, data, _pendulum_params(inputs.params_file))
    jobs: dict[str, Callable[[], bool]] = {}
    for gear, runs in _runs_by_gear(grav).items():
        name = _omega_figure(gear)
        jobs[name] = partial(figure_omega, gear, runs, data, out / name)
    jobs['i_echiv.png'] = partial(figure_i_echiv, grav, data.rig_truth(), out / 'i_echiv.png')
    if _pendulum_measured(inputs, pend):
        jobs['pendulum_periods.png'] = partial(figure_periods, pend, out / 'pendulum_periods.png')
    if _delta_in_bag(data):
        jobs['delta_turbine_speed.png'] = partial(
            figure_delta_curves, data.delta_n_t, 'turbine speed n_t (rpm)',
            'Figure 8 analogue: δ against the turbine speed', out / 'delta_turbine_speed.png')
        jobs['delta_vehicle_speed.png'] = partial(
            figure_delta_curves, data.delta_v, 'vehicle speed v (m/s)',
            'Figure 9 analogue: δ against the vehicle speed', out / 'delta_vehicle_speed.png')
        jobs['delta_gears.png'] = partial(figure_delta_gears, data.delta_gears,
                                          out / 'delta_gears.png')
    if start is not None:
        jobs[FIGURE_T] = partial(figure_indirect_delta_t, start, out / FIGURE_T)
        jobs[FIGURE_V] = partial(figure_indirect_delta_v, start, out / FIGURE_V)
    return jobs


def report_dir(bag: str | Path, out_dir: str | Path | None) -> Path:
    """``out_dir`` (default :func:`default_out_dir`), created.

    Raises:
        BagError: it cannot be created.
    """
    out = Path(out_dir) if out_dir is not None else default_out_dir(bag)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BagError(f'cannot create the report directory {out}: {exc}') from None
    return out


def write_report(inputs: ReportInputs, analysis: Mapping[str, Any], made: Mapping[str, bool],
                 out: Path) -> Path:
    """Write ``out/report.md`` from the inputs, the analysis and the figures drawn
    (:func:`figure_jobs`' names → drawn); return its path.

    Raises:
        BagError: it cannot be written.
    """
    bag, info, data, pfile, start = (inputs.bag, inputs.info, inputs.data, inputs.params_file,
                                     inputs.start)
    grav = analysis.get('gravitational') or {}
    pparams = _pendulum_params(pfile)
    pend = _pendulum_result(analysis, data, pparams)
    rig_truth = data.rig_truth()
    own_truth, total_truth = data.pendulum_truth()
    pendulum_measured = _pendulum_measured(inputs, pend)
    delta_in_bag = _delta_in_bag(data)
    omega = {gear: _omega_figure(gear) for gear in _runs_by_gear(grav)}

    lines = _header(bag, info, data, pfile, grav, pparams)

    def fig(name: str, caption: str) -> None:
        if made.get(name):
            lines.extend([f'![{caption}]({name})', '', f'_{caption}_', ''])

    # -- gravitational
    rejected = {k: v for k, v in (grav.get('rejected') or {}).items() if v}
    lines += ['## Gravitational method', '',
              f'{grav.get("messages", 0)} encoder messages, {grav.get("accepted", 0)} samples '
              'accepted; rejected: ' + (', '.join(f'{k} {v}' for k, v in rejected.items())
                                        or 'none') + '. Truth: `/sim/rig/run` (simulated rig, '
              'comparison only).', '',
              '### Table 4 analogue: angular accelerations and fit statistics per run', '',
              table4_md(grav), '',
              '### Table 5 analogue: equivalent inertia, computer-assisted method (Eq. 22)', '',
              table5_md(grav, rig_truth), '',
              '### Table 3 analogue: equivalent inertia, classical method (Eq. 19)', '',
              table3_md(grav, rig_truth), '']
    lines += ['### Figures 20/21 analogue: ω(t) with the fitted lines', '']
    for gear, name in omega.items():
        fig(name, f'Gear {gear}: encoder ω(t) of each run, the ε1 (fall) and ε2 (run-down) '
                  'line fits over their fitted spans, the landing and the excluded tail')
    if not any(made.get(name) for name in omega.values()):
        lines += ['_No drop in the bag._', '']
    fig('i_echiv.png', 'I_echiv per gear: Eq. 22 mean ± std, Eq. 19 and the truth')

    # -- pendulum
    lines += ['## Three-wire pendulum', '']
    counts = pend.get('counts') or {}
    if not pendulum_measured:
        lines += ['Not measured: the bag holds no `/pendulum/imu/data`.', '']
    else:
        lines += [f'{counts.get("imu_messages", 0)} IMU messages, {counts.get("swings", 0)} '
                  f'swing(s), {counts.get("samples_valid", 0)} valid and '
                  f'{counts.get("samples_invalid", 0)} invalid sample(s), '
                  f'{counts.get("series_complete", 0)} complete series. Truth: '
                  '`/sim/pendulum/run` (comparison only).', '',
                  '### Table 6 analogue: sample periods (Eq. 33) and their mean (Eq. 34)', '',
                  pendulum_periods_md(pend), '',
                  '### Table 6 analogue: inertias (Eq. 35/36 small angle, amplitude-corrected)',
                  '', table6_md(pend, own_truth, total_truth), '']
        reduced = pend.get('reduced')
        if reduced:
            lines += ['Reduction to the drive sprocket (Eq. 26/27): '
                      f'I_pr = {num(reduced.get("I_pr_kg_m2"), ".5g")} kg·m², '
                      f'I_EP = {num(reduced.get("I_EP_kg_m2"), ".5g")} kg·m² '
                      f'({reduced.get("status", "")}).', '']
        fig('pendulum_periods.png',
            'Figure 26 analogue: period of every sample (points) and the series mean (line)')

    # -- paper method vs this lab's method
    lines += ["## Paper method vs this lab's method", '',
              'Paper: Eq. 22 mean per gear, Eq. 35/36 small angle per part. This lab: the '
              'gravitational joint fit and the exact damped pendulum fit; u and the 95 % '
              'interval from the GUM budget (`analyze --json` `uncertainty`, k = 2) where '
              'available, else from the estimator (platform: period and amplitude only).', '',
              methods_md(grav, pend, analysis.get('uncertainty'), rig_truth, own_truth), '']

    # -- delta
    lines += ['## Coefficient of inertia masses δ', '']
    if not delta_in_bag:
        lines += ['Not in the bag (no `/estimates/delta/...` topics).', '']
    else:
        lines += ['### δ per gear (`/estimates/delta/gears`)', '',
                  delta_gears_md(data.delta_gears), '']
        fig('delta_turbine_speed.png',
            'Figure 8 analogue: δ against the turbine speed, per gear')
        fig('delta_vehicle_speed.png', 'Figure 9 analogue: δ against the vehicle speed, per gear')
        fig('delta_gears.png', 'Figure 27 analogue: δ per gear')

    # -- the starting run
    drawn_start: dict[str, str] = {}
    if made.get(FIGURE_T):
        drawn_start[FIGURE_T] = (
            'Figure 12 analogue: δ(t) by Eq. 15 during the start (gaps and shading: '
            'masked moments), δ from the measured inertias at the same speed, δ per gear '
            '(Eq. 37, as Figure 27) and δ_IVm over each gear’s span; below, v(t) and the '
            'shift instants')
    if made.get(FIGURE_V):
        drawn_start[FIGURE_V] = ('δ against the vehicle speed: the Eq. 15 samples of each '
                                 'gear over δ(v) of the measured inertias (Figure 9), '
                                 'δ_IVm where locked')
    lines += starting_run_md(start, rotating_masses(pfile), drawn_start)

    report = out / 'report.md'
    try:
        tmp = report.with_suffix('.md.tmp')
        tmp.write_text('\n'.join(lines).rstrip() + '\n', encoding='utf8')
        os.replace(tmp, report)
    except OSError as exc:
        raise BagError(f'cannot write {report}: {exc}') from None
    return report
