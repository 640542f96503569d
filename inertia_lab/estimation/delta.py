"""The coefficient of inertia masses δ of a tracked vehicle (Alexa et al. 2020, Section 3,
Eq. 9-14, and Section 5, Eq. 16 and Eq. 37). Pure: no rclpy.

Symbols and units (SI unless stated): M_a vehicle mass (kg), m_s mass of the tracks (kg, both
tracks), r_rm sprocket radius (m); gear train, from the engine to the sprocket: reducer
(i_R, η_R), torque converter (pump -> turbine), gearbox (i_cv, η_cv per gear), intermediate
mechanism (i_mi, η_mi), final drive (i_dl, η_dl); i_cd = i_cv i_mi i_dl and
η_cd = η_cv η_mi η_dl from the turbine to the sprocket (Eq. 1); i_t = i_R i_cd and
η_t = η_R η_cd from the engine to the sprocket (Eq. 2). A ratio is ω_in / ω_out.

Inertias (kg·m²): I_pr the running gear reduced to the sprocket (Eq. 26, pendulum), I_EP the
engine side reduced to the converter pump (Eq. 27, pendulum; Eq. 1 defines it as
I_b4 i_R² η_R), I_TR per gear the parts between the turbine and the sprocket. The
gravitational method measures I_TR *at the sprocket* (Section 5.1), which is why Eq. 37 - the
experimental form of Eq. 16 used here for measured inertias - divides (I_TR_exp)_i by
M_a r_rm² directly, while Eq. 10/11 (theory) multiply a turbine-side I_TR by i_cd² η_cd first.
The two agree when I_TR_sprocket = i_cd² η_cd I_TR_turbine (tested).

Converter: K_h(n_t) transformation ratio (turbine torque / pump torque, -), n_p(n_t) pump
speed (rpm) against turbine speed n_t (rpm), tabulated; Eq. 12 interpolates both with cubic
splines (the paper's Mathcad ``cspline``; here scipy's CubicSpline with not-a-knot ends, which
reproduces any cubic - hence any quadratic n_p(n_t) - exactly) and uses dn_ps/dn_t for
dω_p/dω_t (the same ratio in rpm or rad/s).

Locked converter (mechanical operation in gear IV, Eq. 9 / second line of Eq. 37): pump and
turbine turn together, so the whole chain from the engine to the sprocket is one rigid
reduction with i_t, η_t. Reading used here: (I_t)_IVm is the equivalent inertia *at the
engine shaft* (where i_t starts), I_EP / (i_R² η_R) + (I_TR)_IV / (i_t² η_t), so that
i_t² η_t (I_t)_IVm = (I_TR)_IV + i_cd² η_cd I_EP: Eq. 37's first line with K_h dω_p/dω_t = 1.

Gear N has no δ: the vehicle does not drive in neutral.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from inertia_lab.errors import ConfigError
from inertia_lab.vehicle_data import (DRIVING_GEARS, LOCKED_GEAR, MIN_TABLE_POINTS,
                                      ConverterCharacteristic, DeltaUnavailable, GearTrain, Stage,
                                      VehicleConfig, checked_inertia, finite)

__all__ = [
    'DRIVING_GEARS', 'LOCKED_GEAR', 'MIN_TABLE_POINTS', 'ConverterCharacteristic',
    'DeltaUnavailable', 'GearDelta', 'GearTrain', 'LockedDelta', 'Stage', 'VehicleConfig',
    'delta_curve_speed', 'delta_curve_turbine', 'delta_gear', 'delta_locked', 'delta_of_speed',
    'delta_of_turbine_speed', 'eq9_delta_locked', 'eq10_delta', 'eq13_turbine_speed',
    'eq13_vehicle_speed', 'eq14_delta', 'eq37_delta', 'locked_chain_inertia',
]


# -- the equations, each once ----------------------------------------------------------------
def eq10_delta(mass_kg: float, track_mass_kg: float, sprocket_radius_m: float,
               i_pr_kg_m2: float, i_cd: float, eta_cd: float, i_tr_turbine_kg_m2: float,
               i_ep_kg_m2: float, k_h: float | np.ndarray,
               dwp_dwt: float | np.ndarray) -> float | np.ndarray:
    """Eq. 10 (= Eq. 11 and the first line of Eq. 16), hydromechanical operation (-):

    δ_i = 1 + m_s/M_a + I_pr/(M_a r_rm²)
          + (i_cd² η_cd)_i / (M_a r_rm²) · [(I_TR)_i + I_EP K_h dω_p/dω_t],

    with (I_TR)_i reduced to the *turbine* (Eq. 1). dω_p/dω_t = dn_p/dn_t (Eq. 11).
    """
    m_r2 = mass_kg * sprocket_radius_m ** 2
    return (1.0 + track_mass_kg / mass_kg + i_pr_kg_m2 / m_r2
            + i_cd ** 2 * eta_cd / m_r2 * (i_tr_turbine_kg_m2 + i_ep_kg_m2 * k_h * dwp_dwt))


def eq37_delta(mass_kg: float, track_mass_kg: float, sprocket_radius_m: float,
               i_pr_kg_m2: float, i_tr_sprocket_kg_m2: float, i_cd: float, eta_cd: float,
               i_ep_kg_m2: float, k_h: float | np.ndarray,
               dnp_dnt: float | np.ndarray) -> float | np.ndarray:
    """Eq. 37, first line (Eq. 16 with the measured inertias), hydromechanical (-):

    δ_i = 1 + m_s/M_a + I_pr_exp/(M_a r_rm²) + (I_TR_exp)_i/(M_a r_rm²)
          + (i_cd² η_cd)_i/(M_a r_rm²) · I_EP_exp K_h dω_p/dω_t,

    with (I_TR_exp)_i the gravitational method's inertia at the *sprocket*.
    """
    m_r2 = mass_kg * sprocket_radius_m ** 2
    return (1.0 + track_mass_kg / mass_kg + i_pr_kg_m2 / m_r2 + i_tr_sprocket_kg_m2 / m_r2
            + i_cd ** 2 * eta_cd / m_r2 * i_ep_kg_m2 * k_h * dnp_dnt)


def eq9_delta_locked(mass_kg: float, track_mass_kg: float, sprocket_radius_m: float,
                     i_pr_kg_m2: float, i_t: float, eta_t: float,
                     i_t_ivm_kg_m2: float) -> float:
    """Eq. 9 (= second line of Eq. 16 and of Eq. 37), converter locked in gear IV (-):

    δ_IVm = 1 + m_s/M_a + I_pr/(M_a r_rm²) + (i_t²)_IV (η_t)_IV / (M_a r_rm²) · (I_t)_IVm.
    """
    m_r2 = mass_kg * sprocket_radius_m ** 2
    return 1.0 + track_mass_kg / mass_kg + i_pr_kg_m2 / m_r2 + i_t ** 2 * eta_t / m_r2 * \
        i_t_ivm_kg_m2


def locked_chain_inertia(i_tr_sprocket_kg_m2: float, i_ep_kg_m2: float, train: GearTrain,
                         gear: str = LOCKED_GEAR) -> float:
    """(I_t)_IVm (kg·m²) at the engine shaft with the converter locked (this module's reading
    of Eq. 2/9): I_EP/(i_R² η_R) + (I_TR)_IV/((i_t²)_IV (η_t)_IV), I_EP at the pump,
    (I_TR)_IV measured at the sprocket."""
    r = train.reducer
    return (i_ep_kg_m2 / (r.ratio ** 2 * r.efficiency)
            + i_tr_sprocket_kg_m2 / (train.i_t(gear) ** 2 * train.eta_t(gear)))


def eq13_vehicle_speed(n_t_rpm: float | np.ndarray, sprocket_radius_m: float,
                       i_cd: float) -> float | np.ndarray:
    """Eq. 13: v_i = π n_t r_rm / (30 (i_cd)_i) (m/s), n_t in rpm."""
    return math.pi * np.asarray(n_t_rpm, dtype=float) * sprocket_radius_m / (30.0 * i_cd)


def eq13_turbine_speed(v_m_s: float | np.ndarray, sprocket_radius_m: float,
                       i_cd: float) -> float | np.ndarray:
    """Eq. 13 inverted: n_t = 30 (i_cd)_i v / (π r_rm) (rpm), v in m/s."""
    return 30.0 * i_cd * np.asarray(v_m_s, dtype=float) / (math.pi * sprocket_radius_m)


def eq14_delta(mass_kg: float, track_mass_kg: float, sprocket_radius_m: float,
               i_pr_kg_m2: float, i_tr_sprocket_kg_m2: float, i_cd: float, eta_cd: float,
               i_ep_kg_m2: float, k_hs_v: float | np.ndarray,
               dnps_dv: float | np.ndarray) -> float | np.ndarray:
    """Eq. 14, δ against vehicle speed (-), v in m/s:

    [δ(v)]_i = ... + (i_cd² η_cd)_i/(M_a r_rm²) · I_EP K_hs(v) · 1/(30 (i_cd)_i/(π r_rm))
               · dn_ps(v)/dv,

    i.e. dn_p/dn_t = (dv/dn_t) dn_ps/dv by Eq. 13. (The paper's 3.6 in that factor is for v
    in km/h.) The I_TR term is written at the sprocket, as in Eq. 37.
    """
    dv_dnt = math.pi * sprocket_radius_m / (30.0 * i_cd)
    return eq37_delta(mass_kg, track_mass_kg, sprocket_radius_m, i_pr_kg_m2,
                      i_tr_sprocket_kg_m2, i_cd, eta_cd, i_ep_kg_m2, k_hs_v, dv_dnt * dnps_dv)


# -- δ of a vehicle --------------------------------------------------------------------------
@dataclass(frozen=True)
class GearDelta:
    """δ of one gear at one operating point (Eq. 37, first line), with what went into it.

    ``terms``: the four additions to 1 (-): ``tracks`` m_s/M_a, ``running_gear``
    I_pr/(M_a r²), ``transmission`` I_TR/(M_a r²), ``engine_pump`` the I_EP term.
    """

    gear: str
    delta: float
    n_t_rpm: float
    n_p_rpm: float
    k_h: float
    dnp_dnt: float
    converter_efficiency: float
    v_m_s: float
    i_cd: float
    eta_cd: float
    i_tr_kg_m2: float
    i_pr_kg_m2: float
    i_ep_kg_m2: float
    terms: dict[str, float]


@dataclass(frozen=True)
class LockedDelta:
    """δ_IVm (Eq. 9), converter locked in gear IV, with (I_t)_IVm and the chain."""

    delta: float
    i_t_ivm_kg_m2: float
    i_t: float
    eta_t: float
    i_tr_kg_m2: float
    i_pr_kg_m2: float
    i_ep_kg_m2: float
    terms: dict[str, float]


def _check_inertias(i_pr: float, i_ep: float, i_tr: float) -> None:
    checked_inertia('I_pr', i_pr)
    checked_inertia('I_EP', i_ep)
    if not (finite(i_tr) and i_tr > 0):
        raise ConfigError(f'I_TR = {i_tr!r} kg·m² is invalid; allowed: (0, inf)')


def delta_gear(vehicle: VehicleConfig, gear: str, i_pr_kg_m2: float, i_ep_kg_m2: float,
               i_tr_kg_m2: float, n_t_rpm: float) -> GearDelta:
    """δ of ``gear`` in hydromechanical operation at turbine speed ``n_t_rpm`` (Eq. 37, first
    line; K_h and dn_p/dn_t from the Eq. 12 splines). ``i_tr_kg_m2`` at the sprocket.

    Raises:
        DeltaUnavailable: gear N, a gear missing from the config, no converter.
        ConfigError: an inertia < 0 (I_TR <= 0), n_t outside the table.
    """
    train = vehicle.train
    i_cd, eta_cd = train.i_cd(gear), train.eta_cd(gear)
    conv = vehicle.characteristic()
    _check_inertias(i_pr_kg_m2, i_ep_kg_m2, i_tr_kg_m2)
    n_t = conv.check_in_range(n_t_rpm)
    k_h = float(conv.transformation_spline(n_t))
    slope = float(conv.pump_slope_spline(n_t))
    m, ms, r = vehicle.mass_kg, vehicle.track_mass_kg, vehicle.sprocket_radius_m
    delta = float(eq37_delta(m, ms, r, i_pr_kg_m2, i_tr_kg_m2, i_cd, eta_cd, i_ep_kg_m2, k_h,
                             slope))
    m_r2 = vehicle.reduced_mass_kg_m2
    terms = {'tracks': ms / m, 'running_gear': i_pr_kg_m2 / m_r2,
             'transmission': i_tr_kg_m2 / m_r2,
             'engine_pump': i_cd ** 2 * eta_cd / m_r2 * i_ep_kg_m2 * k_h * slope}
    return GearDelta(gear, delta, n_t, float(conv.pump_spline(n_t)), k_h, slope,
                     float(conv.efficiency(n_t)), float(eq13_vehicle_speed(n_t, r, i_cd)),
                     i_cd, eta_cd, float(i_tr_kg_m2), float(i_pr_kg_m2), float(i_ep_kg_m2),
                     terms)


def delta_locked(vehicle: VehicleConfig, i_pr_kg_m2: float, i_ep_kg_m2: float,
                 i_tr_iv_kg_m2: float) -> LockedDelta:
    """δ_IVm with the converter locked in gear IV (Eq. 9 / Eq. 37 second line), (I_t)_IVm by
    :func:`locked_chain_inertia`. Needs no converter characteristic.

    Raises:
        DeltaUnavailable: gear IV missing from the config.
        ConfigError: an inertia < 0 (I_TR <= 0).
    """
    train = vehicle.train
    i_t, eta_t = train.i_t(LOCKED_GEAR), train.eta_t(LOCKED_GEAR)
    _check_inertias(i_pr_kg_m2, i_ep_kg_m2, i_tr_iv_kg_m2)
    i_t_ivm = locked_chain_inertia(i_tr_iv_kg_m2, i_ep_kg_m2, train)
    m, ms, r = vehicle.mass_kg, vehicle.track_mass_kg, vehicle.sprocket_radius_m
    m_r2 = vehicle.reduced_mass_kg_m2
    terms = {'tracks': ms / m, 'running_gear': i_pr_kg_m2 / m_r2,
             'chain': i_t ** 2 * eta_t / m_r2 * i_t_ivm}
    return LockedDelta(eq9_delta_locked(m, ms, r, i_pr_kg_m2, i_t, eta_t, i_t_ivm), i_t_ivm,
                       i_t, eta_t, float(i_tr_iv_kg_m2), float(i_pr_kg_m2),
                       float(i_ep_kg_m2), terms)


def delta_of_turbine_speed(vehicle: VehicleConfig, gear: str, i_pr_kg_m2: float,
                           i_ep_kg_m2: float, i_tr_kg_m2: float,
                           n_t_rpm: Sequence[float] | np.ndarray) -> np.ndarray:
    """[δ(n_t)]_i (Eq. 12) at the turbine speeds ``n_t_rpm`` (rpm, within the table)."""
    train = vehicle.train
    i_cd, eta_cd = train.i_cd(gear), train.eta_cd(gear)
    conv = vehicle.characteristic()
    _check_inertias(i_pr_kg_m2, i_ep_kg_m2, i_tr_kg_m2)
    n_t = np.asarray(n_t_rpm, dtype=float)
    return np.asarray(eq37_delta(vehicle.mass_kg, vehicle.track_mass_kg,
                                 vehicle.sprocket_radius_m, i_pr_kg_m2, i_tr_kg_m2, i_cd,
                                 eta_cd, i_ep_kg_m2, conv.transformation_spline(n_t),
                                 conv.pump_slope_spline(n_t)), dtype=float)


def delta_of_speed(vehicle: VehicleConfig, gear: str, i_pr_kg_m2: float, i_ep_kg_m2: float,
                   i_tr_kg_m2: float, v_m_s: Sequence[float] | np.ndarray) -> np.ndarray:
    """[δ(v)]_i (Eq. 14) at vehicle speeds ``v_m_s`` (m/s): the table's n_t mapped to v by
    Eq. 13, cubic splines n_ps(v) and K_hs(v) on that abscissa, dn_ps/dv their derivative."""
    train = vehicle.train
    i_cd, eta_cd = train.i_cd(gear), train.eta_cd(gear)
    conv = vehicle.characteristic()
    _check_inertias(i_pr_kg_m2, i_ep_kg_m2, i_tr_kg_m2)
    r = vehicle.sprocket_radius_m
    v_k = eq13_vehicle_speed(np.asarray(conv.turbine_speed_rpm), r, i_cd)
    # imported here: a node that never computes δ(v) starts faster
    from scipy.interpolate import CubicSpline
    n_ps = CubicSpline(v_k, conv.pump_speed_rpm)
    k_hs = CubicSpline(v_k, conv.transformation_ratio)
    v = np.asarray(v_m_s, dtype=float)
    return np.asarray(eq14_delta(vehicle.mass_kg, vehicle.track_mass_kg, r, i_pr_kg_m2,
                                 i_tr_kg_m2, i_cd, eta_cd, i_ep_kg_m2, k_hs(v),
                                 n_ps.derivative()(v)), dtype=float)


def delta_curve_turbine(vehicle: VehicleConfig, gear: str, i_pr_kg_m2: float,
                        i_ep_kg_m2: float, i_tr_kg_m2: float,
                        samples: int = 101) -> tuple[np.ndarray, np.ndarray]:
    """(n_t in rpm, δ) on ``samples`` evenly spaced turbine speeds over the table (Eq. 12)."""
    lo, hi = vehicle.characteristic().turbine_range_rpm
    n_t = np.linspace(lo, hi, max(int(samples), 2))
    return n_t, delta_of_turbine_speed(vehicle, gear, i_pr_kg_m2, i_ep_kg_m2, i_tr_kg_m2, n_t)


def delta_curve_speed(vehicle: VehicleConfig, gear: str, i_pr_kg_m2: float,
                      i_ep_kg_m2: float, i_tr_kg_m2: float,
                      samples: int = 101) -> tuple[np.ndarray, np.ndarray]:
    """(v in m/s, δ) on ``samples`` evenly spaced vehicle speeds of ``gear`` over the table's
    turbine range mapped by Eq. 13 (Eq. 14)."""
    lo, hi = vehicle.characteristic().turbine_range_rpm
    i_cd = vehicle.train.i_cd(gear)
    r = vehicle.sprocket_radius_m
    v = np.linspace(float(eq13_vehicle_speed(lo, r, i_cd)), float(eq13_vehicle_speed(hi, r, i_cd)),
                    max(int(samples), 2))
    return v, delta_of_speed(vehicle, gear, i_pr_kg_m2, i_ep_kg_m2, i_tr_kg_m2, v)
