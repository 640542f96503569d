"""δ from the lab's inertia results: the adapter between the estimators' messages and
:mod:`inertia_lab.estimation.delta`. Pure: no rclpy.

:class:`DeltaSession` reads only results, never ``/sim/...``:

* ``/estimates/gravitational/gears`` (DiagnosticArray): one status per gear with keys ``gear``
  and ``mean_kg_m2`` - (I_TR_exp)_i at the sprocket (Section 5.1); the latest array replaces
  the previous one (it is the whole table);
* ``/estimates/pendulum/reduced`` (DiagnosticStatus): ``I_pr_kg_m2`` (Eq. 26) and
  ``I_EP_kg_m2`` (Eq. 27), present only once every part of the group is measured; ``status``
  says what is missing.

Messages are duck-typed (``msg.status[k].values[j].key/.value``, ``msg.values``), so rclpy and
rosbags-decoded messages work alike; :func:`delta_from_results` takes plain numbers (for
``inertia-lab analyze``).

When the pendulum did not measure every part, ``fallback_i_pr_kg_m2`` /
``fallback_i_ep_kg_m2`` (> 0) of the config stand in, and every status says
"I_pr from config" / "I_EP from config". What cannot be computed is published with a reason
and no δ; everything else still is.

Output layouts (DiagnosticStatus key/value text, floats as ``repr``): :data:`GEAR_KEYS`,
:data:`LOCKED_KEYS`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from inertia_lab.errors import ConfigError, InertiaLabError
from inertia_lab.estimation.text import value_text
from inertia_lab.estimation.delta import (DRIVING_GEARS, LOCKED_GEAR, GearDelta, LockedDelta,
                                          VehicleConfig, delta_curve_speed, delta_curve_turbine,
                                          delta_gear, delta_locked)

__all__ = ['GEAR_KEYS', 'GRAVITATIONAL_TOPIC', 'INPUT_TOPICS', 'LOCKED_KEYS',
           'OPERATING_POINTS', 'PENDULUM_TOPIC', 'DeltaConfig', 'DeltaResults', 'DeltaSession',
           'GearOutcome', 'LockedOutcome', 'delta_from_results', 'gear_values', 'locked_values']

GRAVITATIONAL_TOPIC = '/estimates/gravitational/gears'
PENDULUM_TOPIC = '/estimates/pendulum/reduced'
#: The only topics the session reads.
INPUT_TOPICS: tuple[str, ...] = (GRAVITATIONAL_TOPIC, PENDULUM_TOPIC)

#: How the operating point of the per-gear δ is chosen: ``design`` the converter's highest
#: efficiency in converter mode, ``coupling`` the coupling point (K_h reaches 1),
#: ``turbine_speed`` the configured ``operating_turbine_speed_rpm``.
OPERATING_POINTS: tuple[str, ...] = ('design', 'coupling', 'turbine_speed')

#: Keys of one status of ``/estimates/delta/gears``. Always: gear, reason ('' when δ is
#: computed), I_TR_source, I_pr_source, I_EP_source, notes; the rest only with a δ.
GEAR_KEYS: tuple[str, ...] = (
    'gear', 'delta', 'equation', 'operating_point', 'n_t_rpm', 'n_p_rpm', 'speed_ratio',
    'K_h', 'dnp_dnt', 'converter_efficiency', 'v_m_s', 'v_km_h', 'i_cd', 'eta_cd',
    'I_TR_kg_m2', 'I_TR_source', 'I_pr_kg_m2', 'I_pr_source', 'I_EP_kg_m2', 'I_EP_source',
    'vehicle_mass_kg', 'track_mass_kg', 'sprocket_radius_m', 'term_tracks',
    'term_running_gear', 'term_transmission', 'term_engine_pump', 'reason', 'notes')
#: Keys of ``/estimates/delta/locked``: as :data:`GEAR_KEYS`, with the chain instead of the
#: converter (i_t, eta_t, I_t_IVm_kg_m2 at the engine shaft, term_chain).
LOCKED_KEYS: tuple[str, ...] = (
    'gear', 'delta', 'equation', 'i_t', 'eta_t', 'I_t_IVm_kg_m2', 'I_TR_kg_m2', 'I_TR_source',
    'I_pr_kg_m2', 'I_pr_source', 'I_EP_kg_m2', 'I_EP_source', 'vehicle_mass_kg',
    'track_mass_kg', 'sprocket_radius_m', 'term_tracks', 'term_running_gear', 'term_chain',
    'reason', 'notes')

_PENDULUM = 'pendulum'
_GRAVITATIONAL = 'gravitational'


_v = value_text


@dataclass(frozen=True)
class DeltaConfig:
    """The vehicle and how δ is evaluated.

    Args:
        vehicle: The vehicle (gear train, converter).
        operating_point: One of :data:`OPERATING_POINTS`.
        operating_turbine_speed_rpm: n_t (rpm) for ``turbine_speed``; within the table.
        curve_samples: Points of each sampled δ(n_t) and δ(v) curve (>= 2).
        fallback_i_pr_kg_m2: I_pr (kg·m²) when the pendulum did not measure it; 0 = none.
        fallback_i_ep_kg_m2: I_EP (kg·m²) likewise.
    """

    vehicle: VehicleConfig
    operating_point: str = 'design'
    operating_turbine_speed_rpm: float = 1200.0
    curve_samples: int = 101
    fallback_i_pr_kg_m2: float = 0.0
    fallback_i_ep_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        if self.operating_point not in OPERATING_POINTS:
            raise ConfigError(f"parameter 'operating_point' = {self.operating_point!r} must be "
                              'one of ' + ', '.join(OPERATING_POINTS))
        if not (isinstance(self.curve_samples, int) and self.curve_samples >= 2):
            raise ConfigError(f"parameter 'curve_samples' = {self.curve_samples!r} must be an "
                              'integer >= 2')
        for name in ('fallback_i_pr_kg_m2', 'fallback_i_ep_kg_m2'):
            x = getattr(self, name)
            if not (math.isfinite(x) and x >= 0):
                raise ConfigError(f"parameter '{name}' = {x!r} kg·m² is outside the allowed "
                                  'range [0, inf)')
        conv = self.vehicle.converter
        if conv is not None and self.operating_point == 'turbine_speed':
            conv.check_in_range(self.operating_turbine_speed_rpm, 'operating_turbine_speed_rpm')

    def turbine_speed_rpm(self) -> float | None:
        """n_t (rpm) of the per-gear δ, or None without a converter characteristic."""
        conv = self.vehicle.converter
        if conv is None:
            return None
        if self.operating_point == 'design':
            return conv.design_turbine_speed_rpm
        if self.operating_point == 'coupling':
            return conv.coupling_turbine_speed_rpm
        return float(self.operating_turbine_speed_rpm)


@dataclass(frozen=True)
class _Input:
    value: float | None
    source: str
    reason: str = ''


@dataclass(frozen=True)
class GearOutcome:
    """δ of one gear (``result``) or why not (``reason``), the curves, the inputs' sources."""

    gear: str
    result: GearDelta | None
    reason: str
    i_tr_source: str
    i_pr_source: str
    i_ep_source: str
    operating_point: str
    curve_turbine: tuple[np.ndarray, np.ndarray] | None = None
    curve_speed: tuple[np.ndarray, np.ndarray] | None = None
    notes: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """A δ was computed."""
        return self.result is not None


