"""Text tables of the gravitational method in the layout of Alexa et al. 2020, Tables 3-5.

Every function takes the JSON-able result of
:meth:`~inertia_lab.estimation.gravitational_session.GravitationalSession.to_dict` (what
``inertia-lab analyze --json`` prints under ``gravitational``), so a campaign, a live session
and an offline analysis print the same tables. ``truth`` maps a gear label to the true
equivalent inertia (kg·m²) -- from the bag's ``/sim/rig/run`` messages
(:func:`truth_from_rig_runs`) or from the parameter file -- and adds the truth and the error %.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

__all__ = ['error_pct', 'format_delta', 'format_gravitational', 'format_table3', 'format_table4',
           'format_table5', 'format_table6', 'truth_from_rig_runs']


def error_pct(value: float | None, truth: float | None) -> float | None:
    """Relative error ``100 (value - truth) / truth`` (%), ``None`` if either is unknown."""
    if value is None or truth is None or truth == 0:
        return None
    return 100.0 * (value - truth) / truth


def truth_from_rig_runs(runs: Iterable[Mapping[str, str]]) -> dict[str, float]:
    """Gear → true inertia from ``/sim/rig/run`` key/value dicts (keys ``gear`` and
    ``inertia_kg_m2``); the last run of a gear wins."""
    return {r['gear']: float(r['inertia_kg_m2']) for r in runs
            if r.get('gear') and r.get('inertia_kg_m2')}


def _f(x: Any, fmt: str, width: int) -> str:
    if not isinstance(x, (int, float)):
        return f'{"–":>{width}}'
    sign = fmt[0] if fmt[0] in '+- ' else ''
    return format(x, f'{sign}{width}{fmt[len(sign):]}')


def _rows(lines: list[str]) -> str:
    return '\n'.join(lines)


def format_table4(result: Mapping[str, Any]) -> str:
    """Table 4 analogue: per run, ε1 and ε2 (rad/s², by the result's method) with the velocity
    line fit's C_cor (Eq. 23), R² (Eq. 24) and ES % of each phase."""
    lines = ['Table 4 analogue: angular accelerations and fit statistics per run',
             f'{"gear":>4} {"run":>4} {"m kg":>6} {"eps1":>9} {"Ccor1":>7} {"R2_1":>7} '
             f'{"ES1%":>6} {"eps2":>9} {"Ccor2":>7} {"R2_2":>7} {"ES2%":>6}  note']
    for r in result.get('runs', []):
        fall, rd = r.get('fall') or {}, r.get('rundown') or {}
        lines.append(
            f'{r["gear"]:>4} {r["run_index"]:>4} {_f(r["mass_kg"], ".0f", 6)} '
            f'{_f(r["eps1_rad_s2"], ".4f", 9)} {_f(fall.get("c_cor"), ".4f", 7)} '
            f'{_f(fall.get("r2"), ".4f", 7)} {_f(fall.get("se_pct"), ".2f", 6)} '
            f'{_f(r["eps2_rad_s2"], ".4f", 9)} {_f(rd.get("c_cor"), ".4f", 7)} '
            f'{_f(rd.get("r2"), ".4f", 7)} {_f(rd.get("se_pct"), ".2f", 6)}  '
            + ('' if r['valid'] else f'invalid: {r["reason"]}'))
    return _rows(lines)


def format_table5(result: Mapping[str, Any], truth: Mapping[str, float] | None = None) -> str:
    """Table 5 analogue: per gear, each valid run's I_echiv (Eq. 22), mean and standard
    deviation (kg·m²); with ``truth``: the true inertia and the error % of each."""
    head = f'{"gear":>4} {"run":>4} {"I_echiv kg·m²":>14} {"I (vel. fit)":>13}'
    if truth is not None:
        head += f' {"truth":>9} {"error %":>8}'
    lines = ['Table 5 analogue: equivalent inertia, computer-assisted method (Eq. 22)', head]
    for gear, g in result.get('gears', {}).items():
        t = truth.get(gear) if truth is not None else None
        for r in g['runs']:
            if not r['valid']:
                continue
            row = (f'{gear:>4} {r["run_index"]:>4} {_f(r["i_echiv_kg_m2"], ".1f", 14)} '
                   f'{_f(r["i_echiv_velocity_kg_m2"], ".1f", 13)}')
            if truth is not None:
                row += f' {_f(t, ".1f", 9)} {_f(error_pct(r["i_echiv_kg_m2"], t), "+.2f", 8)}'
            lines.append(row)
        row = f'{gear:>4} {"mean":>4} {_f(g["mean_kg_m2"], ".1f", 14)} ' \
              f'{"± " + format(g["std_kg_m2"], ".1f") if g["std_kg_m2"] is not None else "":>13}'
        if truth is not None:
            row += f' {_f(t, ".1f", 9)} {_f(error_pct(g["mean_kg_m2"], t), "+.2f", 8)}'
        lines.append(row)
    return _rows(lines)


def format_table3(result: Mapping[str, Any], truth: Mapping[str, float] | None = None) -> str:
    """Table 3 analogue: per gear with two masses, mean fall times t1, t2 (s) and I by Eq. 19
    (kg·m²); with ``truth``: the true inertia and the error %."""
    head = f'{"gear":>4} {"m1 kg":>6} {"t1 s":>7} {"m2 kg":>6} {"t2 s":>7} {"I kg·m²":>9}'
    if truth is not None:
        head += f' {"truth":>9} {"error %":>8}'
    lines = ['Table 3 analogue: equivalent inertia, classical method (Eq. 19)', head]
    classical = result.get('classical', {})
    for gear, c in classical.items():
        t = truth.get(gear) if truth is not None else None
        row = (f'{gear:>4} {c["m1_kg"]:6.0f} {c["t1_mean_s"]:7.3f} {c["m2_kg"]:6.0f} '
               f'{c["t2_mean_s"]:7.3f} {c["i_echiv_kg_m2"]:9.1f}')
        if truth is not None:
            row += f' {_f(t, ".1f", 9)} {_f(error_pct(c["i_echiv_kg_m2"], t), "+.2f", 8)}'
        lines.append(row)
    if not classical:
        lines.append('  (no gear was dropped with two different masses)')
    return _rows(lines)


def format_gravitational(result: Mapping[str, Any],
                         truth: Mapping[str, float] | None = None) -> str:
    """Tables 4, 5 and 3 analogues, with the reject counts."""
    rejected = {k: v for k, v in result.get('rejected', {}).items() if v}
    counts = (f'{result.get("messages", 0)} joint states, {result.get("accepted", 0)} samples '
              f'accepted, rejected: ' + (', '.join(f'{k} {v}' for k, v in rejected.items())
                                         or 'none'))
    if not result.get('runs'):                   # no drop in the bag: no empty tables
        return f'{counts}\n  (no drop in the bag: Tables 4, 5 and 3 have nothing to show)'
    return '\n\n'.join([counts, format_table4(result), format_table5(result, truth),
                        format_table3(result, truth)])


def format_table6(result: Mapping[str, Any], truth: Mapping[str, float] | None = None) -> str:
    """Table 6 analogue: per item the sample periods (Eq. 33), their mean (Eq. 34), the
    inertia by Eq. 35/36 (small angle) and amplitude-corrected, truth and error %.

    ``truth`` maps an item ('platform' or a part name) to its true inertia (kg·m²): the
    platform's own, or the part's alone.
    """
    rows = result.get('table') or []
    if not rows:
        return 'Table 6 analogue: three-wire pendulum\n  (no complete series in the bag)'
    truth = truth or {}
    lines = ['Table 6 analogue: three-wire pendulum (I of the platform, or of the part alone)',
             f'{"item":<22}{"n":>3} {"T mean s":>9} {"T std µs":>9} {"phi0 °":>7} '
             f'{"I Eq.35/36":>11} {"I corrected":>12} {"truth":>9} {"err 35/36 %":>12} '
             f'{"err corr. %":>12}']
    for row in rows:
        item = row.get('item', '')
        if item == 'platform':
            small, corrected = row.get('inertia_small_angle_kg_m2'), \
                row.get('inertia_corrected_kg_m2')
        else:
            small, corrected = row.get('part_inertia_small_angle_kg_m2'), \
                row.get('part_inertia_corrected_kg_m2')
        small_f = float(small) if small not in (None, '') else None
        corr_f = float(corrected) if corrected not in (None, '') else None
        std = row.get('period_std_s')
        lines.append(
            f'{item:<22}{row.get("samples", ""):>3} '
            f'{_f(_num(row.get("mean_period_s")), ".5f", 9)} '
            f'{_f(None if std in (None, "") else 1e6 * float(std), ".0f", 9)} '
            f'{_f(_num(row.get("mean_amplitude_deg")), ".1f", 7)} '
            f'{_f(small_f, ".4f", 11)} {_f(corr_f, ".4f", 12)} '
            f'{_f(truth.get(item), ".4f", 9)} '
            f'{_f(error_pct(small_f, truth.get(item)), "+.2f", 12)} '
            f'{_f(error_pct(corr_f, truth.get(item)), "+.3f", 12)}')
        periods = row.get('periods_s')
        if periods:
            shown = ' '.join(f'{float(x):.5f}' for x in str(periods).split(','))
            lines.append(f'{"":<22}    periods s: {shown}')
    return '\n'.join(lines)


def _num(value: Any) -> float | None:
    return None if value in (None, '') else float(value)


def format_delta(result: Mapping[str, Any], truth: Mapping[str, float] | None = None) -> str:
    """δ per gear (hydromechanical, Eq. 37 first line, at the operating point) and δ_IVm
    (converter locked, Eq. 37 second line); ``truth`` maps a gear (or 'IVm') to a reference δ.
    """
    truth = truth or {}
    if result.get('error'):
        return f'Coefficient of inertia masses δ (Eq. 37)\n  {result["error"]}'
    lines = ['Coefficient of inertia masses δ (Eq. 37)',
             f'{"gear":<5}{"delta":>8} {"n_t rpm":>8} {"K_h":>6} {"dnp/dnt":>8} '
             f'{"I_TR kg·m²":>11} {"reference":>10} {"diff %":>7}  note']
    rows = [(g, v) for g, v in (result.get('gears') or {}).items()]
    rows.append(('IVm', result.get('locked') or {}))
    shared = _shared_reason([str(v.get('reason') or '') for _, v in rows])
    if shared and all(_num(v.get('delta')) is None and
                      str(v.get('reason') or '') == '; '.join(shared) for _, v in rows):
        # nothing to tabulate, and one reason for all of it: said once, no empty rows
        return '\n'.join([lines[0], '  no δ for any gear: ' + '; '.join(shared)])
    for gear, v in rows:
        delta = _num(v.get('delta'))
        reason = str(v.get('reason') or '')
        for part in shared:                       # said once, below the table
            reason = '; '.join(p for p in reason.split('; ') if p != part)
        lines.append(
            f'{gear:<5}{_f(delta, ".4f", 8)} {_f(_num(v.get("n_t_rpm")), ".0f", 8)} '
            f'{_f(_num(v.get("K_h")), ".3f", 6)} {_f(_num(v.get("dnp_dnt")), ".3f", 8)} '
            f'{_f(_num(v.get("I_TR_kg_m2")), ".1f", 11)} {_f(truth.get(gear), ".4f", 10)} '
            f'{_f(error_pct(delta, truth.get(gear)), "+.2f", 7)}  '
            + (reason or ('no δ: see below' if delta is None and shared else '')))
    if shared:
        lines.append('  every gear: ' + '; '.join(shared))
    return '\n'.join(lines)


def _shared_reason(reasons: list[str]) -> list[str]:
    """The parts ('; '-separated) of a reason that every row of more than one gives: a
    missing input that applies to all of them, to be said once."""
    if len(reasons) < 2 or not all(reasons):
        return []
    first = reasons[0].split('; ')
    return [part for part in first if all(part in r.split('; ') for r in reasons[1:])]
