"""Sensor faults end to end: a simulator node started with a fault parameter,
its estimator node beside it, each its own process. The fault shows in the estimator's
/diagnostics (the counter, level WARN, the message naming it) and the affected estimate is
published invalid with the fault in its reason. Bad fault parameters stop a node at start.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import Bool, String

from inertia_lab.cli.operator import LabOperator, operator_session
from inertia_lab.ros.qos import LATCHED, STATUS

ROOT = Path(__file__).resolve().parents[2]
LAB = ['--params-file', str(ROOT / 'config' / 'lab.yaml'), '-p', 'use_sim_time:=true']


class DiagLog:
    """Every /diagnostics status of one node: (level, message, values)."""

    def __init__(self, operator: LabOperator, name: str) -> None:
        self.name = name
        self.seen: list[tuple[int, str, dict[str, str]]] = []
        self._op = operator
        operator.create_subscription(DiagnosticArray, '/diagnostics', self._on, STATUS)

    def _on(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == self.name:
                self.seen.append((st.level, st.message, {kv.key: kv.value for kv in st.values}))
        self._op._notify()

    def first(self, key: str, least: int) -> tuple[int, str, dict[str, str]] | None:
        """The first status whose ``key`` is at least ``least``."""
        return next((s for s in self.seen if int(s[2].get(key) or 0) >= least), None)


def test_an_encoder_count_jump_is_in_diagnostics_and_the_run_is_invalid(group) -> None:
    group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                ['--ros-args', '-p', 'speed_factor:=25.0'])
    group.start('rs38_encoder', 'inertia_lab.nodes.rs38_encoder',
                ['--ros-args', *LAB, '-p', 'fault_jump_counts:=60', '-p',
                 'fault_jump_at_s:=2.0'])
    group.start('gravitational_estimator', 'inertia_lab.nodes.gravitational_estimator',
                ['--ros-args', *LAB, '-p', 'joint_fit_enabled:=false'])
    with operator_session(use_sim_time=True, wall_timeout_s=60.0) as op:
        diag = DiagLog(op, 'gravitational_estimator')
        rig = DiagLog(op, 'rs38_encoder')
        gear = op.create_publisher(String, '/transmission/gear', LATCHED)
        shift = op.create_publisher(Bool, '/transmission/shift_in_progress', LATCHED)
        gear.publish(String(data='IV'))
        shift.publish(Bool(data=False))
        op.wait_for('the rig in gear IV', lambda: op.diagnostic('rs38_encoder', 'gear') == 'IV')
        op.wait_for('the estimator armed at rest',
                    lambda: op.diagnostic('gravitational_estimator', 'phase') == 'rest'
                    and op.diagnostic('gravitational_estimator', 'mass_kg') == '600.0')
        ok, message = op.call_trigger('/rs38_encoder/release')
        assert ok, message
        estimate = op.wait_estimate(1, lab_timeout_s=60.0)
        op.wait_for('the fault in /diagnostics', lambda: diag.first('fault_count_jump', 1))
        op.wait_for('the rig reporting its injection',
                    lambda: rig.first('injected_count_jump', 1))
    assert estimate['valid'] == 'false' and estimate['faults'] == 'count_jump'
    assert estimate['reason'].startswith('encoder count jump of +')
    assert estimate['i_echiv_kg_m2'] == '' and estimate['u_i_echiv_kg_m2'] == ''
    level, message, values = diag.first('fault_count_jump', 1)
    assert level == DiagnosticStatus.WARN and 'sensor faults: count_jump 1' in message
    assert values['last_run_faults'] == 'count_jump'
    assert all(s[2].get('fault_count_jump') == '0' for s in diag.seen[:diag.seen.index(
        diag.first('fault_count_jump', 1))])              # nothing before the fault
    assert rig.first('injected_count_jump', 1)[2]['fault_injection'] == 'count_jump'


def test_gyro_saturation_is_in_diagnostics_and_the_sample_is_invalid(group) -> None:
    group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                ['--ros-args', '-p', 'speed_factor:=50.0'])
    group.start('gx1_imu', 'inertia_lab.nodes.gx1_imu',
                ['--ros-args', *LAB, '-p', 'fault_gyro_saturation_rad_s:=0.6'])
    group.start('pendulum_estimator', 'inertia_lab.nodes.pendulum_estimator',
                ['--ros-args', *LAB, '-p', 'samples_per_series:=1'])
    with operator_session(use_sim_time=True, wall_timeout_s=60.0) as op:
        diag = DiagLog(op, 'pendulum_estimator')
        # (the log's own subscription: the operator's may be a message ahead of it)
        op.wait_for('the estimator receiving the IMU with the platform on', lambda: any(
            int(s[2].get('imu_messages') or 0) > 0 and s[2].get('item') == 'platform'
            for s in diag.seen))
        before = [s for s in diag.seen]
        ok, message = op.swing()
        assert ok, message
        op.wait_for('a sample', lambda: len(op.pendulum_samples) > 0, 60.0)
        sample = op.pendulum_samples[0]
        op.wait_for('the fault in /diagnostics', lambda: diag.first('fault_saturation', 1))
        level, text, values = diag.first('fault_saturation', 1)
        n = len(diag.seen)
        op.wait_for('diagnostics after the sample', lambda: len(diag.seen) > n)
        latest = diag.seen[-1]
        op.call_trigger('/gx1_imu/stop')
    assert sample['valid'] == 'False' and sample['reason'].startswith('gyro saturated')
    assert 'inertia_corrected_kg_m2' not in sample
    assert level == DiagnosticStatus.WARN and 'saturation' in text
    assert int(values['saturated_samples']) > 0
    assert latest[0] == DiagnosticStatus.WARN and int(latest[2]['saturated_samples']) > 1000
    assert latest[2]['last_sample_fault'].startswith('gyro saturated')
    assert before and all(s[2]['fault_saturation'] == '0' for s in before)


@pytest.mark.parametrize(('node', 'args', 'name', 'allowed'), [
    ('rs38_encoder', ['-p', 'fault_stamp_jitter_s:=0.5'], "'fault_stamp_jitter_s'",
     '[0, 0.1]'),
    ('rs38_encoder', ['-p', 'fault_dropout_s:=-1.0'], "'fault_dropout_s'", '[0, 86400]'),
    ('rs38_encoder', ['-p', 'fault_jump_counts:=2.5'], "'fault_jump_counts'",
     '[-1e+06, 1e+06]'),
    ('gx1_imu', ['-p', 'fault_gyro_saturation_rad_s:=0.0'], "'fault_gyro_saturation_rad_s'",
     '(0, 100]'),
    ('gx1_imu', ['-p', 'fault_bias_step_rad_s:=9.0'], "'fault_bias_step_rad_s'", '[-5, 5]'),
    ('gravitational_estimator', ['-p', 'stamp_jitter_max:=0.01'], 'stamp_jitter_max',
     'stamp_jitter_warn'),
    ('gravitational_estimator', ['-p', 'stuck_factor:=1.0'], "'stuck_factor'", '(1, 1000]'),
    ('pendulum_estimator', ['-p', 'bias_step_min_rad_s:=-1.0'], "'bias_step_min_rad_s'",
     '(0, inf)'),
])
def test_a_bad_fault_parameter_stops_the_node_naming_it(node, args, name, allowed) -> None:
    proc = subprocess.run([sys.executable, '-m', f'inertia_lab.nodes.{node}', '--ros-args',
                           *args], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert name in proc.stderr and allowed in proc.stderr and 'Traceback' not in proc.stderr
