"""The gravitational rig's closed-form motion against invariants and exact solutions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.physics.rig import Drop, DropTrajectory, GearLoad, RigPhase

DROP = Drop(mass_kg=600.0, drum_radius_m=0.2689, fall_height_m=5.0)
LOADS = {'N': GearLoad(506.0, 420.0, 10.0), 'I': GearLoad(7841.0, 1200.0, 60.0),
         'IV': GearLoad(840.0, 450.0, 15.0)}


@pytest.mark.parametrize('gear', sorted(LOADS))
def test_energy_balance_over_the_fall_holds_to_rounding(gear: str) -> None:
    tr = DropTrajectory(DROP, LOADS[gear])
    j = LOADS[gear].inertia_kg_m2 + DROP.mass_kg * DROP.drum_radius_m ** 2
    kinetic = 0.5 * j * tr.landing_speed_rad_s ** 2
    potential = DROP.mass_kg * DROP.gravity_m_s2 * DROP.fall_height_m
    assert kinetic + tr.fall_friction_work_j() == pytest.approx(potential, rel=1e-12)


@pytest.mark.parametrize('gear', sorted(LOADS))
def test_friction_work_matches_a_numerical_integral(gear: str) -> None:
    tr = DropTrajectory(DROP, LOADS[gear])
    t = np.linspace(0.0, tr.landing_time_s, 200_001)
    _, omega, _ = tr.state(t)
    power = (LOADS[gear].coulomb_nm + LOADS[gear].viscous_nm_s * omega) * omega
    assert np.trapezoid(power, t) == pytest.approx(tr.fall_friction_work_j(), rel=1e-8)


def test_constant_friction_case_is_uniformly_accelerated() -> None:
    load = GearLoad(1000.0, 800.0, 0.0)
    tr = DropTrajectory(DROP, load)
    j = 1000.0 + 600.0 * 0.2689 ** 2
    eps1 = (DROP.drive_torque_nm - 800.0) / j
    t_land = math.sqrt(2 * (5.0 / 0.2689) / eps1)
    assert tr.landing_time_s == pytest.approx(t_land, rel=1e-12)
    assert tr.landing_speed_rad_s == pytest.approx(eps1 * t_land, rel=1e-12)
    assert tr.stop_duration_s == pytest.approx(eps1 * t_land / (800.0 / 1000.0), rel=1e-12)
    _, _, alpha = tr.state(np.array([1.0, tr.landing_time_s + 0.5]))
    assert alpha == pytest.approx([eps1, -0.8], rel=1e-12)


def test_landing_happens_when_the_weight_has_fallen_the_height() -> None:
    tr = DropTrajectory(DROP, LOADS['I'])
    theta, _, _ = tr.state(np.array([tr.landing_time_s - 1e-9]))
    assert theta[0] * DROP.drum_radius_m == pytest.approx(5.0, rel=1e-9)


def test_stop_time_is_where_the_speed_reaches_zero_and_motion_is_continuous() -> None:
    tr = DropTrajectory(DROP, LOADS['IV'])
    eps = 1e-7
    before = tr.state(np.array([tr.stop_time_s - eps, tr.landing_time_s - eps]))
    after = tr.state(np.array([tr.stop_time_s + eps, tr.landing_time_s + eps]))
    assert before[1][0] == pytest.approx(0.0, abs=1e-5)
    assert after[1][0] == 0.0
    # positions differ only by the motion during 2·eps (speed ≤ 7 rad/s)
    np.testing.assert_allclose(before[0], after[0], atol=2 * eps * 7.0)
    np.testing.assert_allclose(before[1][1], after[1][1], rtol=1e-6)


def test_speed_dependent_friction_makes_the_run_down_non_linear() -> None:
    tr = DropTrajectory(DROP, LOADS['IV'])
    _, _, alpha = tr.state(np.array([tr.landing_time_s + 1e-6, tr.stop_time_s - 1e-6]))
    # deceleration is strongest at the landing speed and weakest near rest
    assert alpha[0] < alpha[1] < 0
    assert alpha[0] / alpha[1] == pytest.approx(
        (450.0 + 15.0 * tr.landing_speed_rad_s) / 450.0, rel=1e-6)


def test_phase_follows_release_landing_and_stop() -> None:
    tr = DropTrajectory(DROP, LOADS['N'])
    assert tr.phase(-1.0) is RigPhase.IDLE
    assert tr.phase(0.5 * tr.landing_time_s) is RigPhase.FALLING
    assert tr.phase(tr.landing_time_s + 0.1) is RigPhase.RUNNING_DOWN
    assert tr.phase(tr.stop_time_s + 0.1) is RigPhase.STOPPED


def test_a_weight_that_cannot_overcome_friction_is_refused() -> None:
    with pytest.raises(ConfigError, match='cannot move the sprocket'):
        DropTrajectory(Drop(100.0, 0.2689, 5.0), LOADS['I'])


@pytest.mark.parametrize('field', ['mass_kg', 'drum_radius_m', 'fall_height_m'])
def test_drop_rejects_non_positive_values_by_name(field: str) -> None:
    kwargs = {'mass_kg': 600.0, 'drum_radius_m': 0.2689, 'fall_height_m': 5.0, field: 0.0}
    with pytest.raises(ConfigError, match=field):
        Drop(**kwargs)


@pytest.mark.parametrize(('args', 'name'), [((0.0, 1.0, 1.0), 'inertia_kg_m2'),
                                            ((1.0, -1.0, 1.0), 'coulomb_nm'),
                                            ((1.0, 1.0, -1.0), 'viscous_nm_s')])
def test_gear_load_rejects_invalid_values_by_name(args: tuple[float, ...], name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        GearLoad(*args)
