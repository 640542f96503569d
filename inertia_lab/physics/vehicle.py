"""Longitudinal dynamics of the tracked vehicle during the starting process (Alexa et al. 2020,
Section 4, Eq. 1-8 and 15, Figures 1 and 10). Pure: no rclpy.

Bodies and states (SI; speeds in rad/s inside, rpm only in tables):

* pump side, inertia I_EP (engine side reduced to the converter pump, Eq. 1/27), speed ω_p;
  the engine turns at ω_e = i_R ω_p and gives M_e(n_e, throttle) (tabulated), i.e.
  i_R η_R M_e at the pump;
* turbine side, inertia I_T (turbine and gearbox input, *at the turbine*), speed ω_t;
* the vehicle, speed v, with the equivalent mass
  M_o = M_a + m_s + (I_pr + I_TR,i − i_cd² η_cd I_T) / r_rm²: the measured I_TR of gear i is
  the whole chain turbine→sprocket reduced to the sprocket (Section 5.1), so the part behind
  the gear clutch is I_TR,i minus the reduced turbine side. With the gear clutch locked the
  vehicle therefore carries exactly M_a + m_s + (I_pr + I_TR,i)/r_rm², as in Eq. 10.

Torque converter (hydrodynamic): pump torque M_p = (n_p / K(i_h))² with the capacity factor K
(rpm/√(N·m)) against the speed ratio i_h = n_t / n_p, turbine torque M_t = K_h(i_h) M_p, both
tables linearly interpolated. K_h(i_h) comes from the δ estimator's converter table (points
n_t/n_p, K_h), so the simulated vehicle and the δ estimator share one characteristic. Past the
last K point the pump torque falls linearly to 0 at i_h = 1 (fluid coupling with K_h = the last
table value, 1 past the coupling point) and turns negative beyond (overrun). Converter mode
(K_h > 1) becomes clutch (coupling) mode by the table itself; in gear IV a lock-up clutch
between pump and turbine fills once i_h reaches ``lockup_speed_ratio`` and, as it sticks,
turns the chain into the rigid mechanical one of Eq. 9 (δ_IVm).

Gearbox: the planetary gears of ``gears`` (a sequence of I-IV) with upshifts at given vehicle
speeds. A shift vents the engaged clutch (pressure from :mod:`inertia_lab.instruments.hydraulics`),
the gear counts as released below the release threshold, then the next clutch fills; a clutch's
torque capacity is ``clutch_capacity_nm`` × p / p_supply (at the turbine). A slipping clutch
transmits ±capacity; it sticks when its slip speed crosses 0 and the torque needed to keep it
stuck is within capacity, and breaks away when that torque exceeds it. The shift ends when the
on-going clutch sticks.

Resistances (Fig. 10): propulsion system R_pr = M_a g (f_pr + f_pr1 v), rolling
R_s = f_s M_a g cos α, grade R_α = M_a g sin α, air R_a = ½ ρ (c_x A) v². At rest they hold the
vehicle until the drive force exceeds them (no roll-back).

Traction force of Eq. 15 (the paper's Simulink block, Fig. 10): F_t = M_e i_R η_R K_h i_cd η_cd
/ r_rm (K_h = 1 with the lock-up clutch stuck) - the steady-state force, not reduced by the
rotating masses, so that (F_t − R)/(a M_a) is δ.

Integration: scipy ``solve_ivp`` (DOP853, rtol = :data:`RTOL`, atol scaled per state) between
mode changes, which are located as events; energies are integrated alongside for the
bookkeeping test (engine work = kinetic energy + losses).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol, cast

import numpy as np

from inertia_lab.errors import ConfigError
from inertia_lab.vehicle_data import DRIVING_GEARS, LOCKED_GEAR, VehicleConfig
from inertia_lab.instruments.hydraulics import ClutchFill, PressureCurve

__all__ = [
    'ATOL_ENERGY_J', 'RTOL', 'ConverterMap', 'EngineMap', 'LockupState', 'Resistances',
    'RotatingMasses', 'ShiftSchedule', 'VehicleModel', 'VehicleSample', 'VehicleSimulator', 'RPM',
]

RPM = 30.0 / math.pi          #: rad/s -> rpm
RTOL = 1e-9                   #: relative tolerance of solve_ivp
ATOL_ENERGY_J = 1e-3          #: absolute tolerance of the energy states (J)
_MAX_EVENTS = 100_000
_TINY = 1e-12


def _finite_list(name: str, values: Sequence[float], min_len: int = 2) -> np.ndarray:
    arr = np.asarray(list(values), dtype=float)
    if arr.ndim != 1 or arr.size < min_len:
        raise ConfigError(f"parameter '{name}' needs at least {min_len} points, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"parameter '{name}' = {list(values)!r} must be finite")
    return arr


def _strictly_increasing(name: str, arr: np.ndarray, unit: str = '') -> None:
    steps = np.diff(arr)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        u = f' {unit}' if unit else ''
        raise ConfigError(f"parameter '{name}' is not strictly increasing (point {k + 1}: "
                          f'{arr[k]:g}{u}, point {k + 2}: {arr[k + 1]:g}{u})')


def check_throttle(throttle: float, name: str = 'throttle') -> float:
    """``throttle`` (accelerator pedal position, -) if in [0, 1], else ConfigError."""
    if isinstance(throttle, bool) or not (isinstance(throttle, (int, float))
                                          and math.isfinite(throttle) and 0 <= throttle <= 1):
        raise ConfigError(f"'{name}' = {throttle!r} is outside the allowed range [0, 1] "
                          '(accelerator pedal position)')
    return float(throttle)


# -- engine ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class EngineMap:
    """Engine torque M_e (N·m) against engine speed (rpm) and throttle (-), bilinear.

    ``torque_nm`` is row-major by speed: ``torque_nm[i * len(throttle) + j]`` at
    ``speed_rpm[i]``, ``throttle[j]``. Speeds strictly increasing; throttle strictly increasing
    from 0 to 1; torque non-decreasing in throttle at every speed. Outside the speed range the
    end values hold (put the governor cut-off into the table).
    """

    speed_rpm: tuple[float, ...]
    throttle: tuple[float, ...]
    torque_nm: tuple[float, ...]
    names: tuple[str, str, str] = field(
        default=('engine.speed_rpm', 'engine.throttle', 'engine.torque_nm'), compare=False)

    def __post_init__(self) -> None:
        sn, tn, qn = self.names
        n = _finite_list(sn, self.speed_rpm)
        th = _finite_list(tn, self.throttle)
        q = _finite_list(qn, self.torque_nm, 4)
        if n[0] < 0:
            raise ConfigError(f"parameter '{sn}' starts at {n[0]:g} rpm; allowed >= 0")
        _strictly_increasing(sn, n, 'rpm')
        _strictly_increasing(tn, th)
        if th[0] != 0.0 or th[-1] != 1.0:
            raise ConfigError(f"parameter '{tn}' = {list(self.throttle)!r} must run from 0 to 1")
        if q.size != n.size * th.size:
            raise ConfigError(f"parameter '{qn}' has {q.size} values; needs len({sn}) x "
                              f'len({tn}) = {n.size} x {th.size} = {n.size * th.size} (row-major '
                              'by speed)')
        grid = q.reshape(n.size, th.size)
        for i in range(n.size):
            if np.any(np.diff(grid[i]) < 0):
                raise ConfigError(f"parameter '{qn}' is not monotonic in throttle at "
                                  f'{n[i]:g} rpm: {grid[i].tolist()!r} (torque must not fall '
                                  'as the pedal is pressed)')
        object.__setattr__(self, '_n', n)
        object.__setattr__(self, '_th', th)
        object.__setattr__(self, '_grid', grid)

    def torque(self, n_e_rpm: float, throttle: float) -> float:
        """M_e (N·m) at ``n_e_rpm`` and ``throttle``."""
        n, th, grid = self._n, self._th, self._grid  # type: ignore[attr-defined]
        j = int(np.clip(np.searchsorted(th, throttle, side='right') - 1, 0, th.size - 2))
        w = (throttle - th[j]) / (th[j + 1] - th[j])
        lo = float(np.interp(n_e_rpm, n, grid[:, j]))
        hi = float(np.interp(n_e_rpm, n, grid[:, j + 1]))
        return cast(float, lo + w * (hi - lo))


# -- converter -------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConverterMap:
    """Capacity factor K(i_h) (rpm/√(N·m)) and transformation ratio K_h(i_h) (-) against the
    speed ratio i_h = n_t / n_p, each strictly increasing in [0, 1) (K) or [0, 1] (K_h)."""

    capacity_speed_ratio: tuple[float, ...]
    capacity_factor: tuple[float, ...]
    kh_speed_ratio: tuple[float, ...]
    transformation_ratio: tuple[float, ...]
    names: tuple[str, str, str, str] = field(
        default=('converter.capacity_speed_ratio', 'converter.capacity_factor',
                 'delta_estimator converter (n_t/n_p)', 'converter.transformation_ratio'),
        compare=False)

    def __post_init__(self) -> None:
        rn, kn, hn, khn = self.names
        r = _finite_list(rn, self.capacity_speed_ratio)
        k = _finite_list(kn, self.capacity_factor)
        h = _finite_list(hn, self.kh_speed_ratio)
        kh = _finite_list(khn, self.transformation_ratio)
        if r.size != k.size:
            raise ConfigError(f"parameters '{rn}' and '{kn}' differ in length ({r.size} and "
                              f'{k.size} points)')
        if h.size != kh.size:
            raise ConfigError(f"'{hn}' and '{khn}' differ in length ({h.size} and {kh.size})")
        if r[0] != 0.0 or r[-1] >= 1.0 or r[0] < 0:
            raise ConfigError(f"parameter '{rn}' = {list(self.capacity_speed_ratio)!r} must "
                              'start at 0 (stall) and stay below 1')
        _strictly_increasing(rn, r)
        _strictly_increasing(hn, h)
        if h[0] < 0 or h[-1] > 1:
            raise ConfigError(f"'{hn}' = {h.tolist()!r} must lie in [0, 1]")
        if np.any(k <= 0):
            raise ConfigError(f"parameter '{kn}' = {k.tolist()!r} must be > 0 everywhere")
        if np.any(kh <= 0):
            raise ConfigError(f"parameter '{khn}' = {kh.tolist()!r} must be > 0 everywhere")
        object.__setattr__(self, '_r', r)
        object.__setattr__(self, '_k', k)
        object.__setattr__(self, '_h', h)
        object.__setattr__(self, '_kh', kh)

    @classmethod
    def from_vehicle(cls, vehicle: VehicleConfig, capacity_speed_ratio: Sequence[float],
                     capacity_factor: Sequence[float]) -> ConverterMap:
        """K_h(i_h) from the δ estimator's converter table (i_h = n_t/n_p per point)."""
        conv = vehicle.converter
        if conv is None:
            raise ConfigError('vehicle_dynamics needs the torque-converter table of the '
                              'delta_estimator section (converter.abscissa_values, '
                              'converter.transformation_ratio, converter.pump_speed_rpm)')
        ratio = [nt / npump for nt, npump in zip(conv.turbine_speed_rpm, conv.pump_speed_rpm)]
        return cls(tuple(capacity_speed_ratio), tuple(capacity_factor), tuple(ratio),
                   conv.transformation_ratio,
                   ('converter.capacity_speed_ratio', 'converter.capacity_factor',
                    'speed ratio n_t/n_p of the delta_estimator converter table',
                    'converter.transformation_ratio'))

    def k_h(self, i_h: float) -> float:
        """K_h at speed ratio ``i_h`` (1 past i_h = 1)."""
        if i_h >= 1.0:
            return 1.0
        return float(np.interp(i_h, self._h, self._kh))  # type: ignore[attr-defined]

    def capacity(self, i_h: float) -> float:
        """K at speed ratio ``i_h`` within the table (clamped)."""
        return float(np.interp(i_h, self._r, self._k))  # type: ignore[attr-defined]

    @property
    def stall_torque_ratio(self) -> float:
        """K_h at i_h = 0."""
        return self.k_h(0.0)

    @property
    def coupling_speed_ratio(self) -> float:
        """First speed ratio at which K_h reaches 1 (linear between table points); 1 if never."""
        h, kh = self._h, self._kh  # type: ignore[attr-defined]
        if kh[0] <= 1.0:
            return float(h[0])
        for a in range(h.size - 1):
            if kh[a + 1] <= 1.0:
                return float(h[a] + (kh[a] - 1.0) / (kh[a] - kh[a + 1]) * (h[a + 1] - h[a]))
        return 1.0

    def torques(self, omega_p: float, omega_t: float) -> tuple[float, float, float]:
        """(M_p, M_t, i_h): pump and turbine torque (N·m) and speed ratio."""
        n_p = omega_p * RPM
        if n_p <= _TINY:
            return 0.0, 0.0, 0.0
        i_h = max(omega_t, 0.0) / omega_p
        r_last = float(self._r[-1])  # type: ignore[attr-defined]
        if i_h <= r_last:
            m_p = (n_p / self.capacity(i_h)) ** 2
        else:
            k_last = float(self._k[-1])  # type: ignore[attr-defined]
            m_p = (n_p / k_last) ** 2 * (1.0 - i_h) / (1.0 - r_last)
        return m_p, self.k_h(i_h) * m_p, i_h


