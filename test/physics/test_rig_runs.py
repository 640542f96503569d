"""The rig through a session of runs (inertia_lab.physics.rig_runs), without ROS: release
checks, numbering, the phase through a run to its stop, the run's account, and a run lost at
a restart."""

from __future__ import annotations

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.instruments.faults import EncoderFaultInjector, EncoderFaults
from inertia_lab.instruments.rs38 import EncoderConfig, RS38Encoder
from inertia_lab.physics.rig import Drop, GearLoad, RigPhase
from inertia_lab.physics.rig_runs import (PhaseChange, RigNotice, RigOutput, RigRuns,
                                          RunAccount, SaveRun)

LOADS = {'I': GearLoad(7841.0, 1200.0, 60.0), 'IV': GearLoad(840.0, 450.0, 15.0)}
S = 1_000_000_000


def _rig(faults: EncoderFaults | None = None) -> RigRuns:
    cfg = EncoderConfig(pulses_per_rev=1024, rate_hz=100.0)
    injector = None if faults is None else EncoderFaultInjector(
        faults, np.random.default_rng(1), cfg.resolution_rad)
    return RigRuns(LOADS, RS38Encoder(cfg, np.random.default_rng(0)), injector, 600.0, 10)


def _drop(mass_kg: float = 600.0) -> Drop:
    return Drop(mass_kg=mass_kg, drum_radius_m=0.2689, fall_height_m=5.0)


def _run_to_rest(rig: RigRuns, start_ns: int, step_ns: int = S // 2
                 ) -> tuple[list[RigOutput], int]:
    """Sample until the run stops: (outputs of the phase advance, samples sent in the run)."""
    outputs: list[RigOutput] = []
    in_run, now = 0, start_ns
    while rig.running:
        now += step_ns
        batch = rig.due(now)
        assert batch is not None
        rig.sent(batch, len(batch.samples))
        in_run += sum(1 for s in batch.samples
                      if batch.release_ns <= s.stamp_ns <= batch.stop_ns)
        outputs += rig.advance(int(batch.stamps_ns[-1]))
    return outputs, in_run


def test_a_release_is_refused_without_a_gear_during_a_shift_and_during_a_run() -> None:
    rig = _rig()
    assert rig.prepare_release(_drop) == \
        'no gear engaged (nothing received on /transmission/gear)'
    rig.gear, rig.shifting = 'IV', True
    assert rig.prepare_release(_drop) == 'a gear shift is in progress'
    rig.shifting = False
    assert 'cannot move the sprocket' in str(rig.prepare_release(lambda: _drop(1.0)))
    trajectory = rig.prepare_release(_drop)
    assert not isinstance(trajectory, str)
    message, outputs = rig.release(trajectory, 3 * S)
    assert message == 'run 1: 600 kg released in gear IV'
    assert [type(o) for o in outputs] == [PhaseChange, RunAccount, SaveRun]
    assert outputs[0] == PhaseChange(RigPhase.FALLING)
    assert rig.prepare_release(_drop) == 'run 1 is in progress (falling)'


