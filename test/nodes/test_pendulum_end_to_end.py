"""The three-wire pendulum lab end to end, each node its own process (Alexa et al. 2020,
Section 5.2): lab_clock at 50x, gx1_imu and pendulum_estimator from config/lab.yaml, driven
through the services and the parameter service as an engineer would.

Truth comes from /sim/pendulum/run (read by the test only): the period of each sample is
compared with the simulated pendulum's own zero-crossing period over the same oscillations,
the amplitude-corrected inertias with the simulator's and the catalog's values.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from inertia_lab.cli.operator import LabOperator  # noqa: E402
from inertia_lab.estimation.parts import load_parts_catalog  # noqa: E402
from inertia_lab.instruments.gx1 import Gx1Config, Gx1Model  # noqa: E402
from inertia_lab.physics.trifilar import (PLATFORM_INERTIA_KG_M2, TrifilarConfig,  # noqa: E402
                                          TrifilarRun)
from inertia_lab.ros.qos import LATCHED, LATEST_ONLY, SENSOR_STREAM, STATUS  # noqa: E402
from inertia_lab.ros.stamps import ns_to_stamp  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
LAB_YAML = str(ROOT / 'config' / 'lab.yaml')
PART = 'tensioning_wheel'
SAMPLES = 2


def start(name: str, args: list[str], logs: Path) -> subprocess.Popen[bytes]:
    out = open(logs / f'{name}.log', 'wb')  # noqa: SIM115 - closed with the process
    return subprocess.Popen([sys.executable, '-m', f'inertia_lab.nodes.{name}', '--ros-args',
                             *args], stdout=out, stderr=subprocess.STDOUT, cwd=ROOT)


def stop_all(procs: list[subprocess.Popen[bytes]]) -> list[int | None]:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    codes = []
    for p in procs:
        try:
            codes.append(p.wait(timeout=15))
        except subprocess.TimeoutExpired:
            p.kill()
            codes.append(p.wait())
    return codes


class Engineer(LabOperator):
    """The operator plus the pendulum's result topics."""

    def __init__(self) -> None:
        super().__init__(use_sim_time=True, wall_timeout_s=60.0)
        self.samples: list[dict[str, str]] = []
        self.series: list[dict[str, str]] = []
        self.swings: dict[int, dict[str, str]] = {}
        self.table: list[DiagnosticStatus] = []
        self.estimator: dict[str, str] = {}
        self.imu: Imu | None = None
        self.create_subscription(DiagnosticStatus, '/estimates/pendulum/sample',
                                 self._on(self.samples), LATCHED)
        self.create_subscription(DiagnosticStatus, '/estimates/pendulum/series',
                                 self._on(self.series), LATCHED)
        self.create_subscription(DiagnosticStatus, '/sim/pendulum/run', self._on_swing, LATCHED)
        self.create_subscription(DiagnosticArray, '/estimates/pendulum/table', self._on_table,
                                 LATCHED)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, STATUS)
        self._imu_sub: Any = None

    def watch_imu(self) -> None:
        """Take IMU messages, the newest only (best effort, depth 1): this Python node cannot
        keep up with the whole stream of a clock running free at 50x before the hold, and
        a backlog would leave its view of the lab's progress reports seconds behind."""
        self._imu_sub = self.create_subscription(Imu, '/pendulum/imu/data', self._on_imu,
                                                 LATEST_ONLY)

    def _on(self, store: list[dict[str, str]]):  # type: ignore[no-untyped-def]
        def callback(msg: DiagnosticStatus) -> None:
            store.append({kv.key: kv.value for kv in msg.values})
            self._notify()
        return callback

    def _on_swing(self, msg: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.swings[int(values['run_id'])] = values
        self._notify()

    def _on_table(self, msg: DiagnosticArray) -> None:
        self.table = list(msg.status)
        self._notify()

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == 'pendulum_estimator':
                self.estimator = {kv.key: kv.value for kv in st.values}
                self._notify()

    def _on_imu(self, msg: Imu) -> None:
        if self.imu is None:
            self.imu = msg
            self._notify()

    def release_platform(self) -> int:
        """Release the platform; wait out the rest time if the node asks for it."""
        for _ in range(20):
            ok, message = super().swing()
            if ok:
                return int(message.split()[1].rstrip(':'))
            assert 'min_rest_s' in message, message
            self.sleep_lab(0.5)
        raise AssertionError('swing refused repeatedly')


@pytest.fixture(scope='module')
def session(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    logs = tmp_path_factory.mktemp('pendulum_logs')
    procs = [start('lab_clock', ['-p', 'speed_factor:=50.0'], logs),
             start('gx1_imu', ['--params-file', LAB_YAML, '-p', 'use_sim_time:=true'], logs),
             start('pendulum_estimator', ['--params-file', LAB_YAML, '-p', 'use_sim_time:=true',
                                          '-p', f'samples_per_series:={SAMPLES}'], logs)]
    rclpy.init()
    eng = Engineer()
    executor = SingleThreadedExecutor()
    executor.add_node(eng)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    result: dict[str, Any] = {'engineer': eng, 'logs': logs}
    try:
        # the engineer holds lab time: the lab stands still while it talks to the nodes, so
        # that nothing depends on how fast a loaded machine answers (waits are in lab time)
        eng.hold_lab_time()
        eng.begin_lab_time()
        eng.watch_imu()
        # as the campaign does: the IMU's writer matched with the estimator before lab time
        # moves, or its first samples (reliable, volatile) never reach it, and on a loaded
        # machine 60 s of lab time can pass before discovery ends
        eng.wait_for('the estimator subscribed to the IMU', lambda: not eng.unsubscribed(
            'pendulum_estimator', ['/pendulum/imu/data']))
        eng.wait_writers_matched(['gx1_imu', 'pendulum_estimator', eng.get_name()],
                                 timeout_s=30.0)
        eng.wait_lab('the estimator to receive IMU data',
                     lambda: int(eng.estimator.get('imu_messages', '0')) > 0
                     and eng.estimator.get('item') == 'platform', lab_timeout_s=60.0)
        eng.wait_lab('an IMU message', lambda: eng.imu is not None, lab_timeout_s=30.0)
        eng.destroy_subscription(eng._imu_sub)
        result['imu'] = eng.imu
        eng.wait_for('the estimator in the graph',
                     lambda: 'pendulum_estimator' in eng.get_node_names())
        result['estimator_topics'] = {
            name for name, _ in eng.get_subscriber_names_and_types_by_node(
                'pendulum_estimator', '/')}
        refusals: list[tuple[bool, str]] = []
        runs: list[tuple[dict[str, str], dict[str, str]]] = []
        for item in ('platform', PART):
            if item != 'platform':
                ok, why = eng.set_string('gx1_imu', 'part', item)
                assert ok, why
                eng.wait_lab(f'the estimator to see {item}',
                             lambda item=item: eng.estimator.get('item') == item,
                             lab_timeout_s=30.0)
            for j in range(SAMPLES):
                n = len(eng.samples)
                run_id = eng.release_platform()
                if not refusals:
                    refusals.append(eng.call_trigger('/gx1_imu/swing'))
                    refusals.append(eng.set_string('gx1_imu', 'part', PART))
                eng.wait_lab(f'sample {j + 1} of {item}', lambda n=n: len(eng.samples) > n,
                             lab_timeout_s=300.0)
                eng.wait_for('the release on /sim/pendulum/run',
                             lambda r=run_id: r in eng.swings)
                runs.append((eng.samples[-1], eng.swings[run_id]))
                ok, why = eng.call_trigger('/gx1_imu/stop')
                assert ok, why
        eng.wait_lab('the part series', lambda: any(s['item'] == PART for s in eng.series),
                     lab_timeout_s=30.0)
        eng.wait_lab('the table', lambda: len(eng.table) == 2, lab_timeout_s=30.0)
        result.update(runs=runs, refusals=refusals, series=list(eng.series),
                      table=list(eng.table))
    finally:
        executor.shutdown()
        thread.join(timeout=5)
        eng.destroy_node()
        rclpy.try_shutdown()
        result['codes'] = stop_all(procs)
    yield result


def true_period(run: dict[str, str], start_ns: int, end_ns: int, n: int) -> float:
    """The simulated pendulum's period over [start, end]: its own rate zero crossings (s)."""
    f = {k: float(run[k]) for k in (
        'platform_radius_m', 'disk_radius_m', 'wire_length_m', 'platform_mass_kg',
        'platform_inertia_kg_m2', 'part_mass_kg', 'part_inertia_kg_m2',
        'viscous_damping_n_m_s', 'drag_damping_n_m_s2', 'initial_twist_deg', 'gravity_m_s2')}
    traj = TrifilarRun(TrifilarConfig(**f))
    release = int(run['release_ns'])

    def crossing(ns: int) -> float:
        t = (ns - release) * 1e-9
        grid = np.arange(t - 0.3, t + 0.3, 1e-4)
        w = traj.evaluate(grid).phi_dot
        i = np.nonzero(np.sign(w[:-1]) != np.sign(w[1:]))[0]
        roots = grid[i] - w[i] * 1e-4 / (w[i + 1] - w[i])
        return float(roots[np.argmin(np.abs(roots - t))])

    return (crossing(end_ns) - crossing(start_ns)) / n


def test_every_node_exits_cleanly_and_the_simulator_logs_its_counts(session) -> None:
    assert session['codes'] == [0, 0, 0]
    log = (session['logs'] / 'gx1_imu.log').read_text()
    assert 'PUBLISHED {"/pendulum/imu/data": ' in log


def test_the_estimator_subscribes_only_the_imu_and_the_item(session) -> None:
    # /clock and /lab/progress: lab time (the producers' progress tells it when it is caught up)
    topics = session['estimator_topics'] - {'/clock', '/lab/progress', '/lab/progress/published',
                                            '/parameter_events'}
    assert topics == {'/pendulum/imu/data', '/pendulum/item'}


def test_the_imu_message_follows_rep_145(session) -> None:
    msg: Imu = session['imu']
    assert msg.header.frame_id == 'gx1_link'
    q = msg.orientation
    assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-9)
    assert abs(msg.linear_acceleration.z - 9.81) < 0.2
    cfg = Gx1Config()
    assert msg.angular_velocity_covariance[8] == pytest.approx(cfg.gyro_variance)
    assert msg.linear_acceleration_covariance[0] == pytest.approx(cfg.accel_variance)
    assert msg.orientation_covariance[8] == pytest.approx(math.radians(0.1) ** 2)


def test_a_swing_and_a_part_change_are_refused_during_a_swing(session) -> None:
    (ok_swing, why_swing), (ok_part, why_part) = session['refusals']
    assert not ok_swing and 'in progress' in why_swing
    assert not ok_part and 'during a swing' in why_part


def test_each_sample_period_is_within_0_05_percent_of_the_simulated_period(session) -> None:
    assert len(session['runs']) == 2 * SAMPLES
    for sample, run in session['runs']:
        assert sample['valid'] == 'True', sample['reason']
        assert sample['item'] == run['item']
        truth = true_period(run, int(sample['start_ns']), int(sample['end_ns']), 20)
        assert float(sample['period_s']) == pytest.approx(truth, rel=5e-4)
        # the period at the release twist is longer than over the decaying amplitude
        assert float(sample['period_s']) < float(run['exact_period_s'])


def test_the_corrected_inertias_are_within_0_3_percent_of_the_truth(session) -> None:
    by_item = {s['item']: s for s in session['series']}
    truth = load_parts_catalog().get(PART).inertia_kg_m2
    plat, part = by_item['platform'], by_item[PART]
    assert float(plat['inertia_corrected_kg_m2']) == pytest.approx(PLATFORM_INERTIA_KG_M2,
                                                                   rel=3e-3)
    assert float(part['part_inertia_corrected_kg_m2']) == pytest.approx(truth, rel=3e-3)
    assert float(part['part_inertia_small_angle_kg_m2']) > truth * 1.01   # Eq. 36, biased
    assert part['samples'] == str(SAMPLES)
    assert [st.name for st in session['table']] == ['pendulum_table/platform',
                                                    f'pendulum_table/{PART}']


# -- an injected IMU stream with faults --------------------------------------------------------
def _stream(fault: str, t0_ns: int, rng: np.random.Generator) -> list[tuple[int, float]]:
    n_rest, n_swing = 200, 2000
    model = Gx1Model(Gx1Config(), rng)
    tr = TrifilarRun(TrifilarConfig()).evaluate(np.arange(n_swing) * 0.01)
    rates = np.concatenate([model.sample(np.zeros(n_rest), np.zeros(n_rest)).gyro_rad_s[:, 2],
                            model.sample(tr.phi, tr.phi_dot, -tr.z_ddot).gyro_rad_s[:, 2],
                            model.sample(np.zeros(n_rest), np.zeros(n_rest)).gyro_rad_s[:, 2]])
    stamps = t0_ns + np.arange(rates.size, dtype=np.int64) * 10_000_000
    if fault == 'nan':
        rates[n_rest + 1000] = math.nan
    else:
        keep = np.ones(rates.size, bool)
        keep[n_rest + 1000:n_rest + 1040] = False
        stamps, rates = stamps[keep], rates[keep]
    return list(zip(stamps.tolist(), rates.tolist()))


def test_an_imu_stream_with_nan_or_a_gap_gives_invalid_samples_with_reasons(
        tmp_path: Path) -> None:
    proc = start('pendulum_estimator', ['-p', 'samples_per_series:=2'], tmp_path)
    rclpy.init()
    node = rclpy.create_node('fault_injector')
    samples: list[dict[str, str]] = []
    node.create_subscription(DiagnosticStatus, '/estimates/pendulum/sample',
                             lambda m: samples.append({kv.key: kv.value for kv in m.values}),
                             LATCHED)
    imu_pub = node.create_publisher(Imu, '/pendulum/imu/data', SENSOR_STREAM)
    item_pub = node.create_publisher(String, '/pendulum/item', LATCHED)
    try:
        deadline = time.monotonic() + 30
        while imu_pub.get_subscription_count() < 1 or item_pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline and proc.poll() is None, 'estimator not up'
            rclpy.spin_once(node, timeout_sec=0.05)
        item_pub.publish(String(data='platform'))
        diag: dict[str, str] = {}

        def on_diag(msg: DiagnosticArray) -> None:
            for st in msg.status:
                if st.name == 'pendulum_estimator':
                    diag.update({kv.key: kv.value for kv in st.values})
        node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, STATUS)
        while diag.get('item') != 'platform':   # /pendulum/item is not ordered with the IMU
            assert time.monotonic() < deadline and proc.poll() is None, 'item not received'
            rclpy.spin_once(node, timeout_sec=0.05)
        rng = np.random.default_rng(1)
        t0 = 1_700_000_000_000_000_000
        for k, fault in enumerate(('nan', 'gap')):
            for i, (stamp, rate) in enumerate(_stream(fault, t0 + k * 100_000_000_000, rng)):
                msg = Imu()
                msg.header.stamp = ns_to_stamp(stamp)
                msg.header.frame_id = 'gx1_link'
                msg.angular_velocity.z = rate
                imu_pub.publish(msg)
                if i % 200 == 0:
                    rclpy.spin_once(node, timeout_sec=0.01)
        deadline = time.monotonic() + 30
        while len(samples) < 2 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        code = stop_all([proc])
    reasons = [s['reason'] for s in samples]
    assert code == [0]
    assert len(samples) == 2, reasons
    assert all(s['valid'] == 'False' and 'period_s' not in s for s in samples)
    assert 'non-finite rate nan' in reasons[0]
    assert 'gap of 0.410 s' in reasons[1]