# -- resistances -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Resistances:
    """Coefficients of R_pr, R_s, R_α, R_a (Fig. 10). All >= 0; ``enabled=False`` = all off."""

    propulsion_coefficient: float = 0.0
    propulsion_speed_coefficient_s_m: float = 0.0
    rolling_coefficient: float = 0.0
    grade_percent: float = 0.0
    air_density_kg_m3: float = 1.225
    drag_area_m2: float = 0.0
    gravity_m_s2: float = 9.80665
    enabled: bool = True

    def __post_init__(self) -> None:
        for name in ('propulsion_coefficient', 'propulsion_speed_coefficient_s_m',
                     'rolling_coefficient', 'grade_percent', 'air_density_kg_m3',
                     'drag_area_m2'):
            x = getattr(self, name)
            if not (math.isfinite(x) and x >= 0):
                raise ConfigError(f"parameter 'resistance.{name}' = {x!r} is outside the "
                                  'allowed range [0, inf)')

    def components(self, mass_kg: float, v: float) -> dict[str, float]:
        """R_pr, R_s, R_α, R_a (N) at speed ``v`` (m/s, >= 0)."""
        if not self.enabled:
            return {'propulsion': 0.0, 'rolling': 0.0, 'grade': 0.0, 'air': 0.0}
        alpha = math.atan(self.grade_percent / 100.0)
        w = mass_kg * self.gravity_m_s2
        v = max(v, 0.0)
        return {'propulsion': w * (self.propulsion_coefficient
                                   + self.propulsion_speed_coefficient_s_m * v),
                'rolling': w * self.rolling_coefficient * math.cos(alpha),
                'grade': w * math.sin(alpha),
                'air': 0.5 * self.air_density_kg_m3 * self.drag_area_m2 * v * v}

    def total(self, mass_kg: float, v: float) -> float:
        """R_prsaα (N)."""
        return sum(self.components(mass_kg, v).values())