def test_a_run_goes_through_its_phases_to_its_stop_and_is_accounted_twice() -> None:
    rig = _rig()
    rig.due(1 * S)                                     # the grid starts with lab time
    rig.gear = 'IV'
    trajectory = rig.prepare_release(_drop)
    assert not isinstance(trajectory, str)
    _, started = rig.release(trajectory, 2 * S)
    account = started[1]
    assert isinstance(account, RunAccount) and account.message == 'run 1 started'
    stop_ns = 2 * S + round(trajectory.stop_time_s * 1e9)
    assert account.values['stop_ns'] == stop_ns == rig.stop_ns()
    assert account.values['landing_ns'] == 2 * S + round(trajectory.landing_time_s * 1e9)
    assert account.values['complete'] is False and account.values['encoder_samples_in_run'] == 0
    outputs, in_run = _run_to_rest(rig, 2 * S)
    phases = [o.phase for o in outputs if isinstance(o, PhaseChange)]
    assert phases == [RigPhase.RUNNING_DOWN, RigPhase.STOPPED]
    done = [o for o in outputs if isinstance(o, RunAccount)]
    assert len(done) == 1 and done[0].message == 'run 1 complete'
    assert done[0].values['complete'] is True and done[0].values['stop_ns'] == stop_ns
    assert done[0].values['encoder_samples_in_run'] == in_run > trajectory.stop_time_s * 99
    assert outputs[-1] == SaveRun({'run_id': 1, 'complete': True, 'gear': 'IV',
                                   'drop_mass_kg': 600.0, 'release_ns': 2 * S})
    assert rig.stop_ns() == -1 and not rig.running
    # at rest at the angle it stopped at; the next run numbers on
    rest = rig.due(stop_ns + 5 * S)
    assert rest is not None
    np.testing.assert_array_equal(rest.angle_rad, trajectory.stop_angle_rad)
    np.testing.assert_array_equal(rest.speed_rad_s, 0.0)
    trajectory = rig.prepare_release(_drop)
    assert not isinstance(trajectory, str)
    assert rig.release(trajectory, stop_ns + 6 * S)[0].startswith('run 2:')


def test_truth_at_every_tenth_instant_and_the_faults_in_what_is_sent() -> None:
    rig = _rig()
    batch = rig.due(7 * S)                              # the first call starts the grid
    assert batch is not None and batch.ks.tolist() == [700]
    batch = rig.due(7 * S + S // 2)
    assert batch is not None and len(batch.samples) == 50
    assert [int(batch.ks[i]) for i in rig.truth_indices(batch)] == list(range(710, 751, 10))
    faulty = _rig(EncoderFaults(duplicate_indices=(1,)))
    faulty.due(7 * S)
    batch = faulty.due(8 * S)
    assert batch is not None and batch.ks.size == 100 and len(batch.samples) == 101
    assert batch.samples[0] == batch.samples[1]
    values = faulty.diagnostic(0)[2]
    assert values['fault_injection'] == 'duplicate' and values['injected_duplicate'] == 1
    assert rig.diagnostic(0)[2]['fault_injection'] == 'none'


def test_a_run_lost_at_a_restart_is_accounted_and_saved_and_numbering_goes_on() -> None:
    rig = _rig()
    saved = {'run_id': 3, 'complete': False, 'gear': 'II', 'drop_mass_kg': 450.0,
             'release_ns': 5 * S}
    notice, lost, save = rig.resume(saved, 'rig.json')
    assert isinstance(notice, RigNotice) and notice.warning
    assert notice.text.startswith('simulator restarted mid-run: run 3 was not simulated')
    assert isinstance(lost, RunAccount) and (lost.level, lost.message) == ('warn', 'run 3 lost')
    assert lost.values['lost'] is True and lost.values['gear'] == 'II'
    assert lost.values['drop_mass_kg'] == 450.0 and lost.values['release_ns'] == 5 * S
    assert save == SaveRun({'run_id': 3, 'complete': True, 'gear': '', 'drop_mass_kg': 600.0,
                            'release_ns': 0})
    rig.gear = 'I'
    level, message, values = rig.diagnostic(0)
    assert level == 'warn' and message == 'idle, gear I; run 3 lost at a restart'
    assert values['lost_runs'] == '3'
    trajectory = rig.prepare_release(_drop)
    assert not isinstance(trajectory, str)
    assert rig.release(trajectory, 9 * S)[0] == 'run 4: 600 kg released in gear I'
    assert rig.diagnostic(0)[0] == 'ok'


def test_a_finished_session_is_picked_up_and_a_foreign_state_refused() -> None:
    rig = _rig()
    assert rig.resume({'run_id': 2, 'complete': True}, 'rig.json') == [
        RigNotice('state file rig.json: runs 1-2 complete; the next run is 3')]
    assert rig.run_id == 2 and rig.lost == []
    with pytest.raises(ConfigError, match="'rig.json' holds no run of the rig"):
        _rig().resume({'runs': 2}, 'rig.json')
