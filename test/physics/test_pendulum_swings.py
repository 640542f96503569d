"""The pendulum through a session of swings (inertia_lab.physics.pendulum_swings), without
ROS: swing refusals, numbering, readings at rest and in a swing, the swing's account, a part
mounted between swings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.instruments.faults import ImuFaultInjector, ImuFaults
from inertia_lab.instruments.gx1 import BiasModel, Gx1Config, Gx1Model
from inertia_lab.physics.pendulum_swings import PendulumSwings
from inertia_lab.physics.trifilar import TrifilarConfig, simulate

S = 1_000_000_000
QUIET = Gx1Config(gyro_bias_deg_s=0.0, gyro_arw_deg_sqrt_h=0.0, bias_model=BiasModel.NONE,
                  gyro_lsb_deg_s=0.0)


def _pendulum(faults: ImuFaults | None = None) -> PendulumSwings:
    gx1 = Gx1Model(QUIET, np.random.default_rng(0))
    injector = None if faults is None else ImuFaultInjector(faults)
    return PendulumSwings(TrifilarConfig(), 'platform', gx1, injector, 2.0, 10)


def test_no_swing_during_a_swing_nor_before_the_platform_has_rested() -> None:
    p = _pendulum()
    assert p.busy() is None and not p.swinging
    assert p.swing(1 * S) == (True, 'swing 1: platform released from 25 deg')
    assert p.busy() == 'swing 1 is in progress (call ~/stop first)'
    message, values = p.account(complete=False)
    assert message == 'swing 1 released'
    assert values['release_ns'] == 1 * S and values['stop_ns'] == ''
    assert values['total_inertia_kg_m2'] == repr(TrifilarConfig().total_inertia_kg_m2)
    message, values = p.account(complete=True, stop_ns=4 * S)
    assert message == 'swing 1 stopped' and values['stop_ns'] == 4 * S
    p.stop(4 * S)
    assert p.swing(5 * S) == (False, 'the platform has rested 1.00 s of lab time since the '
                                     'stop; min_rest_s = 2 s')
    assert p.swing(6 * S) == (True, 'swing 2: platform released from 25 deg')


def test_the_readings_follow_the_swing_and_rest_at_zero_between_swings() -> None:
    p = _pendulum()
    first = p.due(1 * S)                                 # the grid starts with lab time
    assert first is not None and first.stamps_ns.tolist() == [1 * S]
    rest = p.due(2 * S)
    assert rest is not None and rest.stamps_ns.size == 100 and rest.keep is None
    np.testing.assert_array_equal(rest.twist_rad, 0.0)
    np.testing.assert_array_equal(rest.gyro_rad_s[:, 2], 0.0)
    assert rest.truth == [k % 10 == 0 for k in range(101, 201)]
    p.swing(2 * S)
    batch = p.due(3 * S)
    assert batch is not None and p.run_samples == 100
    truth = simulate(TrifilarConfig(), (batch.stamps_ns - 2 * S) * 1e-9)
    np.testing.assert_allclose(batch.twist_rad, truth.phi, rtol=0, atol=1e-9)
    np.testing.assert_allclose(batch.gyro_rad_s[:, 2], truth.phi_dot, rtol=0, atol=1e-9)
    assert batch.twist_rad[0] == pytest.approx(math.radians(25.0), abs=1e-3)


def test_injected_faults_withhold_readings_after_a_release() -> None:
    p = _pendulum(ImuFaults(dropout_at_s=0.505, dropout_s=0.2))
    p.due(1 * S)
    p.swing(1 * S)
    batch = p.due(2 * S)
    assert batch is not None and batch.keep is not None
    assert int((~batch.keep).sum()) == 20
    assert p.diagnostic(0)[1]['fault_injection'] == 'dropout'
    assert _pendulum().diagnostic(0)[1]['fault_injection'] == 'none'


def test_a_part_mounted_between_swings_is_released_next() -> None:
    p = _pendulum()
    loaded = TrifilarConfig(part_mass_kg=3.0, part_inertia_kg_m2=0.05, initial_twist_deg=20.0)
    assert p.mount('gear_wheel', loaded) is True
    assert p.mount('gear_wheel', loaded) is False
    assert p.swing(1 * S) == (True, 'swing 1: gear_wheel released from 20 deg')
    values = p.account(complete=False)[1]
    assert values['item'] == 'gear_wheel' and values['part_mass_kg'] == repr(3.0)
    message, values = p.diagnostic(7)
    assert message == 'swinging, gear_wheel on the platform'
    assert values['swings'] == 1 and values['samples_published'] == 7