# -- gearbox ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class ShiftSchedule:
    """Gear sequence, upshift speeds and the clutches' hydraulics.

    ``gears``: the gears driven through, in order (the first is engaged at start);
    ``upshift_speeds_m_s``: one per upshift, strictly increasing, > 0; ``clutch_capacity_nm``:
    torque capacity of a gear clutch at supply pressure (at the turbine); ``lockup_speed_ratio``
    (0 = no lock-up) and ``lockup_capacity_nm``: the lock-up clutch, gear IV only.
    """

    gears: tuple[str, ...]
    upshift_speeds_m_s: tuple[float, ...]
    curve: PressureCurve
    release_threshold_pa: float
    clutch_capacity_nm: float
    lockup_speed_ratio: float = 0.0
    lockup_capacity_nm: float = 0.0

    def __post_init__(self) -> None:
        if not self.gears:
            raise ConfigError("parameter 'shift.gears' is empty; name at least one of "
                              + ', '.join(DRIVING_GEARS))
        for g in self.gears:
            if g not in DRIVING_GEARS:
                raise ConfigError(f"parameter 'shift.gears' names unknown gear {g!r}; allowed: "
                                  + ', '.join(DRIVING_GEARS))
        if len(set(self.gears)) != len(self.gears):
            raise ConfigError(f"parameter 'shift.gears' = {list(self.gears)!r} repeats a gear")
        if len(self.upshift_speeds_m_s) != len(self.gears) - 1:
            raise ConfigError(f"parameter 'shift.upshift_speeds_m_s' needs {len(self.gears) - 1} "
                              f'values (one per upshift of {list(self.gears)!r}), got '
                              f'{len(self.upshift_speeds_m_s)}')
        v = np.asarray(self.upshift_speeds_m_s, dtype=float)
        if v.size and (np.any(~np.isfinite(v)) or v[0] <= 0):
            raise ConfigError("parameter 'shift.upshift_speeds_m_s' must be finite and > 0")
        if v.size > 1:
            _strictly_increasing('shift.upshift_speeds_m_s', v, 'm/s')
        if not 0 < self.release_threshold_pa < self.curve.supply_pa:
            raise ConfigError(f"parameter 'shift.release_threshold_pa' = "
                              f'{self.release_threshold_pa!r} must be in (0, supply pressure)')
        if not (math.isfinite(self.clutch_capacity_nm) and self.clutch_capacity_nm > 0):
            raise ConfigError(f"parameter 'shift.clutch_capacity_nm' = "
                              f'{self.clutch_capacity_nm!r} must be > 0')
        if not 0 <= self.lockup_speed_ratio < 1:
            raise ConfigError(f"parameter 'lockup.speed_ratio' = {self.lockup_speed_ratio!r} "
                              'must be in [0, 1) (0 = no lock-up)')
        if self.lockup_speed_ratio > 0 and not self.lockup_capacity_nm > 0:
            raise ConfigError("parameter 'lockup.capacity_nm' must be > 0 when "
                              'lockup.speed_ratio > 0')


