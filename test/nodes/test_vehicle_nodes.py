"""vehicle_dynamics + indirect_delta_estimator end to end: the pedal starts the vehicle, the
shifts and the lock-up happen, δ(t) is published live with the shift moments masked, and the
starting performance is reported."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from std_msgs.msg import Float64, String

from inertia_lab.cli.launch import ProcessGroup
from inertia_lab.estimation.delta import delta_locked
from inertia_lab.params.spec import resolve
from inertia_lab.params.vehicle import VEHICLE_SPECS, vehicle_model_from
from inertia_lab.params.yamlfile import load_node_parameters
from inertia_lab.cli.operator import operator_session
from inertia_lab.ros.qos import LATCHED, LATCHED_EVERY_CHANGE, STATUS

ROOT = Path(__file__).resolve().parents[2]
ROS = ['--ros-args', '--params-file', str(ROOT / 'config' / 'lab.yaml'),
       '-p', 'use_sim_time:=true']


def test_a_start_publishes_delta_and_the_starting_performance(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path / 'logs', dict(os.environ))
    group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                ['--ros-args', '-p', 'speed_factor:=20.0'])
    group.start('vehicle_dynamics', 'inertia_lab.nodes.vehicle_dynamics', ROS)
    group.start('indirect_delta_estimator', 'inertia_lab.nodes.indirect_delta_estimator', ROS)
    deltas: list[float] = []
    gears: list[str] = []
    got: dict[str, DiagnosticStatus] = {}
    try:
        with operator_session(use_sim_time=True, wall_timeout_s=60.0) as op:
            op.create_subscription(Float64, '/estimates/indirect_delta/delta',
                                   lambda m: deltas.append(m.data), STATUS)
            op.create_subscription(String, '/vehicle/gear', lambda m: gears.append(m.data),
                                   LATCHED_EVERY_CHANGE)
            for topic in ('/estimates/indirect_delta/status', '/vehicle/starting_performance'):
                op.create_subscription(DiagnosticStatus, topic,
                                       lambda m, t=topic: got.__setitem__(t, m), LATCHED)
            op.wait_for('lab time and the first gear', lambda: op.now_s() > 0 and bool(gears))
            pedal = op.create_publisher(Float64, '/vehicle/throttle', STATUS)
            op.wait_for('vehicle_dynamics to hear the pedal',
                        lambda: pedal.get_subscription_count() > 0)
            pedal.publish(Float64(data=1.0))

            def values(topic: str) -> dict[str, str]:
                msg = got.get(topic)
                return {} if msg is None else {kv.key: kv.value for kv in msg.values}

            op.wait_for('the lock-up', lambda: values('/vehicle/starting_performance')
                        .get('lockup_s', '') != '')
            op.wait_for('the estimator to mask the 3 shifts and the lock-up', lambda: sum(
                1 for sp in json.loads(values('/estimates/indirect_delta/status')
                                       .get('masked_spans', '[]')) if sp[2] == 'shift') == 4)
            op.sleep_lab(3.0)
            perf = values('/vehicle/starting_performance')
            status = values('/estimates/indirect_delta/status')
    finally:
        group.stop_all()
    assert float(perf['t_d_s']) > 0 and float(perf['s_d_m']) > 0
    assert [g for _, g in json.loads(perf['shifts'])] == ['II', 'III', 'IV']
    assert [g for g in gears if g != 'N'] == ['I', 'II', 'III', 'IV']
    spans = json.loads(status['masked_spans'])
    assert sum(1 for s in spans if s[2] == 'shift') == 4            # 3 shifts + lock-up
    # idling in gear the vehicle creeps and the pump slows as it takes the load: dω_p/dω_t < 0,
    # δ < 1 there (Eq. 10 says so too); never a huge number
    assert deltas and max(abs(d) for d in deltas) < 100.0
    assert int(status['valid_samples']) > 500
    # locked in gear IV: Eq. 15 gives δ_IVm of Eq. 9 from the same inertias
    p = resolve(VEHICLE_SPECS, load_node_parameters(ROOT / 'config' / 'lab.yaml',
                                                    'vehicle_dynamics'),
                node='vehicle_dynamics', ignore=('use_sim_time',))
    model = vehicle_model_from(p)
    m = model.masses
    ivm = delta_locked(model.vehicle, m.i_pr_kg_m2, m.i_ep_kg_m2, m.i_tr_kg_m2['IV']).delta
    assert float(status['last_delta']) == pytest.approx(ivm, rel=1e-6)