@dataclass(frozen=True)
class LockedOutcome:
    """δ_IVm (``result``) or why not (``reason``)."""

    result: LockedDelta | None
    reason: str
    i_tr_source: str
    i_pr_source: str
    i_ep_source: str
    notes: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """δ_IVm was computed."""
        return self.result is not None


@dataclass(frozen=True)
class DeltaResults:
    """Every gear's outcome (I..IV), the locked one, the vehicle they belong to."""

    gears: dict[str, GearOutcome]
    locked: LockedOutcome
    vehicle: VehicleConfig = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: ``{'gears': {G: {key: text}}, 'locked': {key: text}, 'curves': {G:
        {'n_t_rpm': [...], 'delta_n_t': [...], 'v_m_s': [...], 'delta_v': [...]}}}``."""
        curves: dict[str, Any] = {}
        for g, o in self.gears.items():
            if o.curve_turbine is not None and o.curve_speed is not None:
                curves[g] = {'n_t_rpm': o.curve_turbine[0].tolist(),
                             'delta_n_t': o.curve_turbine[1].tolist(),
                             'v_m_s': o.curve_speed[0].tolist(),
                             'delta_v': o.curve_speed[1].tolist()}
        return {'gears': {g: gear_values(o, self.vehicle) for g, o in self.gears.items()},
                'locked': locked_values(self.locked, self.vehicle), 'curves': curves}


def _resolve_part_inertia(key: str, measured: float | None, fallback: float,
                          missing: str) -> _Input:
    if measured is not None:
        return _Input(float(measured), _PENDULUM)
    if fallback > 0:
        return _Input(float(fallback), f'config (fallback_{key.lower()}_kg_m2)')
    why = missing or f'nothing on {PENDULUM_TOPIC} yet'
    return _Input(None, '', f'{key} not measured ({why}); set fallback_{key.lower()}_kg_m2 '
                            'to use a value from the config')


def delta_from_results(grav_gears: Mapping[str, float], i_pr: float | None,
                       i_ep: float | None, config: DeltaConfig, *,
                       grav_missing: Mapping[str, str] | None = None,
                       i_pr_missing: str = '', i_ep_missing: str = '',
                       notes: Sequence[str] = ()) -> DeltaResults:
    """δ per gear (Eq. 37, first line, at the configured operating point), the curves
    δ(n_t) (Eq. 12) and δ(v) (Eq. 13/14), and δ_IVm (Eq. 9), from inertia results.

    Args:
        grav_gears: Gravitational mean inertia at the sprocket per gear (kg·m²); gears absent
            get no δ.
        i_pr: Running gear at the sprocket (kg·m², Eq. 26), or None if not measured.
        i_ep: Engine side at the pump (kg·m², Eq. 27), or None if not measured.
        config: Vehicle and evaluation settings (fallback inertias for None).
        grav_missing: Why a gear has no gravitational result (default: a generic reason).
        i_pr_missing: Why I_pr is None (e.g. the pendulum's status).
        i_ep_missing: Why I_EP is None.
        notes: Added to every status (e.g. inconsistencies between inputs and config).
    """
    vehicle = config.vehicle
    pr = _resolve_part_inertia('I_pr', i_pr, config.fallback_i_pr_kg_m2, i_pr_missing)
    ep = _resolve_part_inertia('I_EP', i_ep, config.fallback_i_ep_kg_m2, i_ep_missing)
    notes = tuple(notes) + tuple(f'{k} from config' for k, x in (('I_pr', pr), ('I_EP', ep))
                                 if x.value is not None and x.source != _PENDULUM)
    grav_missing = dict(grav_missing or {})

    def tr_input(gear: str) -> _Input:
        value = grav_gears.get(gear)
        if value is not None and math.isfinite(value) and value > 0:
            return _Input(float(value), _GRAVITATIONAL)
        why = grav_missing.get(gear) or (
            f'no gravitational result for gear {gear} on {GRAVITATIONAL_TOPIC}')
        return _Input(None, '', f'I_TR missing: {why}')

    n_t = config.turbine_speed_rpm()
    gears: dict[str, GearOutcome] = {}
    for gear in DRIVING_GEARS:
        tr = tr_input(gear)
        reasons = []
        if gear not in vehicle.train.gearbox:
            reasons.append(vehicle.train.missing[gear])
        if vehicle.converter is None:
            reasons.append(vehicle.converter_missing)
        reasons += [x.reason for x in (tr, pr, ep) if x.reason]
        if reasons or n_t is None or tr.value is None or pr.value is None or ep.value is None:
            gears[gear] = GearOutcome(gear, None, '; '.join(reasons), tr.source, pr.source,
                                      ep.source, config.operating_point, notes=notes)
            continue
        args = (vehicle, gear, pr.value, ep.value, tr.value)
        try:
            result = delta_gear(*args, n_t)
            curve_n = delta_curve_turbine(*args, samples=config.curve_samples)
            curve_v = delta_curve_speed(*args, samples=config.curve_samples)
        except (InertiaLabError, ValueError) as err:
            gears[gear] = GearOutcome(gear, None, str(err), tr.source, pr.source, ep.source,
                                      config.operating_point, notes=notes)
            continue
        gears[gear] = GearOutcome(gear, result, '', tr.source, pr.source, ep.source,
                                  config.operating_point, curve_n, curve_v, notes)

    tr = tr_input(LOCKED_GEAR)
    reasons = []
    if LOCKED_GEAR not in vehicle.train.gearbox:
        reasons.append(vehicle.train.missing[LOCKED_GEAR])
    reasons += [x.reason for x in (tr, pr, ep) if x.reason]
    locked_result: LockedDelta | None = None
    if not reasons and tr.value is not None and pr.value is not None and ep.value is not None:
        try:
            locked_result = delta_locked(vehicle, pr.value, ep.value, tr.value)
        except (InertiaLabError, ValueError) as err:
            reasons.append(str(err))
    locked = LockedOutcome(locked_result, '; '.join(reasons), tr.source, pr.source, ep.source,
                           notes)
    return DeltaResults(gears, locked, vehicle)


# -- key/value layouts -------------------------------------------------------------------------
def _common(vehicle: VehicleConfig) -> dict[str, str]:
    return {'vehicle_mass_kg': _v(float(vehicle.mass_kg)),
            'track_mass_kg': _v(float(vehicle.track_mass_kg)),
            'sprocket_radius_m': _v(float(vehicle.sprocket_radius_m))}


def gear_values(o: GearOutcome, vehicle: VehicleConfig) -> dict[str, str]:
    """Keys of one status of ``/estimates/delta/gears`` (:data:`GEAR_KEYS`, in that order;
    numbers only with a δ). Units: rpm, m/s, km/h, kg·m², kg, m; the rest dimensionless."""
    r = o.result
    out: dict[str, str] = {'gear': o.gear}
    if r is not None:
        out.update({
            'delta': _v(r.delta), 'equation': 'Eq. 37 (first line), K_h and dn_p/dn_t by Eq. 12',
            'operating_point': o.operating_point, 'n_t_rpm': _v(r.n_t_rpm),
            'n_p_rpm': _v(r.n_p_rpm), 'speed_ratio': _v(r.n_t_rpm / r.n_p_rpm),
            'K_h': _v(r.k_h), 'dnp_dnt': _v(r.dnp_dnt),
            'converter_efficiency': _v(r.converter_efficiency), 'v_m_s': _v(r.v_m_s),
            'v_km_h': _v(3.6 * r.v_m_s), 'i_cd': _v(r.i_cd), 'eta_cd': _v(r.eta_cd),
            'I_TR_kg_m2': _v(r.i_tr_kg_m2)})
    out['I_TR_source'] = o.i_tr_source
    if r is not None:
        out['I_pr_kg_m2'] = _v(r.i_pr_kg_m2)
    out['I_pr_source'] = o.i_pr_source
    if r is not None:
        out['I_EP_kg_m2'] = _v(r.i_ep_kg_m2)
    out['I_EP_source'] = o.i_ep_source
    if r is not None:
        out.update(_common(vehicle))
        out.update({f'term_{k}': _v(v) for k, v in r.terms.items()})
    out['reason'] = o.reason
    out['notes'] = '; '.join(o.notes)
    return out


def locked_values(o: LockedOutcome, vehicle: VehicleConfig) -> dict[str, str]:
    """Keys of ``/estimates/delta/locked`` (:data:`LOCKED_KEYS`; numbers only with a δ)."""
    r = o.result
    out: dict[str, str] = {'gear': LOCKED_GEAR}
    if r is not None:
        out.update({'delta': _v(r.delta),
                    'equation': 'Eq. 9 (= Eq. 37 second line), converter locked',
                    'i_t': _v(r.i_t), 'eta_t': _v(r.eta_t),
                    'I_t_IVm_kg_m2': _v(r.i_t_ivm_kg_m2), 'I_TR_kg_m2': _v(r.i_tr_kg_m2)})
    out['I_TR_source'] = o.i_tr_source
    if r is not None:
        out['I_pr_kg_m2'] = _v(r.i_pr_kg_m2)
    out['I_pr_source'] = o.i_pr_source
    if r is not None:
        out['I_EP_kg_m2'] = _v(r.i_ep_kg_m2)
    out['I_EP_source'] = o.i_ep_source
    if r is not None:
        out.update(_common(vehicle))
        out.update({f'term_{k}': _v(v) for k, v in r.terms.items()})
    out['reason'] = o.reason
    out['notes'] = '; '.join(o.notes)
    return out


# -- the session ---------------------------------------------------------------------------------
def _kv(status: Any) -> dict[str, str]:
    return {str(kv.key): str(kv.value) for kv in getattr(status, 'values', ())}


def _number(text: object) -> float | None:
    """A finite number, or its text; None for anything else."""
    if not isinstance(text, (str, int, float)) or text == '':
        return None
    try:
        x = float(text)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


class DeltaSession:
    """Holds the latest inertia results and computes δ from them on demand."""

    def __init__(self, config: DeltaConfig) -> None:
        self.config = config
        self.grav: dict[str, float] = {}
        self.grav_missing: dict[str, str] = {}
        self.grav_runs: dict[str, int] = {}
        self.pendulum: dict[str, str] | None = None
        self.messages = 0

    def on_gravitational_gears(self, msg: Any) -> None:
        """One ``/estimates/gravitational/gears`` DiagnosticArray (replaces the table)."""
        rows = []
        for st in getattr(msg, 'status', ()):
            values: dict[str, Any] = _kv(st)
            values.setdefault('gear', '')
            if not values['gear']:
                values['gear'] = str(getattr(st, 'name', '')).rsplit('_', 1)[-1]
            rows.append(values)
        self.set_gravitational(rows)

    def set_gravitational(self, gears: Iterable[Mapping[str, Any]]) -> None:
        """The gravitational result per gear (replaces the table): rows with ``gear``,
        ``mean_kg_m2`` (kg·m²) and ``n`` (runs), as numbers or as their text (the keys of
        ``/estimates/gravitational/gears`` and of the offline analyzer's ``gears``)."""
        self.messages += 1
        grav: dict[str, float] = {}
        missing: dict[str, str] = {}
        runs: dict[str, int] = {}
        for values in gears:
            gear = str(values.get('gear') or '')
            if gear not in DRIVING_GEARS:
                continue
            mean = _number(values.get('mean_kg_m2'))
            if mean is None or mean <= 0:
                given = values.get('mean_kg_m2')
                shown = '' if given is None else str(given)    # a number as its message text
                missing[gear] = (f"gravitational gear {gear}: mean_kg_m2 = {shown!r} is not "
                                 'a positive number')
                continue
            grav[gear] = mean
            n = _number(values.get('n'))
            if n is not None:
                runs[gear] = int(n)
        self.grav, self.grav_missing, self.grav_runs = grav, missing, runs

    def on_pendulum_reduced(self, msg: Any) -> None:
        """One ``/estimates/pendulum/reduced`` DiagnosticStatus."""
        self.set_pendulum(_kv(msg))

    def set_pendulum(self, reduced: Mapping[str, str]) -> None:
        """The pendulum's reduced inertias: the key/values of
        ``/estimates/pendulum/reduced`` (``I_pr_kg_m2``, ``I_EP_kg_m2``, ``status``, ...)."""
        self.messages += 1
        self.pendulum = dict(reduced)

    def _notes(self) -> list[str]:
        notes = []
        p = self.pendulum or {}
        r_p = _number(p.get('sprocket_radius_m'))
        r_c = self.config.vehicle.sprocket_radius_m
        if r_p is not None and not math.isclose(r_p, r_c, rel_tol=1e-9):
            notes.append(f'the pendulum reduced I_pr to r_rm = {r_p:g} m, the vehicle config '
                         f'has r_rm = {r_c:g} m')
        i_r = _number(p.get('reducer_ratio'))
        reducer = self.config.vehicle.train.reducer
        if i_r is not None and not math.isclose(i_r, reducer.ratio, rel_tol=1e-9):
            notes.append(f'the pendulum reduced I_EP with i_R = {i_r:g}, the vehicle config '
                         f'has i_R = {reducer.ratio:g}')
        return notes

    def results(self) -> DeltaResults:
        """δ from the latest inputs (see :func:`delta_from_results`)."""
        p = self.pendulum
        i_pr = i_ep = None
        pr_why = ep_why = ''
        if p is not None:
            i_pr = _number(p.get('I_pr_kg_m2'))
            i_ep = _number(p.get('I_EP_kg_m2'))
            pend_status = p.get('status', '')
            pr_why = f"pendulum: {pend_status}" if pend_status else 'pendulum: no I_pr'
            ep_why = f"pendulum: {pend_status}" if pend_status else 'pendulum: no I_EP'
        return delta_from_results(self.grav, i_pr, i_ep, self.config,
                                  grav_missing=self.grav_missing, i_pr_missing=pr_why,
                                  i_ep_missing=ep_why, notes=self._notes())

    def to_dict(self) -> dict[str, Any]:
        """JSON-able result: inputs and :meth:`DeltaResults.to_dict`."""
        return {'method': 'delta', 'messages': self.messages,
                'inputs': {'I_TR_kg_m2': dict(self.grav), 'runs': dict(self.grav_runs),
                           'pendulum': dict(self.pendulum or {})},
                **self.results().to_dict()}