@dataclass(frozen=True)
class RotatingMasses:
    """I_pr (at the sprocket), I_EP (at the pump), I_TR per gear (at the sprocket, Section 5.1),
    I_T (turbine side, at the turbine), kg·m²."""

    i_pr_kg_m2: float
    i_ep_kg_m2: float
    i_tr_kg_m2: Mapping[str, float]
    i_turbine_kg_m2: float

    def __post_init__(self) -> None:
        for name, x in (('I_pr', self.i_pr_kg_m2), ('I_EP', self.i_ep_kg_m2),
                        ('I_T', self.i_turbine_kg_m2)):
            if not (math.isfinite(x) and x > 0):
                raise ConfigError(f'{name} = {x!r} kg·m² is invalid; allowed (0, inf)')
        for g, x in self.i_tr_kg_m2.items():
            if not (math.isfinite(x) and x > 0):
                raise ConfigError(f'I_TR[{g}] = {x!r} kg·m² is invalid; allowed (0, inf)')
        object.__setattr__(self, 'i_tr_kg_m2', dict(self.i_tr_kg_m2))


@dataclass(frozen=True)
class VehicleModel:
    """Everything the simulation needs; checked together at construction."""

    vehicle: VehicleConfig
    engine: EngineMap
    converter: ConverterMap
    resistances: Resistances
    schedule: ShiftSchedule
    masses: RotatingMasses
    idle_speed_rpm: float = 700.0

    def __post_init__(self) -> None:
        train = self.vehicle.train
        for g in self.schedule.gears:
            if g not in train.gearbox:
                raise ConfigError(f"parameter 'shift.gears' names gear {g!r}, which the vehicle "
                                  f'config does not have ({train.missing.get(g, "")})')
            if g not in self.masses.i_tr_kg_m2:
                raise ConfigError(f'no I_TR for gear {g} (inertias.i_tr.{g}_kg_m2)')
            out = self.downstream_inertia(g)
            if out <= 0:
                raise ConfigError(
                    f'I_TR[{g}] = {self.masses.i_tr_kg_m2[g]:g} kg·m² is smaller than the '
                    f'turbine side reduced to the sprocket (i_cd² η_cd I_T = '
                    f'{self.masses.i_tr_kg_m2[g] - out:g} kg·m²); lower inertias.turbine_kg_m2')
        if not (math.isfinite(self.idle_speed_rpm) and self.idle_speed_rpm > 0):
            raise ConfigError(f"parameter 'engine.idle_speed_rpm' = {self.idle_speed_rpm!r} "
                              'must be > 0')

    def downstream_inertia(self, gear: str) -> float:
        """I_TR,i − i_cd² η_cd I_T: the gear-train inertia behind the clutch, at the sprocket."""
        tr = self.vehicle.train
        return (self.masses.i_tr_kg_m2[gear]
                - tr.i_cd(gear) ** 2 * tr.eta_cd(gear) * self.masses.i_turbine_kg_m2)

    def vehicle_inertial_mass(self, gear: str) -> float:
        """M_o (kg): M_a + m_s + (I_pr + downstream I_TR) / r²."""
        v = self.vehicle
        return (v.mass_kg + v.track_mass_kg
                + (self.masses.i_pr_kg_m2 + self.downstream_inertia(gear))
                / v.sprocket_radius_m ** 2)


