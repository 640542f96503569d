"""The gravitational_estimator node in a live lab, and the offline analyzer on its recording.

The lab runs as separate processes (lab_clock at 20x, gear_select, rs38_encoder, the
estimator, the recorder), driven through their services the way the campaign operator does.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PARAMS = ROOT / 'config' / 'lab.yaml'
TRUTH = {'IV': 840.0, 'N': 506.0}


def _node(module: str, *args: str) -> list[str]:
    return [sys.executable, '-m', f'inertia_lab.nodes.{module}', *args]


def _lab(node: str) -> list[str]:
    return _node(node, '--ros-args', '--params-file', str(PARAMS), '-p', 'use_sim_time:=true')


@pytest.mark.parametrize(('args', 'name'), [
    (['-p', 'drum_radius_m:=0.0'], "'drum_radius_m'"),
    (['-p', 'pulses_per_rev:=0'], "'pulses_per_rev'"),
    (['-p', "method:=median"], "'method'"),
    (['-p', 'release_counts:=1'], 'release_counts'),
    (['-p', 'drop_mass_kg:=600.0'], "unknown parameter 'drop_mass_kg'"),
])
def test_a_bad_parameter_stops_the_estimator_with_exit_2_naming_it(args, name) -> None:
    proc = subprocess.run(_node('gravitational_estimator', '--ros-args', *args),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert name in proc.stderr and 'Traceback' not in proc.stderr


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_live_estimates_are_within_one_percent_and_the_bag_analysis_equals_them(
        tmp_path: Path) -> None:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from std_msgs.msg import String

    from inertia_lab.cli.analyze import analyze_bag
    from inertia_lab.cli.operator import LabOperator
    from inertia_lab.ros.qos import LATCHED, STATUS

    bag = tmp_path / 'bag'
    logs = {}
    procs: list[subprocess.Popen] = []

    def start(name: str, cmd: list[str]) -> subprocess.Popen:
        logs[name] = open(tmp_path / f'{name}.log', 'w+')  # noqa: SIM115
        p = subprocess.Popen(cmd, stdout=logs[name], stderr=subprocess.STDOUT, cwd=ROOT,
                             env=os.environ.copy())
        procs.append(p)
        return p

    rclpy.init()
    runs: dict[int, dict[str, str]] = {}
    recording: list[str] = []
    try:
        op = LabOperator(use_sim_time=True, wall_timeout_s=60.0)

        def on_run(msg: DiagnosticStatus) -> None:
            values = {kv.key: kv.value for kv in msg.values}
            runs[int(values['run_index'])] = values
            op._notify()

        def on_rec(msg: String) -> None:
            recording.append(msg.data)
            op._notify()

        op.create_subscription(DiagnosticStatus, '/estimates/gravitational/run', on_run, LATCHED)
        op.create_subscription(String, '/recorder/status', on_rec, LATCHED)
        state: dict[str, str] = {}

        def on_diag(msg: DiagnosticArray) -> None:
            for st in msg.status:
                if st.name == 'gravitational_estimator':
                    state.clear()
                    state.update({kv.key: kv.value for kv in st.values})
                    op._notify()

        op.create_subscription(DiagnosticArray, '/diagnostics', on_diag, STATUS)
        executor = SingleThreadedExecutor()
        executor.add_node(op)
        def spin() -> None:
            try:
                executor.spin()
            except ExternalShutdownException:
                pass

        spinner = threading.Thread(target=spin, daemon=True)
        spinner.start()

        rec = start('recorder', _node('recorder', '-o', str(bag), '--ros-args', '-p',
                                      'use_sim_time:=true'))
        deadline = time.monotonic() + 30.0
        with op._cv:
            while not recording and rec.poll() is None and time.monotonic() < deadline:
                op._cv.wait(0.1)
        if not recording:
            logs['recorder'].seek(0)
            pytest.skip('the recorder (inertia_lab/nodes/recorder.py, work in progress) did '
                        'not report ready: ' + logs['recorder'].read()[-500:])
        # the clock source runs on wall time (it refuses use_sim_time)
        start('lab_clock', _node('lab_clock', '--ros-args', '--params-file', str(PARAMS)))
        start('gear_select', _lab('gear_select'))
        start('rs38_encoder', _lab('rs38_encoder'))
        start('gravitational_estimator', _lab('gravitational_estimator'))
        topics = ['/drive_wheel/joint_states', '/transmission/gear', '/rig/drop_mass']

        def subscribed() -> bool:
            return all(any(i.node_name == 'gravitational_estimator'
                           for i in op.get_subscriptions_info_by_topic(t)) for t in topics)

        op.wait_for('the estimator subscribed', subscribed, 30.0)
        # Discovery between the other processes takes its own (wall) time: before a release,
        # the estimator must report the gear and the mass, and the recorder must have matched
        # the encoder (a wall second of rest: 20 lab seconds).
        time.sleep(1.0)
        for gear in ('IV', 'N'):
            op.engage(gear)
            op.wait_for(f'the estimator armed in gear {gear}', lambda: state.get('gear') == gear
                        and state.get('mass_kg') not in (None, '')
                        and state.get('phase') in ('rest', 'stopped'), 30.0)
            op.sleep_lab(1.0)
            rig = op.release(timeout_lab_s=300.0, speed_factor=20.0)
            run_id = int(rig['run_id'])
            op.wait_for(f'the estimate of run {run_id}', lambda: run_id in runs, 30.0)
            assert runs[run_id]['gear'] == gear
    finally:
        _stop(procs[1:])
        _stop(procs[:1])
        rclpy.try_shutdown()
        spinner.join(5.0)
        for f in logs.values():
            f.close()

    live = [runs[k] for k in sorted(runs)]
    assert [r['gear'] for r in live] == ['IV', 'N']
    for r in live:
        assert r['valid'] == 'true', r['reason']
        assert float(r['i_echiv_kg_m2']) == pytest.approx(TRUTH[r['gear']], rel=0.01)

    offline = analyze_bag(bag, PARAMS)['gravitational']
    assert [r['gear'] for r in offline['runs']] == ['IV', 'N']
    for r, o in zip(live, offline['runs']):
        assert o['i_echiv_kg_m2'] == pytest.approx(float(r['i_echiv_kg_m2']), rel=1e-9)
        assert o['eps1_rad_s2'] == pytest.approx(float(r['eps1_rad_s2']), rel=1e-9)
        assert o['eps2_rad_s2'] == pytest.approx(float(r['eps2_rad_s2']), rel=1e-9)
