"""Markdown tables in the layout of Alexa et al. 2020, Tables 3-6, for ``inertia-lab report``.

The gravitational tables take the JSON-able result of
:meth:`~inertia_lab.estimation.gravitational_session.GravitationalSession.to_dict` (the
``gravitational`` entry of :func:`~inertia_lab.offline.run.analyze_bag`), the pendulum tables
the ``pendulum`` entry (``samples``, ``series``, ``table``, ``reduced``, ``counts``; the
key/value text layouts of :mod:`inertia_lab.ros.pendulum_values`). ``truth`` maps a gear or
an item to its true inertia (kg·m²) and adds the truth and error % columns (the same
:func:`~inertia_lab.offline.tables.error_pct` as the text tables). A value that is unknown is
printed as ``–``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from inertia_lab.offline.tables import error_pct

__all__ = ['DASH', 'delta_gears_md', 'md_table', 'methods_md', 'num', 'pendulum_periods_md',
           'table3_md', 'table4_md', 'table5_md', 'table6_md', 'to_float']

#: What an unknown value prints as.
DASH = '–'
PLATFORM = 'platform'


def to_float(value: Any) -> float | None:
    """A number from a float, int or key/value text ('' and None → None; NaN → None)."""
    if value is None or isinstance(value, bool):
        return None
    if isinstance(value, str):
        if not value.strip():
            return None
        try:
            value = float(value)
        except ValueError:
            return None
    if not isinstance(value, (int, float)):
        return None
    x = float(value)
    return x if x == x and x - x == 0.0 else None


def num(value: Any, fmt: str) -> str:
    """``value`` formatted with ``fmt`` (e.g. '.2f', '+.3f'), or :data:`DASH` if unknown."""
    x = to_float(value)
    return DASH if x is None else format(x, fmt)


def _cell(x: Any) -> str:
    return str(x).replace('|', '\\|').replace('\n', ' ')


def md_table(headers: Sequence[str], rows: Iterable[Sequence[Any]],
             align: Sequence[str] | None = None) -> str:
    """A GitHub-flavoured markdown table; ``align`` per column 'l' or 'r' (default: the first
    column left, the others right)."""
    align = align or ['l'] + ['r'] * (len(headers) - 1)
    sep = ['---:' if a == 'r' else ':---' for a in align]
    lines = ['| ' + ' | '.join(_cell(h) for h in headers) + ' |', '| ' + ' | '.join(sep) + ' |']
    lines += ['| ' + ' | '.join(_cell(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


# -- gravitational method --------------------------------------------------------------------
def table4_md(result: Mapping[str, Any]) -> str:
    """Table 4 analogue: per run, mass, ε1 and ε2 (rad/s², by the result's method) with the
    velocity line fit's C_cor (Eq. 23), R² (Eq. 24) and ES % of each phase, fall time."""
    rows = []
    for r in result.get('runs', []):
        fall, rd = r.get('fall') or {}, r.get('rundown') or {}
        rows.append([r['gear'], r['run_index'], num(r.get('mass_kg'), '.1f'),
                     num(r.get('fall_time_s'), '.4f'),
                     num(r.get('eps1_rad_s2'), '.6f'), num(fall.get('c_cor'), '.5f'),
                     num(fall.get('r2'), '.5f'), num(fall.get('se_pct'), '.3f'),
                     num(r.get('eps2_rad_s2'), '.6f'), num(rd.get('c_cor'), '.5f'),
                     num(rd.get('r2'), '.5f'), num(rd.get('se_pct'), '.3f'),
                     'ok' if r.get('valid') else f'invalid: {r.get("reason", "")}'])
    if not rows:
        return '_No drop was recorded._'
    return md_table(['gear', 'run', 'm (kg)', 't fall (s)', 'ε1 (rad/s²)', 'C_cor 1', 'R² 1',
                     'ES 1 (%)', 'ε2 (rad/s²)', 'C_cor 2', 'R² 2', 'ES 2 (%)', 'note'], rows,
                    ['l'] + ['r'] * 11 + ['l'])


def _truth_cells(value: Any, truth: Mapping[str, float] | None, key: str) -> list[str]:
    if truth is None:
        return []
    t = truth.get(key)
    return [num(t, '.2f'), num(error_pct(to_float(value), t), '+.3f')]


def table5_md(result: Mapping[str, Any], truth: Mapping[str, float] | None = None) -> str:
    """Table 5 analogue: per gear each valid run's I_echiv (Eq. 22; velocity line fit beside
    it), the mean and standard deviation (kg·m²); with ``truth`` the truth and error %."""
    head = ['gear', 'run', 'I_echiv (kg·m²)', 'I, velocity fit (kg·m²)', 'std (kg·m²)']
    if truth is not None:
        head += ['truth (kg·m²)', 'error (%)']
    rows = []
    for gear, g in result.get('gears', {}).items():
        for r in g.get('runs', []):
            if r.get('valid'):
                rows.append([gear, r['run_index'], num(r.get('i_echiv_kg_m2'), '.2f'),
                             num(r.get('i_echiv_velocity_kg_m2'), '.2f'), '']
                            + _truth_cells(r.get('i_echiv_kg_m2'), truth, gear))
        rows.append([gear, 'mean', num(g.get('mean_kg_m2'), '.2f'), '',
                     num(g.get('std_kg_m2'), '.2f')]
                    + _truth_cells(g.get('mean_kg_m2'), truth, gear))
    if not rows:
        return '_No valid run._'
    return md_table(head, rows)


def table3_md(result: Mapping[str, Any], truth: Mapping[str, float] | None = None) -> str:
    """Table 3 analogue: per gear dropped with two masses, the mean fall times t1, t2 (s) and
    I by Eq. 19 (kg·m²); with ``truth`` the truth and error %."""
    head = ['gear', 'm1 (kg)', 'n1', 't1 (s)', 'm2 (kg)', 'n2', 't2 (s)', 'I Eq. 19 (kg·m²)']
    if truth is not None:
        head += ['truth (kg·m²)', 'error (%)']
    rows = [[gear, num(c.get('m1_kg'), '.1f'), c.get('n1', DASH), num(c.get('t1_mean_s'), '.4f'),
             num(c.get('m2_kg'), '.1f'), c.get('n2', DASH), num(c.get('t2_mean_s'), '.4f'),
             num(c.get('i_echiv_kg_m2'), '.2f')]
            + _truth_cells(c.get('i_echiv_kg_m2'), truth, gear)
            for gear, c in result.get('classical', {}).items()]
    if not rows:
        return '_No gear was dropped with two different masses._'
    return md_table(head, rows)


# -- three-wire pendulum ---------------------------------------------------------------------
def _periods(row: Mapping[str, Any]) -> list[float]:
    text = str(row.get('periods_s') or '')
    return [x for x in (to_float(p) for p in text.split(',')) if x is not None]


def pendulum_periods_md(result: Mapping[str, Any]) -> str:
    """Table 6 analogue, part 1: per item (latest series) the sample periods T_k = t_n / n
    (Eq. 33, s) and their mean (Eq. 34)."""
    rows = result.get('table') or []
    if not rows:
        return '_No complete series._'
    width = max(len(_periods(r)) for r in rows)
    body = []
    for r in rows:
        ps = _periods(r)
        body.append([r.get('item', ''), r.get('n_oscillations', DASH)]
                    + [format(p, '.6f') for p in ps] + [''] * (width - len(ps))
                    + [num(r.get('mean_period_s'), '.6f'), num(r.get('period_std_s'), '.2e')])
    return md_table(['item', 'n osc.'] + [f'T{k} (s)' for k in range(1, width + 1)]
                    + ['T mean (s)', 'std (s)'], body)


def _item_inertias(row: Mapping[str, Any]) -> tuple[Any, Any]:
    if row.get('item') == PLATFORM:
        return row.get('inertia_small_angle_kg_m2'), row.get('inertia_corrected_kg_m2')
    return row.get('part_inertia_small_angle_kg_m2'), row.get('part_inertia_corrected_kg_m2')


def table6_md(result: Mapping[str, Any], truth: Mapping[str, float] | None = None,
              truth_total: Mapping[str, float] | None = None) -> str:
    """Table 6 analogue, part 2: per item the mass that swings, the mean amplitude, the total
    inertia that swings by Eq. 35 and amplitude-corrected, the item's own inertia (platform:
    I_p; part: I_i = I_p-i - I_p, Eq. 36) small-angle and corrected; with ``truth`` (item →
    its own true inertia) the truth and both errors %; ``truth_total`` (item → true inertia of
    what swings) adds that truth."""
    rows = result.get('table') or []
    if not rows:
        return '_No complete series._'
    head = ['item', 'm swinging (kg)', 'φ0 mean (°)', 'I total Eq. 35 (kg·m²)',
            'I total corr. (kg·m²)']
    if truth_total is not None:
        head += ['truth total (kg·m²)']
    head += ['I item Eq. 35/36 (kg·m²)', 'I item corr. (kg·m²)']
    if truth is not None:
        head += ['truth item (kg·m²)', 'error Eq. 35/36 (%)', 'error corr. (%)']
    body = []
    for r in rows:
        item = str(r.get('item', ''))
        small, corr = _item_inertias(r)
        cells = [item, num(r.get('mass_kg'), '.3f'), num(r.get('mean_amplitude_deg'), '.2f'),
                 num(r.get('inertia_small_angle_kg_m2'), '.6f'),
                 num(r.get('inertia_corrected_kg_m2'), '.6f')]
        if truth_total is not None:
            cells.append(num(truth_total.get(item), '.6f'))
        cells += [num(small, '.6f'), num(corr, '.6f')]
        if truth is not None:
            t = truth.get(item)
            cells += [num(t, '.6f'), num(error_pct(to_float(small), t), '+.3f'),
                      num(error_pct(to_float(corr), t), '+.3f')]
        body.append(cells)
    return md_table(head, body)


# -- paper method vs this lab's method ----------------------------------
def _ci(lo: Any, hi: Any) -> str:
    a, b = to_float(lo), to_float(hi)
    return DASH if a is None or b is None else f'[{a:.6g}, {b:.6g}]'


def methods_md(grav: Mapping[str, Any], pend: Mapping[str, Any],
               unc: Mapping[str, Any] | None, rig_truth: Mapping[str, float] | None = None,
               own_truth: Mapping[str, float] | None = None) -> str:
    """Per gear and per part: the paper's value (Eq. 22 mean; Eq. 35/36 small angle), this
    lab's (gravitational joint fit; exact damped pendulum fit) with its 95 % interval (the full
    GUM budget of ``unc`` when there, else the estimator's own), the truth and both errors %."""
    unc = unc or {}
    rig_truth, own_truth = rig_truth or {}, own_truth or {}
    head = ['quantity', 'paper (kg·m²)', 'this lab (kg·m²)', 'u (kg·m²)', '95 % interval',
            'truth (kg·m²)', 'error paper (%)', 'error lab (%)']
    body = []
    jf = (grav.get('joint_fit') or {}).get('gears') or {}
    for gear, g in sorted((grav.get('gears') or {}).items()):
        j = jf.get(gear) or {}
        b = (unc.get('joint_fit') or {}).get(gear) or {}
        lab = j.get('i_kg_m2') if j.get('valid') else None
        ci = _ci(b.get('ci95_low'), b.get('ci95_high')) if b else \
            _ci(*((j.get('ci95') or {}).get('I') or (None, None)))
        u = b.get('u') if b else (j.get('se') or {}).get('I')
        t = rig_truth.get(gear)
        body.append([f'I_echiv gear {gear} (Eq. 22 / joint fit)',
                     num(g.get('mean_kg_m2'), '.6g'), num(lab, '.6g'), num(u, '.3g'), ci,
                     num(t, '.6g'), num(error_pct(to_float(g.get('mean_kg_m2')), t), '+.3f'),
                     num(error_pct(to_float(lab), t), '+.3f')])
    parts = unc.get('parts') or {}
    for r in pend.get('table') or []:
        item = str(r.get('item', ''))
        if item == PLATFORM:
            small, lab = r.get('inertia_small_angle_kg_m2'), r.get('inertia_exact_kg_m2')
            u = r.get('inertia_corrected_u_kg_m2')
            ci = _ci(r.get('inertia_corrected_ci95_low_kg_m2'),
                     r.get('inertia_corrected_ci95_high_kg_m2'))
        else:
            small, lab = r.get('part_inertia_small_angle_kg_m2'), r.get('part_inertia_exact_kg_m2')
            b = parts.get(item) or {}
            u = b.get('u') if b else r.get('part_inertia_corrected_u_kg_m2')
            ci = _ci(b.get('ci95_low'), b.get('ci95_high')) if b else _ci(
                r.get('part_inertia_corrected_ci95_low_kg_m2'),
                r.get('part_inertia_corrected_ci95_high_kg_m2'))
        t = own_truth.get(item)
        body.append([f'I {item} (Eq. 35/36 / exact fit)', num(small, '.6g'), num(lab, '.6g'),
                     num(u, '.3g'), ci, num(t, '.6g'),
                     num(error_pct(to_float(small), t), '+.3f'),
                     num(error_pct(to_float(lab), t), '+.3f')])
    if not body:
        return '_No gravitational or pendulum result._'
    return md_table(head, body)


# -- coefficient of inertia masses δ ---------------------------------------------------------
def delta_gears_md(statuses: Sequence[tuple[str, Mapping[str, str]]]) -> str:
    """Every status of ``/estimates/delta/gears`` (name, key/values) as one row; the columns
    are the union of the keys in order of appearance (numbers printed to 6 significant
    digits)."""
    if not statuses:
        return '_No δ per gear in the bag._'
    keys: list[str] = []
    for _, values in statuses:
        keys += [k for k in values if k not in keys]
    body = []
    for name, values in statuses:
        cells: list[str] = [name]
        for k in keys:
            v = values.get(k, '')
            x = to_float(v)
            cells.append(format(x, '.6g') if x is not None and not v.strip().isdigit()
                         else (v or DASH))
        body.append(cells)
    return md_table(['status'] + keys, body)