# -- simulation ------------------------------------------------------------------------------
@dataclass(frozen=True)
class VehicleSample:
    """Published signals at one instant (SI; speeds of shafts also in rpm)."""

    t_s: float
    speed_m_s: float
    acceleration_m_s2: float
    distance_m: float
    pump_speed_rpm: float
    turbine_speed_rpm: float
    engine_torque_nm: float
    speed_ratio: float
    transformation_ratio: float
    gear: str                 # engaged gear, 'N' between release and the on-going clutch sticking
    shifting: bool            # gear shift or lock-up engagement in progress
    locked: bool              # lock-up clutch stuck (mechanical operation)
    traction_force_n: float   # F_t of Eq. 15
    resistance_n: float       # R_prsaα
    throttle: float
    pump_accel_rad_s2: float
    turbine_accel_rad_s2: float


# state vector indices
_WP, _WT, _V, _X, _EENG, _ERED, _ECONV, _ELU, _ECL, _EGEAR, _ERES = range(11)
ENERGY_TERMS = ('reducer', 'converter', 'lockup_slip', 'clutch_slip', 'gear', 'resistance')


class LockupState(StrEnum):
    """State of the converter's lock-up clutch."""

    OFF = 'off'        # open: the converter alone
    SLIP = 'slip'      # filling or slipping: transmits its (pressure-dependent) capacity
    STUCK = 'stuck'    # locked: pump and turbine turn together


class _Event(Protocol):
    """An event function of solve_ivp: the attributes it reads, and the tag naming the event."""

    terminal: bool
    direction: float
    tag: str

    def __call__(self, t: float, y: np.ndarray) -> float: ...


