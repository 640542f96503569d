"""The delta_estimator node in its own process: bad vehicle configs stop it with exit 2 naming
the parameter; with fake latched inertia results it publishes the core's δ per gear, δ_IVm and
the curves, and a reason (no δ) for a gear it cannot compute."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
LAB = str(ROOT / 'config' / 'lab.yaml')
GRAV = {'N': 506.0, 'I': 7841.0, 'III': 3645.0, 'IV': 840.0}     # no result in gear II
I_PR, I_EP = 47.2, 2.05


def _run(*ros_args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'inertia_lab.nodes.delta_estimator',
                           '--ros-args', *ros_args], capture_output=True, text=True,
                          timeout=60, cwd=ROOT)


BAD = [
    ([], "'vehicle_mass_kg' of node 'delta_estimator' is missing", '(0, inf) kg'),
    (['--params-file', LAB, '-p', 'gears.II.ratio:=-1.0'], "'gears.II.ratio' = -1.0",
     '[0, inf)'),
    (['--params-file', LAB, '-p', 'gears.III.efficiency:=1.5'], "'gears.III.efficiency'",
     '[0, 1]'),
    (['--params-file', LAB, '-p', 'gears.II.efficiency:=0.0'],
     "'gears.II.efficiency' = 0.0 is not given", '(0, 1]'),
    (['--params-file', LAB, '-p', 'final_drive.efficiency:=1.2'], "'final_drive.efficiency'",
     '(0, 1]'),
    (['--params-file', LAB, '-p', 'intermediate.ratio:=0.0'], "'intermediate.ratio'",
     '(0, inf)'),
    (['--params-file', LAB, '-p',
      'converter.abscissa_values:=[0.0, 300.0, 200.0, 900.0, 1200.0, 1500.0, 1800.0, 2000.0, '
      '2200.0]'], "'converter.abscissa_values' is not strictly increasing", 'point 2'),
    (['--params-file', LAB, '-p', 'converter.abscissa_values:=[0.0, 300.0, 600.0]',
      '-p', 'converter.transformation_ratio:=[2.5, 2.2, 1.9]',
      '-p', 'converter.pump_speed_rpm:=[1600.0, 1640.0, 1700.0]'],
     "'converter.abscissa_values' has 3 points", 'at least 4'),
    (['--params-file', LAB, '-p', 'operating_point:=turbine_speed',
      '-p', 'operating_turbine_speed_rpm:=9000.0'], "'operating_turbine_speed_rpm'",
     '[0, 2200] rpm'),
]


@pytest.mark.parametrize(('args', 'name', 'allowed'), BAD)
def test_a_bad_vehicle_config_stops_the_node_with_exit_2_naming_it(
        args: list[str], name: str, allowed: str) -> None:
    proc = _run(*args)
    assert proc.returncode == 2, proc.stderr
    assert name in proc.stderr and allowed in proc.stderr, proc.stderr
    assert 'Traceback' not in proc.stderr


def test_published_delta_equals_the_core_and_uncomputable_gears_carry_a_reason(
        tmp_path: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from std_msgs.msg import Float64MultiArray

    from inertia_lab.cli.launch import ProcessGroup
    from inertia_lab.cli.operator import operator_session
    from inertia_lab.estimation.delta_session import delta_from_results
    from inertia_lab.params.delta import DELTA_SPECS, delta_config_from
    from inertia_lab.params.spec import resolve
    from inertia_lab.params.yamlfile import load_node_parameters
    from inertia_lab.ros.qos import LATCHED

    # gear III left out of the vehicle config, gear II has no gravitational result
    overrides = {'gears.III.ratio': 0.0, 'gears.III.efficiency': 0.0}
    params = load_node_parameters(LAB, 'delta_estimator')
    params.update(overrides)
    config = delta_config_from(resolve(DELTA_SPECS, params, ignore=('use_sim_time',)))
    expected = delta_from_results({g: m for g, m in GRAV.items() if g != 'N'}, I_PR, I_EP,
                                  config)

    group = ProcessGroup(tmp_path, os.environ)
    group.start('delta_estimator', 'inertia_lab.nodes.delta_estimator', [
        '--ros-args', '--params-file', LAB, '-p', 'use_sim_time:=false',
        *(a for k, v in overrides.items() for a in ('-p', f'{k}:={v}'))])
    try:
        with operator_session(use_sim_time=False, wall_timeout_s=30.0) as op:
            got: dict[str, object] = {}

            def keep(key: str):  # type: ignore[no-untyped-def]
                def cb(msg: object) -> None:
                    got[key] = msg
                    op._notify()
                return cb

            op.create_subscription(DiagnosticArray, '/estimates/delta/gears', keep('gears'),
                                   LATCHED)
            op.create_subscription(DiagnosticStatus, '/estimates/delta/locked',
                                   keep('locked'), LATCHED)
            for axis in ('n_t', 'v'):
                for gear in ('I', 'II', 'III', 'IV'):
                    op.create_subscription(Float64MultiArray,
                                           f'/estimates/delta/curve/{axis}/{gear}',
                                           keep(f'{axis}/{gear}'), LATCHED)
            grav_pub = op.create_publisher(DiagnosticArray, '/estimates/gravitational/gears',
                                           LATCHED)
            pend_pub = op.create_publisher(DiagnosticStatus, '/estimates/pendulum/reduced',
                                           LATCHED)
            grav = DiagnosticArray(status=[DiagnosticStatus(
                name=f'gravitational_gear_{g}', values=[
                    KeyValue(key='gear', value=g), KeyValue(key='n', value='3'),
                    KeyValue(key='i_echiv_1_kg_m2', value=repr(m)),
                    KeyValue(key='mean_kg_m2', value=repr(m)),
                    KeyValue(key='std_kg_m2', value='')]) for g, m in GRAV.items()])
            pend = DiagnosticStatus(name='pendulum_reduced', values=[
                KeyValue(key='sprocket_radius_m', value='0.3'),
                KeyValue(key='reducer_ratio', value='1.0'),
                KeyValue(key='I_pr_kg_m2', value=repr(I_PR)),
                KeyValue(key='I_EP_kg_m2', value=repr(I_EP)),
                KeyValue(key='status', value='I_pr = 47.2 kg m^2; I_EP = 2.05 kg m^2')])
            grav_pub.publish(grav)
            pend_pub.publish(pend)

            def table() -> dict[str, dict[str, str]]:
                msg = got.get('gears')
                if msg is None:
                    return {}
                return {s.name: {kv.key: kv.value for kv in s.values}
                        for s in msg.status}  # type: ignore[attr-defined]

            op.wait_for('δ of gear I', lambda: 'delta' in table().get('delta_gear_I', {})
                        and 'n_t/IV' in got and 'v/IV' in got and 'locked' in got
                        and 'delta' in {kv.key for kv in got['locked'].values})
            time.sleep(0.5)                                # any stray curve would arrive now
            rows = table()
            for gear in ('I', 'IV'):
                assert rows[f'delta_gear_{gear}']['delta'] == \
                    repr(expected.gears[gear].result.delta)
                assert rows[f'delta_gear_{gear}']['I_TR_source'] == 'gravitational'
            assert float(rows['delta_gear_I']['delta']) > float(rows['delta_gear_IV']['delta'])
            assert 'delta' not in rows['delta_gear_II']
            assert 'no gravitational result for gear II' in rows['delta_gear_II']['reason']
            assert 'delta' not in rows['delta_gear_III']
            assert 'gear III is not in the vehicle config' in rows['delta_gear_III']['reason']
            levels = {s.name: s.level for s in got['gears'].status}  # type: ignore[attr-defined]
            assert levels['delta_gear_I'] == DiagnosticStatus.OK
            assert levels['delta_gear_II'] == DiagnosticStatus.WARN
            locked = {kv.key: kv.value for kv in got['locked'].values}  # type: ignore
            assert locked['delta'] == repr(expected.locked.result.delta)
            curve = got['n_t/I']
            dims = curve.layout.dim  # type: ignore[attr-defined]
            assert [d.label for d in dims] == ['xy', 'sample'] and dims[0].size == 2
            data = np.asarray(curve.data).reshape(2, dims[1].size)  # type: ignore
            x, d = expected.gears['I'].curve_turbine
            assert data[0] == pytest.approx(x, rel=1e-15) and data[1] == pytest.approx(d)
            v = np.asarray(got['v/I'].data).reshape(2, -1)  # type: ignore[attr-defined]
            assert v[1] == pytest.approx(expected.gears['I'].curve_speed[1])
            assert not any(k in got for k in ('n_t/II', 'v/II', 'n_t/III', 'v/III'))
    finally:
        group.stop_all()
    assert group.processes['delta_estimator'].popen.returncode == 0
    log = (tmp_path / 'delta_estimator.log').read_text()
    assert 'Traceback' not in log
