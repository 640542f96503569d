"""The report's figures (Figures 20/21, 26, 8, 9 and 27 analogues, and I_echiv per gear):
each draws one PNG and says whether it had anything to draw."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from inertia_lab.offline.tables import error_pct
from inertia_lab.report.data import ReportData
from inertia_lab.report.figures import pyplot, save
from inertia_lab.report.markdown import num, to_float

__all__ = ['MAX_PANEL_POINTS', 'figure_delta_curves', 'figure_delta_gears', 'figure_i_echiv',
           'figure_omega', 'figure_periods', 'gear_key']

_NS = 1_000_000_000
_GEAR_ORDER = ('I', 'II', 'III', 'IV', 'N')


def gear_key(g: str) -> tuple[int, str]:
    """Sort key of a gear label: I, II, III, IV, N, then any other."""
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
    save(fig, path)
    return True


def figure_i_echiv(grav: Mapping[str, Any], truth: Mapping[str, float], path: Path) -> bool:
    """I_echiv per gear: Eq. 22 mean ± std, Eq. 19 (classical), truth. False if no gear."""
    gears = sorted(set(grav.get('gears', {})) | set(grav.get('classical', {})), key=gear_key)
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
    save(fig, path)
    return True


def figure_delta_curves(curves: Mapping[str, tuple[np.ndarray, np.ndarray]], xlabel: str,
                        title: str, path: Path) -> bool:
    """Figures 8/9 analogue: δ against the turbine speed or the vehicle speed, per gear."""
    if not curves:
        return False
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for gear in sorted(curves, key=gear_key):
        x, d = curves[gear]
        ax.plot(x, d, '-', lw=1.5, label=f'gear {gear}')
    ax.set_xlabel(xlabel)
    ax.set_ylabel('δ (–)')
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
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
    save(fig, path)
    return True