class VehicleSimulator:
    """Hybrid simulation of the starting process; advance it with :meth:`advance`.

    Starts at rest, engine idling at ``idle_speed_rpm``, first gear of the schedule engaged.
    """

    def __init__(self, model: VehicleModel, t0_s: float = 0.0) -> None:
        self.model = model
        self.t = float(t0_s)
        w0 = model.idle_speed_rpm / RPM / model.vehicle.train.reducer.ratio
        self.y = np.zeros(11)
        self.y[_WP] = w0
        self.gear_index = 0
        self.kin_gear = model.schedule.gears[0]      # gear of the active clutch
        self.engaged = self.kin_gear                 # reported gear
        self.gear_stuck = True
        self.gear_sign = 1.0
        self.clutch: ClutchFill | None = None        # None = steady at supply pressure
        self.shifting = False
        self.release_t: float | None = None
        self.lu_state = LockupState.OFF
        self.lu_fill: ClutchFill | None = None
        self.lu_sign = 1.0
        self.at_rest = True
        self.throttle = 0.0
        self.shift_mass_energy_j = 0.0   # ½ ΔM_o v² booked when the downstream mass changes
        self.snap_energy_j = 0.0         # KE removed when a stuck clutch snaps speeds together
        self.shift_log: list[tuple[float, str, str]] = []   # (t, event, gear)
        self.events = 0

    # -- capacities --------------------------------------------------------------------------
    def _clutch_capacity(self, t: float) -> float:
        sch = self.model.schedule
        if self.clutch is None:
            return sch.clutch_capacity_nm
        return sch.clutch_capacity_nm * self.clutch.pressure_pa(t) / sch.curve.supply_pa

    def _lockup_capacity(self, t: float) -> float:
        sch = self.model.schedule
        if self.lu_state is LockupState.STUCK and self.lu_fill is None:
            return sch.lockup_capacity_nm
        if self.lu_fill is None:
            return 0.0
        return sch.lockup_capacity_nm * self.lu_fill.pressure_pa(t) / sch.curve.supply_pa

    # -- right-hand side ---------------------------------------------------------------------
    def _terms(self, t: float, y: np.ndarray) -> dict[str, float]:
        m = self.model
        tr = m.vehicle.train
        wp, wt, v = float(y[_WP]), float(y[_WT]), float(y[_V])
        i_r, eta_r = tr.reducer.ratio, tr.reducer.efficiency
        n_e = wp * i_r * RPM
        m_e = m.engine.torque(n_e, self.throttle)
        m_ep = i_r * eta_r * m_e
        m_p, m_t, i_h = m.converter.torques(wp, wt)
        g = self.kin_gear
        k = tr.i_cd(g) / m.vehicle.sprocket_radius_m
        eta = tr.eta_cd(g)
        mo = m.vehicle_inertial_mass(g)
        ip, it = m.masses.i_ep_kg_m2, m.masses.i_turbine_kg_m2
        r_mov = m.resistances.total(m.vehicle.mass_kg, v)
        a_ = m_ep - m_p
        lu_stuck = self.lu_state is LockupState.STUCK
        lu_f = 0.0 if lu_stuck else self.lu_sign * self._lockup_capacity(t)
        if self.lu_state is LockupState.OFF:
            lu_f = 0.0
        cap = self._clutch_capacity(t)
        cl_f = self.gear_sign * cap
        # drive force at the track if the vehicle stayed at rest (v̇ = 0)
        if self.gear_stuck:
            drive0 = ((a_ + m_t) if lu_stuck else (m_t + lu_f)) * k * eta
        else:
            drive0 = cl_f * k * eta
        rest = self.at_rest
        res = min(drive0, r_mov) if rest else r_mov
        if self.gear_stuck and lu_stuck:
            vd = 0.0 if rest else ((a_ + m_t) * k * eta - res) / (mo + (ip + it) * k * k * eta)
            wpd = wtd = k * vd
            lu = a_ - ip * wpd
            cl = a_ + m_t - (ip + it) * k * vd
        elif self.gear_stuck:
            wpd = (a_ - lu_f) / ip
            vd = 0.0 if rest else ((m_t + lu_f) * k * eta - res) / (mo + it * k * k * eta)
            wtd = k * vd
            lu = lu_f
            cl = m_t + lu_f - it * k * vd
        elif lu_stuck:
            cl = cl_f
            wpd = wtd = (a_ + m_t - cl) / (ip + it)
            lu = a_ - ip * wpd
            vd = 0.0 if rest else (cl * k * eta - res) / mo
        else:
            cl, lu = cl_f, lu_f
            wpd = (a_ - lu) / ip
            wtd = (m_t + lu - cl) / it
            vd = 0.0 if rest else (cl * k * eta - res) / mo
        kh = 1.0 if lu_stuck else m.converter.k_h(i_h)
        f_t = m_e * i_r * eta_r * kh * tr.i_cd(g) * eta / m.vehicle.sprocket_radius_m
        return {'wpd': wpd, 'wtd': wtd, 'vd': vd, 'cl': cl, 'lu': lu, 'cap': cap,
                'm_e': m_e, 'm_ep': m_ep, 'm_p': m_p, 'm_t': m_t, 'i_h': i_h, 'k': k,
                'eta': eta, 'res': res if not rest else r_mov, 'res_eff': res,
                'drive0': drive0, 'r_mov': r_mov, 'f_t': f_t, 'kh': kh, 'n_e': n_e,
                'lu_cap': self._lockup_capacity(t)}

    def _rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        d = self._terms(t, y)
        tr = self.model.vehicle.train
        wp, wt, v = y[_WP], y[_WT], y[_V]
        out = np.zeros(11)
        out[_WP], out[_WT], out[_V], out[_X] = d['wpd'], d['wtd'], d['vd'], v
        w_in = d['k'] * v            # gearbox input speed behind the clutch
        out[_EENG] = d['m_e'] * wp * tr.reducer.ratio
        out[_ERED] = d['m_e'] * wp * tr.reducer.ratio - d['m_ep'] * wp
        out[_ECONV] = d['m_p'] * wp - d['m_t'] * wt
        out[_ELU] = d['lu'] * (wp - wt)
        out[_ECL] = d['cl'] * (wt - w_in)
        out[_EGEAR] = d['cl'] * w_in * (1.0 - d['eta'])
        out[_ERES] = d['res_eff'] * v
        return out

    # -- events ------------------------------------------------------------------------------
    def _events(self) -> list[_Event]:
        evs = []
        sch = self.model.schedule

        def ev(fn, direction: float, tag: str):  # type: ignore[no-untyped-def]
            fn.terminal = True
            fn.direction = direction
            fn.tag = tag
            evs.append(fn)

        if self.gear_stuck:
            ev(lambda t, y: abs(self._terms(t, y)['cl']) - self._clutch_capacity(t), 1.0,
               'gear_breakaway')
        else:
            ev(lambda t, y: y[_WT] - self._terms(t, y)['k'] * y[_V], -self.gear_sign,
               'gear_stick')
        if self.lu_state is LockupState.STUCK:
            ev(lambda t, y: abs(self._terms(t, y)['lu']) - self._lockup_capacity(t), 1.0,
               'lockup_breakaway')
        elif self.lu_state is LockupState.SLIP:
            ev(lambda t, y: y[_WP] - y[_WT], -self.lu_sign, 'lockup_stick')
        elif (sch.lockup_speed_ratio > 0 and self.kin_gear == LOCKED_GEAR and self.gear_stuck
              and not self.shifting):
            ev(lambda t, y: y[_WT] / max(y[_WP], _TINY) - sch.lockup_speed_ratio, 1.0,
               'lockup_start')
        if self.at_rest:
            ev(lambda t, y: self._terms(t, y)['drive0'] - self._terms(t, y)['r_mov'], 1.0,
               'start_moving')
        else:
            ev(lambda t, y: y[_V], -1.0, 'stop')
        if self.release_t is not None:
            rel = self.release_t
            ev(lambda t, y: t - rel, 1.0, 'release')
        elif not self.shifting and self.gear_index < len(sch.gears) - 1:
            v_up = sch.upshift_speeds_m_s[self.gear_index]
            ev(lambda t, y: y[_V] - v_up, 1.0, 'upshift')
        return evs

    def _handle(self, tag: str, t: float) -> None:
        sch = self.model.schedule
        y = self.y
        if tag == 'gear_breakaway':
            d = self._terms(t, y)
            self.gear_stuck = False
            self.gear_sign = 1.0 if d['cl'] >= 0 else -1.0
        elif tag == 'gear_stick':
            self._try_stick_gear(t)
        elif tag == 'lockup_breakaway':
            d = self._terms(t, y)
            self.lu_state = LockupState.SLIP
            self.lu_sign = 1.0 if d['lu'] >= 0 else -1.0
            self.lu_fill = self.lu_fill or ClutchFill(sch.curve, sch.curve.supply_pa, True, t)
        elif tag == 'lockup_stick':
            self._try_stick_lockup(t)
        elif tag == 'lockup_start':
            self.lu_state = LockupState.SLIP
            self.lu_sign = 1.0 if y[_WP] >= y[_WT] else -1.0
            self.lu_fill = ClutchFill(sch.curve, 0.0, True, t)
            self.shifting = True
            self.shift_log.append((t, 'lockup_fill', self.kin_gear))
        elif tag == 'start_moving':
            self.at_rest = False
            self.shift_log.append((t, 'start_moving', self.engaged))
        elif tag == 'stop':
            self.y[_V] = 0.0
            self.at_rest = True
            if self.gear_stuck:
                self.y[_WT] = 0.0
        elif tag == 'upshift':
            p = self._clutch_pressure(t)
            self.clutch = ClutchFill(sch.curve, p, False, t)
            self.release_t = self.clutch.crossing_time_s(sch.release_threshold_pa)
            if not self.release_t > t:
                self.release_t = t + 1e-6
            self.shifting = True
            self.shift_log.append((t, 'shift_command', sch.gears[self.gear_index + 1]))
        elif tag == 'release':
            old = self.kin_gear
            self.gear_index += 1
            new = sch.gears[self.gear_index]
            m = self.model
            dm = m.vehicle_inertial_mass(old) - m.vehicle_inertial_mass(new)
            self.shift_mass_energy_j += 0.5 * dm * y[_V] ** 2
            self.kin_gear = new
            self.engaged = 'N'
            self.clutch = ClutchFill(sch.curve, 0.0, True, t)
            self.release_t = None
            self.gear_stuck = False
            k = m.vehicle.train.i_cd(new) / m.vehicle.sprocket_radius_m
            self.gear_sign = 1.0 if y[_WT] >= k * y[_V] else -1.0
            self.shift_log.append((t, 'released', old))

    def _resolve_modes(self, t: float) -> None:
        """Apply every transition already due at ``t`` (an event function that starts past its
        zero is never seen crossing it)."""
        sch = self.model.schedule
        for _ in range(20):
            d = self._terms(t, self.y)
            if self.at_rest and d['drive0'] > d['r_mov']:
                self._handle('start_moving', t)
            elif not self.at_rest and self.y[_V] <= 0 and d['vd'] < 0:
                self._handle('stop', t)
            elif self.gear_stuck and abs(d['cl']) > d['cap']:
                self._handle('gear_breakaway', t)
            elif self.lu_state is LockupState.STUCK and abs(d['lu']) > d['lu_cap']:
                self._handle('lockup_breakaway', t)
            elif (self.release_t is None and not self.shifting
                  and self.gear_index < len(sch.gears) - 1
                  and self.y[_V] >= sch.upshift_speeds_m_s[self.gear_index]):
                self._handle('upshift', t)
            elif (self.lu_state is LockupState.OFF and sch.lockup_speed_ratio > 0
                  and not self.shifting and self.kin_gear == LOCKED_GEAR and self.gear_stuck
                  and d['i_h'] >= sch.lockup_speed_ratio):
                self._handle('lockup_start', t)
            else:
                return

    def _clutch_pressure(self, t: float) -> float:
        return (self.model.schedule.curve.supply_pa if self.clutch is None
                else self.clutch.pressure_pa(t))

    def _try_stick_gear(self, t: float) -> None:
        k = self._terms(t, self.y)['k']
        ws = k * self.y[_V]
        it = self.model.masses.i_turbine_kg_m2
        self.snap_energy_j += 0.5 * it * (self.y[_WT] ** 2 - ws ** 2)
        self.y[_WT] = ws
        self.gear_stuck = True
        d = self._terms(t, self.y)
        if abs(d['cl']) > d['cap']:
            self.gear_stuck = False
            self.gear_sign = 1.0 if d['cl'] >= 0 else -1.0
            return
        if self.engaged != self.kin_gear:
            self.engaged = self.kin_gear
            self.shifting = self.lu_state is LockupState.SLIP
            self.shift_log.append((t, 'engaged', self.kin_gear))

    def _try_stick_lockup(self, t: float) -> None:
        ip, it = self.model.masses.i_ep_kg_m2, self.model.masses.i_turbine_kg_m2
        wp, wt = self.y[_WP], self.y[_WT]
        if self.gear_stuck:
            w = wt
        else:
            w = (ip * wp + it * wt) / (ip + it)
        self.snap_energy_j += 0.5 * (ip * wp ** 2 + it * wt ** 2 - (ip + it) * w ** 2)
        self.y[_WP] = self.y[_WT] = w
        self.lu_state = LockupState.STUCK
        d = self._terms(t, self.y)
        if abs(d['lu']) > d['lu_cap']:
            self.lu_state = LockupState.SLIP
            self.lu_sign = 1.0 if d['lu'] >= 0 else -1.0
            return
        self.shifting = self.engaged != self.kin_gear
        self.shift_log.append((t, 'locked', self.kin_gear))

    # -- public ------------------------------------------------------------------------------
    def advance(self, t_end: float, throttle: float,
                sample_times: Sequence[float] | np.ndarray = ()) -> list[VehicleSample]:
        """Integrate to ``t_end`` with the pedal at ``throttle``; return samples at
        ``sample_times`` (within (self.t, t_end], increasing)."""
        self.throttle = check_throttle(throttle)
        times = np.asarray(sample_times, dtype=float)
        out: list[VehicleSample] = []
        ti = 0
        while ti < times.size and times[ti] <= self.t:
            ti += 1
        scale = np.array([10.0, 10.0, 1.0, 10.0] + [1e6] * 7)
        atol = np.maximum(scale * RTOL, 1e-9)
        atol[_EENG:] = ATOL_ENERGY_J
        # imported here: a node that never drives starts faster
        from scipy.integrate import solve_ivp
        while self.t < t_end:
            self._resolve_modes(self.t)
            evs = self._events()
            sol = solve_ivp(self._rhs, (self.t, t_end), self.y, method='DOP853', rtol=RTOL,
                            atol=atol, events=evs, dense_output=True)
            if sol.status == -1:
                raise RuntimeError(f'vehicle integration failed at t = {self.t:g} s: '
                                   f'{sol.message}')
            t_stop = float(sol.t[-1])
            hit = None
            if sol.status == 1:
                for e, te in zip(evs, sol.t_events):
                    if te.size:
                        hit = e.tag
                        t_stop = float(te[0])
                        break
            while ti < times.size and times[ti] <= t_stop:
                out.append(self._sample(float(times[ti]), sol.sol(times[ti])))
                ti += 1
            self.y = np.array(sol.sol(t_stop)) if hit else np.array(sol.y[:, -1])
            if self.at_rest:
                self.y[_V] = 0.0
            self.t = t_stop
            if hit is not None:
                self.events += 1
                if self.events > _MAX_EVENTS:
                    raise RuntimeError('vehicle simulation: too many mode changes (chattering)')
                self._handle(hit, t_stop)
        self.t = float(t_end)
        return out

    def _sample(self, t: float, y: np.ndarray) -> VehicleSample:
        d = self._terms(t, y)
        return VehicleSample(
            t, float(y[_V]), d['vd'], float(y[_X]), float(y[_WP] * RPM),
            float(y[_WT] * RPM), d['m_e'], d['i_h'], d['kh'], self.engaged, self.shifting,
            self.lu_state is LockupState.STUCK, d['f_t'],
            d['r_mov'] if not self.at_rest else d['r_mov'], self.throttle, d['wpd'], d['wtd'])

    def sample(self) -> VehicleSample:
        """The signals now."""
        return self._sample(self.t, self.y)

    def kinetic_energy_j(self, y: np.ndarray | None = None) -> float:
        """½ I_EP ω_p² + ½ I_T ω_t² + ½ M_o v² (M_o of the active gear)."""
        y = self.y if y is None else y
        m = self.model
        return cast(float, 0.5 * (m.masses.i_ep_kg_m2 * y[_WP] ** 2
                                  + m.masses.i_turbine_kg_m2 * y[_WT] ** 2
                                  + m.vehicle_inertial_mass(self.kin_gear) * y[_V] ** 2))

    def energy(self) -> dict[str, float]:
        """Engine work, kinetic energy and every loss so far (J)."""
        y = self.y
        terms = dict(zip(ENERGY_TERMS, (float(y[i]) for i in range(_ERED, _ERES + 1))))
        terms['clutch_snap'] = self.snap_energy_j
        terms['shift_mass_change'] = self.shift_mass_energy_j
        return {'engine_work': float(y[_EENG]), 'kinetic': self.kinetic_energy_j(), **terms}
