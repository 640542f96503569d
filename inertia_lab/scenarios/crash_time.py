"""Crash and time scenarios: the real nodes as processes, one fault.

Each scenario function takes a fresh work directory (logs, state files, bags go there) and
returns a list of :class:`Outcome` rows, one per fault: what was done, whether the lab
detected it, what became of the affected estimate ('invalid', 'widened' or 'unaffected'), the
messages lost (published but not recorded; None where nothing is recorded) and the details
the tests check. :func:`run_all` runs them in turn; ``python -m inertia_lab.scenarios.crash_time
[DIR]`` prints the table.

==================================  ===============================================================
function                            faults (rows)
==================================  ===============================================================
:func:`estimator_restart_mid_run`   SIGKILL gravitational_estimator mid-run, restart (state file)
:func:`simulator_restart_mid_run`   SIGKILL rs38_encoder mid-run, restart (state file)
:func:`clock_stall_and_jump_back`   SIGKILL lab_clock mid-run: a stall; restarted on wall time:
                                    /clock jumps back
:func:`looped_replay`               estimator started mid-run (no state file); ``bag play --loop
                                    --clock`` jumping back mid-run
:func:`campaign_signal`             SIGINT or SIGTERM to ``inertia-lab campaign`` mid-drop
==================================  ===============================================================

The recorder killed with SIGKILL (``bag recover``) is ``test/tools/test_record_recover.py``.
Lab time runs at ``speed`` (default 25) times real time.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from inertia_lab.bag.loss import parse_loss
from inertia_lab.bag.reader import decode, read_info, read_messages
from inertia_lab.bag.writer import BagWriter, make_qos
from inertia_lab.cli.launch import ProcessGroup
from inertia_lab.instruments.rs38 import RS38Encoder
from inertia_lab.params import resolve
from inertia_lab.params.nodes import RIG_SPECS, drop_from, encoder_from, gear_loads_from
from inertia_lab.params.yamlfile import default_params_file, safe_load
from inertia_lab.physics.rig import DropTrajectory
from inertia_lab.ros.env import apply_ros_defaults
from inertia_lab.ros.runner import spin_in_thread
from inertia_lab.topics import SIMULATORS

__all__ = ['Outcome', 'campaign_signal', 'clock_stall_and_jump_back',
           'estimator_restart_mid_run', 'looped_replay', 'simulator_restart_mid_run']

NS = 1_000_000_000
GEAR = 'IV'
TRUTH_IV_KG_M2 = 840.0
RESTART_REASON = 'estimator restarted mid-run'
TIME_BACK_REASON = 'time jumped back'


@dataclass
class Outcome:
    """What a scenario did and saw."""

    scenario: str
    fault: str
    detected: bool
    estimate: str
    lost: int | None
    details: dict[str, Any] = field(default_factory=dict)

    def row(self) -> tuple[str, str, str, str]:
        """(fault, detected yes/no, estimate, lost) for a report table."""
        return (self.fault, 'yes' if self.detected else 'no', self.estimate,
                '-' if self.lost is None else str(self.lost))


def _watcher_class() -> type:
    # rclpy here, not at the top: scenarios.crash_time is imported without ROS
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from sensor_msgs.msg import JointState

    # cli.operator and ros.qos load rclpy: here, not at the top (as above)
    from inertia_lab.cli.operator import LabOperator
    from inertia_lab.ros.qos import LATCHED_EVERY_CHANGE, SENSOR_STREAM, STATUS

    class Watcher(LabOperator):
        """The campaign's operator, plus: /diagnostics levels and messages, every
        /estimates/gravitational/run in arrival order, and (on demand) the encoder samples."""

        def __init__(self) -> None:
            super().__init__(use_sim_time=True, wall_timeout_s=60.0)
            self.levels: dict[str, tuple[int, str]] = {}
            self.run_log: list[dict[str, str]] = []
            self.samples: list[tuple[int, float, float]] = []
            self._sample_sub: Any = None
            self.create_subscription(DiagnosticArray, '/diagnostics', self._on_levels, STATUS)
            self.run_sub = self.create_subscription(
                DiagnosticStatus, '/estimates/gravitational/run', self._on_run_log,
                LATCHED_EVERY_CHANGE)
            self.fit: dict[str, str] = {}
            self.create_subscription(DiagnosticStatus, '/estimates/gravitational/fit',
                                     self._on_fit, STATUS)
            self._joint_type = JointState
            self._sensor = SENSOR_STREAM

        def _on_levels(self, msg: Any) -> None:
            for st in msg.status:
                self.levels[st.name] = (int.from_bytes(st.level, 'little')
                                        if isinstance(st.level, bytes) else int(st.level),
                                        st.message)
            self._notify()

        def _on_fit(self, msg: Any) -> None:
            self.fit = {kv.key: kv.value for kv in msg.values}
            self._notify()

        def _on_run_log(self, msg: Any) -> None:
            self.run_log.append({kv.key: kv.value for kv in msg.values})
            self._notify()

        def watch_samples(self) -> None:
            """Keep every /drive_wheel/joint_states sample from now on."""
            self.samples.clear()
            if self._sample_sub is None:
                self._sample_sub = self.create_subscription(
                    self._joint_type, '/drive_wheel/joint_states', self._on_sample, self._sensor)

        def _on_sample(self, msg: Any) -> None:
            s = msg.header.stamp
            self.samples.append((s.sec * NS + s.nanosec, msg.position[0], msg.velocity[0]))

        def estimator(self, key: str) -> str:
            return self.diagnostic('gravitational_estimator', key)

    return Watcher


class Lab:
    """Lab processes for one scenario (:class:`~inertia_lab.cli.launch.ProcessGroup`) and a
    watching operator node in this process."""

    def __init__(self, workdir: Path, speed: float, record: bool) -> None:
        self.dir = Path(workdir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.speed = float(speed)
        self.params = default_params_file()
        self.group = ProcessGroup(self.dir / 'logs', dict(os.environ))
        self.bag = self.dir / 'bag' if record else None
        self.op: Any = None

    # -- processes ------------------------------------------------------------------------------
    def start_node(self, name: str, module: str, *params: str) -> None:
        """``module`` (a node of inertia_lab.nodes) as process ``name``, on lab time, with the
        lab's parameter file and ``-p`` ``params``."""
        args = ['--ros-args', '--params-file', str(self.params), '-p', 'use_sim_time:=true']
        for p in params:
            args += ['-p', p]
        self.group.start(name, f'inertia_lab.nodes.{module}', args)

    def start_clock(self, name: str = 'lab_clock', paused: bool = False,
                    start_time_s: float | None = None) -> None:
        args = ['--ros-args', '-p', f'speed_factor:={self.speed!r}',
                '-p', f'start_paused:={"true" if paused else "false"}']
        if start_time_s is not None:
            args += ['-p', f'start_time_s:={start_time_s!r}']
        self.group.start(name, 'inertia_lab.nodes.lab_clock', args)

    def start_recorder(self) -> None:
        assert self.bag is not None
        self.group.start('recorder', 'inertia_lab.nodes.recorder',
                         ['-o', str(self.bag), '--exclude-regex', '^/clock$', '--ros-args',
                          '-p', 'use_sim_time:=true'])

    def kill(self, name: str) -> None:
        """SIGKILL process ``name`` and wait for it; forget what the watcher last heard from
        it (its /diagnostics status, its latched tables), so that waits see its successor."""
        process = self.group.processes[name]
        self.group.stopped.add(name)
        os.kill(process.popen.pid, signal.SIGKILL)
        process.popen.wait(10)
        node = name.split('#')[0]
        with self.op._cv:
            self.op.diagnostics.pop(node, None)
            self.op.levels.pop(node, None)
            if node == 'gravitational_estimator':
                self.op.gravitational_gears = {}
                self.op.fit = {}

    def check_alive(self) -> None:
        failed = self.group.failed()
        if failed:
            raise RuntimeError(f'{failed[0].name} exited ({failed[0].popen.poll()}):\n'
                               f'{failed[0].log_tail()}')

    # -- waiting --------------------------------------------------------------------------------
    def wait(self, what: str, predicate: Callable[[], bool], timeout_s: float = 30.0) -> None:
        """Until ``predicate()``. While lab time moves the wait is in lab time (at most
        ``timeout_s`` at the scenario's speed, that is ``timeout_s * speed`` lab seconds);
        while it stands still (a paused clock, or a lab slower than the wall) it is a liveness
        check: ``timeout_s`` of wall time with neither lab time nor a message moving on."""
        lab_limit_ns = round(timeout_s * max(self.speed, 1.0) * 1e9)
        last_ns, ran_ns = self.op.now_ns(), 0
        heard = self._heard()
        still_since = time.monotonic()
        while not predicate():
            self.check_alive()
            now_ns, now_heard = self.op.now_ns(), self._heard()
            if last_ns > 0 and now_ns > last_ns:
                ran_ns += now_ns - last_ns     # lab time run (a replay's loop jumps back)
            if now_ns != last_ns or now_heard != heard:
                last_ns, heard, still_since = now_ns, now_heard, time.monotonic()
            if ran_ns > lab_limit_ns:
                raise TimeoutError(f'timed out waiting for {what} '
                                   f'({lab_limit_ns * 1e-9:g} s of lab time)')
            if time.monotonic() - still_since > timeout_s:
                raise TimeoutError(f'timed out waiting for {what}: neither lab time nor a '
                                   f'message moved on for {timeout_s:g} s of wall time')
            with self.op._cv:
                self.op._cv.wait(0.01)

    def _heard(self) -> int:
        """How many messages the watcher holds (it moves on while the lab is alive)."""
        op = self.op
        return len(op.samples) + len(op.run_log) + len(op.runs) + len(op.estimates)

    def run_lab_time(self, topics: list[str]) -> None:
        """Once the recorder (if any) is matched with every publisher of ``topics``, start the
        held lab clock."""
        op = self.op
        if self.bag is not None:
            def matched() -> bool:
                if op.unsubscribed('recorder', topics):
                    return False
                ok, text = op.call_trigger('/recorder/matched_publishers')
                counts = json.loads(text) if ok else {}
                # every publisher the graph shows (not only one: a stale one of a killed
                # process would do) must be matched
                return all(counts.get(t, 0) >= max(1, len(op.get_publishers_info_by_topic(t)))
                           for t in topics)
            deadline = time.monotonic() + 60.0
            while not matched():
                self.check_alive()
                if time.monotonic() > deadline:
                    raise TimeoutError('the recorder never matched ' + ', '.join(topics))
                time.sleep(0.05)
            op.wait_writers_matched([n for n, p in self.group.processes.items() if p.alive()])
            time.sleep(0.3)
        ok, why = op.call_trigger('/lab_clock/start')
        if not ok:
            raise RuntimeError(f'lab clock did not start: {why}')
        self.wait('lab time', lambda: op.now_s() > 0)

    def engage(self, gear: str) -> None:
        """Publish ``gear`` engaged (latched, as gear_select does) and no shift."""
        # rclpy here, not at the top: scenarios.crash_time is imported without ROS
        from std_msgs.msg import Bool, String

        # ros.qos loads rclpy: here, not at the top (as above)
        from inertia_lab.ros.qos import LATCHED
        op = self.op
        if not hasattr(self, '_gear_pub'):
            self._gear_pub = op.create_publisher(String, '/transmission/gear', LATCHED)
            self._shift_pub = op.create_publisher(Bool, '/transmission/shift_in_progress',
                                                  LATCHED)
        self._gear_pub.publish(String(data=gear))
        self._shift_pub.publish(Bool(data=False))

    def estimator_ready(self, gear: str = GEAR, mass: float = 600.0) -> None:
        """Wait until the estimator knows gear and mass and is at rest (armed), and the rig
        (if one runs) knows the gear: a release may follow."""
        op = self.op

        def ready() -> bool:
            try:
                known = float(op.estimator('mass_kg') or 'nan')
            except ValueError:
                return False
            rig = any(n.startswith('rs38_encoder') and p.alive()
                      for n, p in self.group.processes.items())
            return op.estimator('gear') == gear and known == mass and \
                op.estimator('phase') in ('rest', 'stopped') and \
                (not rig or op.diagnostic('rs38_encoder', 'gear') == gear)
        self.wait(f'the rig and gravitational_estimator at rest in gear {gear}', ready)

    def release(self) -> int:
        """Release the weight (a request sent again finds its run under way); the run id."""
        return self.op.start_run()

    def run_complete(self, run_id: int) -> dict[str, str]:
        self.wait(f'run {run_id} complete',
                  lambda: self.op.runs.get(run_id, {}).get('complete') == 'True', 60.0)
        return self.op.runs[run_id]

    def estimate(self, run_index: int, timeout_s: float = 30.0) -> dict[str, str]:
        self.wait(f'estimate of run {run_index}', lambda: run_index in self.op.estimates,
                  timeout_s)
        return self.op.estimates[run_index]

    def fitting(self, run_index: int, *phases: str) -> None:
        """Wait for a running fit of run ``run_index`` in one of ``phases`` (the estimator is
        in the middle of that run)."""
        self.wait(f'a fit of run {run_index} in {"/".join(phases)}', lambda: self.op.fit.get(
            'run_index') == str(run_index) and self.op.fit.get('phase') in phases)

    # -- the end --------------------------------------------------------------------------------
    def finish(self) -> dict[str, int]:
        """Hold lab time, let the recorder drain, stop every process (SIGINT; the recorder
        last); return the recorded count per topic ({} without a recorder)."""
        op = self.op
        if 'lab_clock' in self.group.processes and self.group.processes['lab_clock'].alive():
            try:
                op.call_trigger('/lab_clock/pause')
            except Exception:  # noqa: BLE001 - the clock may be the node under test
                pass
        if self.bag is not None and self.group.processes['recorder'].alive():
            # the simulators may lag behind the clock (a loaded machine): their last burst
            # must be in before they are stopped, so the counts must stand still for 1 s
            last, still = None, 0
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline and still < 4:
                ok, counts = op.call_trigger('/recorder/received_counts')
                still = still + 1 if ok and counts == last else 0
                last = counts
                time.sleep(0.25)
            # and until it holds what each simulator says it published (a sample lost on the
            # wire is resent only at the writer's next heartbeat, while the counts stand still)
            for name, process in self.group.processes.items():
                if name.split('#')[0] in SIMULATORS and process.alive():
                    op.wait_recorded(name.split('#')[0])
        self.stop_parallel([n for n in self.group.processes if n != 'recorder'])
        if self.bag is None:
            return {}
        self.group.stop('recorder', timeout_s=30.0)
        return dict(read_info(self.bag).counts)

    def stop_parallel(self, names: list[str], timeout_s: float = 15.0) -> None:
        """SIGINT to every process named at once, then wait (SIGKILL after ``timeout_s``)."""
        alive = [self.group.processes[n] for n in names if self.group.processes[n].alive()]
        for process in alive:
            self.group.stopped.add(process.name)
            os.kill(process.popen.pid, signal.SIGINT)
        deadline = time.monotonic() + timeout_s
        for process in alive:
            try:
                process.popen.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.popen.kill()
                process.popen.wait(5)

    def published(self) -> dict[str, int]:
        """Per-topic counts the simulators logged at a clean exit (``PUBLISHED`` lines)."""
        # here, not at the top: cli.summary loads diagnostic_msgs (crash_time: without ROS)
        from inertia_lab.cli.summary import published_counts
        return published_counts(self.dir / 'logs')


@contextmanager
def _lab(workdir: Path, speed: float, record: bool) -> Iterator[Lab]:
    """A :class:`Lab` with its watcher spinning (rclpy's default context, no signal handlers:
    the caller's SIGINT stays a KeyboardInterrupt); every process stopped at the end."""
    # rclpy here, not at the top: scenarios.crash_time is imported without ROS
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    apply_ros_defaults()
    lab = Lab(workdir, speed, record)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        lab.op = _watcher_class()()
        executor = SingleThreadedExecutor()
        executor.add_node(lab.op)
        with spin_in_thread(executor):
            try:
                yield lab
            finally:
                lab.group.stop_all()
    finally:
        if lab.op is not None:
            lab.op.destroy_node()
        rclpy.try_shutdown()


# -- 1. crashes --------------------------------------------------------------------------------

def _one_run_then_a_falling_one(lab: Any) -> tuple[Any, Any, Any]:
    """Engage GEAR, drop once to the end (its run and estimate), then release again and wait
    until the estimator fits the second weight falling: (run 1, estimate 1, run 2)."""
    lab.engage(GEAR)
    lab.estimator_ready()
    r1 = lab.release()
    lab.run_complete(r1)
    e1 = lab.estimate(1)
    lab.estimator_ready()
    r2 = lab.release()
    lab.fitting(2, 'falling')
    return r1, e1, r2


def estimator_restart_mid_run(workdir: Path, speed: float = 25.0) -> list[Outcome]:
    """SIGKILL ``gravitational_estimator`` in the middle of run 2 and restart it with the same
    ``state_file``: run 2 must be published invalid ('estimator restarted mid-run: run 2 was in
    progress ...'), Table 5 keep run 1, run 3 be numbered 3 and valid. (A restart without a
    state file, the sprocket turning at its first sample, is in :func:`looped_replay`: the DDS
    matching of a node restarted after a SIGKILL takes seconds, longer than a run here.)

    details: ``runs`` (index → valid, reason, I_echiv, gear), ``killed_in_phase``, ``gears_n``
    (Table 5 n of gear IV after run 3), ``gear_values`` (its I_echiv list), ``recorded`` /
    ``published`` encoder counts (lost = published - recorded)."""
    workdir = Path(workdir)
    state = workdir / 'gravitational_estimator.state.json'
    with _lab(workdir, speed, record=True) as lab:
        op = lab.op
        lab.start_recorder()
        lab.start_clock(paused=True)
        lab.start_node('rs38_encoder', 'rs38_encoder')
        lab.start_node('gravitational_estimator', 'gravitational_estimator',
                       f'state_file:={state}')
        lab.run_lab_time(['/drive_wheel/joint_states', '/rig/drop_mass', '/sim/rig/run',
                          '/estimates/gravitational/run'])
        lab_start = op.now_s()
        r1, e1, r2 = _one_run_then_a_falling_one(lab)
        # the fall lasts about 0.2 s of wall time at 25x: lab time held for the kill, so that
        # the estimator is still where the scenario saw it
        op.call_trigger('/lab_clock/pause')
        killed_in = op.fit.get('phase')
        lab.kill('gravitational_estimator')
        lab.start_node('gravitational_estimator#2', 'gravitational_estimator',
                       f'state_file:={state}')
        op.call_trigger('/lab_clock/start')
        lab.wait('run 2 published invalid', lambda: op.estimates.get(2, {}).get('valid')
                 == 'false')
        lab.run_complete(r2)
        lab.estimator_ready()
        lab.wait('Table 5 republished', lambda: GEAR in op.gravitational_gears)
        r3 = lab.release()
        lab.run_complete(r3)
        e3 = lab.estimate(3)
        lab.wait('Table 5 with run 3', lambda: op.gravitational_gears.get(GEAR, {}).get('n')
                 == '2')
        gears = dict(op.gravitational_gears[GEAR])
        lab_end = op.now_s()
        recorded = lab.finish()
        published = lab.published()
        assert lab.bag is not None
        stamps = _encoder_stamps(lab.bag)
    keys = ('valid', 'reason', 'i_echiv_kg_m2', 'gear')
    runs = {i: {k: op.estimates[i].get(k, '') for k in keys} for i in sorted(op.estimates)}
    runs[1] = {k: e1.get(k, '') for k in keys}       # the first instance's account of run 1
    runs[3] = {k: e3.get(k, '') for k in keys}
    topic = '/drive_wheel/joint_states'
    lost = published.get(topic, 0) - recorded.get(topic, 0)
    gear_values = [float(v) for k, v in sorted(gears.items())
                   if k.startswith('i_echiv_') and k.endswith('_kg_m2')]
    detected = runs.get(2, {}).get('valid') == 'false' and \
        runs[2]['reason'].startswith(RESTART_REASON)
    details = {'runs': runs, 'killed_in_phase': killed_in, 'gears_n': int(gears['n']),
               'gear_values': gear_values, 'truth_kg_m2': TRUTH_IV_KG_M2,
               'recorded': recorded.get(topic, 0), 'published': published.get(topic, 0),
               'rig_runs': [r1, r2, r3], 'lab_s': (lab_start, lab_end),
               'recorded_s': (stamps[0] * 1e-9, stamps[-1] * 1e-9) if stamps else None}
    return [Outcome('estimator_restart_mid_run',
                    'SIGKILL gravitational_estimator mid-run, restarted with its state file',
                    detected, 'invalid' if detected else 'unaffected', lost, details)]


def _encoder_stamps(bag: Path) -> list[int]:
    out = []
    for m in read_messages(bag, topics=['/drive_wheel/joint_states']):
        s = decode(m.msgtype, m.data).header.stamp
        out.append(s.sec * NS + s.nanosec)
    return out


def simulator_restart_mid_run(workdir: Path, speed: float = 25.0) -> list[Outcome]:
    """SIGKILL ``rs38_encoder`` in the middle of run 2 and restart it with the same
    ``state_file``: it must publish run 2 as lost on /sim/rig/run (``complete`` False,
    ``lost`` True, a reason), say so in its log and /diagnostics (WARN until the next release),
    publish the rig at rest (every velocity 0) and number the next release 3; the estimator
    must not publish a valid estimate for run 2, and run 3 is measured as usual.

    details: ``lost_run`` (/sim/rig/run of run 2), ``diagnostics`` (level, message of
    rs38_encoder after the restart), ``max_speed_after_restart`` (rad/s, encoder samples
    before the next release), ``estimate_2`` / ``estimate_3``, ``next_run_id``,
    ``published_after_restart`` / ``recorded_after_restart`` (lost = the difference),
    ``recorded_before_kill``."""
    workdir = Path(workdir)
    state = workdir / 'rs38_encoder.state.json'
    with _lab(workdir, speed, record=True) as lab:
        op = lab.op
        lab.start_recorder()
        lab.start_clock(paused=True)
        lab.start_node('rs38_encoder', 'rs38_encoder', f'state_file:={state}')
        lab.start_node('gravitational_estimator', 'gravitational_estimator')
        lab.run_lab_time(['/drive_wheel/joint_states', '/rig/drop_mass', '/sim/rig/run',
                          '/estimates/gravitational/run'])
        r1, e1, r2 = _one_run_then_a_falling_one(lab)
        lab.kill('rs38_encoder')
        lab.start_node('rs38_encoder#2', 'rs38_encoder', f'state_file:={state}')
        op.watch_samples()
        lab.wait('run 2 reported lost', lambda: op.runs.get(r2, {}).get('lost') == 'True')
        # a status of the restarted rig (the killed one's last may still be in our queue)
        lab.wait('the rig diagnostics after the restart', lambda: 'lost at a restart' in
                 op.levels.get('rs38_encoder', (0, ''))[1])
        diag = op.levels['rs38_encoder']
        lab.wait('encoder samples of the restarted rig', lambda: len(op.samples) >= 100)
        # the estimator closes run 2 (a dropout, then a count reset to 0): never valid
        lab.wait('the estimator to close run 2', lambda: 2 in op.estimates, 60.0)
        e2 = dict(op.estimates[2])
        lab.estimator_ready()                   # and the restarted rig knows the gear
        at_rest = list(op.samples)
        r3 = lab.release()
        lab.run_complete(r3)
        e3 = lab.estimate(3)
        recorded = lab.finish()
        published = lab.published()
        assert lab.bag is not None
        stamps = _encoder_stamps(lab.bag)
    topic = '/drive_wheel/joint_states'
    gaps = [(stamps[i + 1] - stamps[i], i + 1) for i in range(len(stamps) - 1)]
    _, cut = max(gaps) if gaps else (0, 0)
    after = len(stamps) - cut
    pub2 = published.get(topic, 0)
    max_speed = max((abs(v) for _, _, v in at_rest), default=float('nan'))
    detected = op.runs.get(r2, {}).get('lost') == 'True' and diag[0] == 1 and \
        e2.get('valid') == 'false'
    details = {'lost_run': dict(op.runs.get(r2, {})), 'diagnostics': diag,
               'max_speed_after_restart': max_speed, 'samples_after_restart': len(at_rest),
               'estimate_1': e1, 'estimate_2': e2, 'estimate_3': e3, 'next_run_id': r3,
               'published_after_restart': pub2, 'recorded_after_restart': after,
               'recorded_before_kill': cut, 'recorded': recorded.get(topic, 0)}
    return [Outcome('simulator_restart_mid_run',
                    'SIGKILL rs38_encoder mid-run, restarted with its state file', detected,
                    'invalid' if e2.get('valid') == 'false' else 'unaffected', pub2 - after,
                    details)]


# -- 4. time -----------------------------------------------------------------------------------
#: How far behind lab time (s) the clock is restarted in :func:`clock_stall_and_jump_back`.
CLOCK_BEHIND_S = 3600.0


def clock_stall_and_jump_back(workdir: Path, speed: float = 25.0) -> list[Outcome]:
    """``lab_clock`` SIGKILLed in the middle of run 1: lab time stalls; the estimator
    (``clock_stall_timeout_s`` 1 s) must report it on /diagnostics (WARN, ``clock_stalled``
    true, from its wall-clock timer) and not publish anything wrong; ``lab_clock`` restarted
    where lab time stopped (``start_time_s``): the WARN clears and run 1 is measured as if
    nothing happened. Then SIGKILLed in run 2 and restarted an hour behind lab time (a wrong
    ``start_time_s``): /clock jumps back, the simulator falls silent (its samples are due only
    when lab time comes back), and the estimator must abort run 2 (invalid, 'time jumped back
    (/clock ...)') after waiting 1 s of wall time for the samples to follow.

    details: ``stall_diagnostics`` (level, message, clock_stalled, samples_during_stall),
    ``after_resume`` (level, clock_stalled, clock_stalls), ``estimate_1``, ``estimate_2``,
    ``jump_s`` (the /clock jump of the second restart), ``killed_at_s`` / ``killed_in_phase``
    (lab time and fit phase at the second kill), ``truth_kg_m2``."""
    workdir = Path(workdir)
    with _lab(workdir, speed, record=False) as lab:
        op = lab.op
        lab.start_clock()
        lab.start_node('rs38_encoder', 'rs38_encoder')
        lab.start_node('gravitational_estimator', 'gravitational_estimator',
                       'clock_stall_timeout_s:=1.0')
        lab.wait('lab time', lambda: op.now_s() > 0)
        lab.engage(GEAR)
        lab.estimator_ready()
        r1 = lab.release()
        lab.fitting(1, 'falling')
        lab.kill('lab_clock')
        lab.wait('the stall reported', lambda: op.estimator('clock_stalled') == 'true')
        time.sleep(1.5)           # a later report: samples still arriving would show there
        level, message = op.levels['gravitational_estimator']
        stall = {'level': level, 'message': message,
                 'clock_stalled': op.estimator('clock_stalled'),
                 'samples_during_stall': op.estimator('samples_during_stall'),
                 'estimates_meanwhile': len(op.estimates)}
        lab.start_clock('lab_clock#2', start_time_s=op.now_s())
        # both subscriptions past the stall (the levels come from the watcher's own)
        lab.wait('lab time again', lambda: op.estimator('clock_stalled') == 'false' and
                 'lab time stalled' not in op.levels.get('gravitational_estimator',
                                                         (0, 'lab time stalled'))[1])
        resumed = {'level': op.levels['gravitational_estimator'][0],
                   'clock_stalled': op.estimator('clock_stalled'),
                   'clock_stalls': op.estimator('clock_stalls')}
        lab.run_complete(r1)
        e1 = lab.estimate(1)
        lab.estimator_ready()
        r2 = lab.release()
        lab.fitting(2, 'falling', 'rundown')
        before, killed_in = op.now_s(), op.fit.get('phase')
        lab.kill('lab_clock#2')
        # an hour behind, not on wall time: the lab, only about 75 s ahead of wall time at
        # 25x, caught up within 3 s, sometimes before the estimator's first /clock from the
        # new process (DDS matching after a SIGKILL) could show it any jump
        lab.start_clock('lab_clock#3', start_time_s=before - CLOCK_BEHIND_S)
        lab.wait('lab time to jump back', lambda: op.now_s() < before - 10.0)
        jump = op.now_s() - before
        lab.wait('run 2 aborted', lambda: 2 in op.estimates, 30.0)
        e2 = dict(op.estimates[2])
        lab.finish()
    keys = ('valid', 'reason', 'i_echiv_kg_m2')
    details = {'stall_diagnostics': stall, 'after_resume': resumed, 'rig_runs': [r1, r2],
               'estimate_1': {k: e1.get(k, '') for k in keys},
               'estimate_2': {k: e2.get(k, '') for k in keys}, 'jump_s': jump,
               'killed_at_s': before, 'killed_in_phase': killed_in, 'truth_kg_m2': TRUTH_IV_KG_M2}
    ok1 = e1.get('valid') == 'true' and \
        abs(float(e1['i_echiv_kg_m2']) / TRUTH_IV_KG_M2 - 1) < 0.01
    jumped = e2.get('valid') == 'false' and e2.get('reason', '').startswith(TIME_BACK_REASON)
    return [Outcome('clock_stall_and_jump_back:stall',
                    'SIGKILL lab_clock mid-run: /clock stalls (restarted where it stopped)',
                    stall['level'] == 1 and stall['clock_stalled'] == 'true',
                    'unaffected' if ok1 else 'invalid', None, details),
            Outcome('clock_stall_and_jump_back:jump',
                    'lab_clock restarted on wall time mid-run: /clock jumps back', jumped,
                    'invalid' if jumped else 'unaffected', None, details)]


#: Lab epoch of the synthetic bag (s) and its drops: release instants (s after the start; the
#: first before it: the bag starts in the middle of a run), the loop length of the replay.
BAG_T0_S = 1_800_000_000
BAG_RELEASES_S = (-10.0, 9.0, 28.0)
BAG_LENGTH_S = 45.0
BAG_LOOP_S = 32.0


def write_drop_bag(path: Path, gear: str = GEAR, mass_kg: float = 600.0) -> dict[str, float]:
    """A bag of what the lab's instruments publish for drops of ``mass_kg`` in ``gear`` (the
    simulator's own models: :class:`~inertia_lab.physics.rig.DropTrajectory`,
    :class:`~inertia_lab.instruments.rs38.RS38Encoder`, default rig parameters), released at
    :data:`BAG_RELEASES_S`: /transmission/gear and /rig/drop_mass (latched) at the start and
    /drive_wheel/joint_states at 100 Hz for :data:`BAG_LENGTH_S`. Returns the run instants
    (s from the start: ``release_0``, ``stop_0``, ``landing_1``, ...)."""
    # rclpy here, not at the top: scenarios.crash_time is imported without ROS
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, String
    p = resolve(RIG_SPECS, {'drop_mass_kg': mass_kg}, node='rs38_encoder')
    trajectories = [DropTrajectory(drop_from(p), gear_loads_from(p)[gear])
                    for _ in BAG_RELEASES_S]
    encoder_cfg = encoder_from(p)
    encoder = RS38Encoder(encoder_cfg, np.random.default_rng(0))
    period = encoder_cfg.period_ns
    t0 = BAG_T0_S * NS
    stamps = t0 + period * np.arange(int(BAG_LENGTH_S * NS // period), dtype=np.int64)
    angle = np.zeros(len(stamps))
    offset = 0.0
    times: dict[str, float] = {}
    for k, (release_s, tr) in enumerate(zip(BAG_RELEASES_S, trajectories)):
        x = (stamps - t0) * 1e-9 - release_s
        theta, _, _ = tr.state(np.clip(x, 0.0, None))
        angle = np.where(x > 0, offset + theta, angle)
        offset += tr.stop_angle_rad
        times.update({f'release_{k}': release_s, f'landing_{k}': release_s + tr.landing_time_s,
                      f'stop_{k}': release_s + tr.stop_time_s})
    latched = [make_qos(transient_local=True, depth=1)]
    with BagWriter(path) as writer:
        writer.write('/transmission/gear', 'std_msgs/msg/String', t0,
                     serialize_message(String(data=gear)), latched)
        writer.write('/rig/drop_mass', 'std_msgs/msg/Float64', t0,
                     serialize_message(Float64(data=float(mass_kg))), latched)
        msg = JointState(name=['drive_sprocket'], position=[0.0], velocity=[0.0],
                         effort=[float('nan')])
        for sample in encoder.sample(stamps, angle):
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(sample.stamp_ns, NS)
            msg.position[0] = sample.position_rad
            msg.velocity[0] = sample.velocity_rad_s
            writer.write('/drive_wheel/joint_states', 'sensor_msgs/msg/JointState',
                         sample.stamp_ns, serialize_message(msg), [make_qos(depth=50000)])
    return times


def _play(bag: Path, *options: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, '-m', 'inertia_lab.cli.main', 'bag', 'play',
                             str(bag), '--clock', '100', *options], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def looped_replay(workdir: Path, rate: float = 20.0) -> list[Outcome]:
    """``gravitational_estimator`` (no state file) fed by ``inertia-lab bag play --loop --clock
    --playback-duration 32`` from a synthetic bag (:func:`write_drop_bag`) that starts in the
    run-down of drop 0, holds drop 1 complete and is cut 4 s into drop 2. Expected, per loop:

    * the first sample shows the sprocket turning: a run the estimator never saw released:
      invalid, 'estimator restarted mid-run: the sprocket was already turning at its first
      sample' (loop 1, as after a restart without state file), 'time jumped back into a run:
      ...' (later loops);
    * drop 1 measured, valid: every loop gives the same I_echiv to the last bit (clean reset);
    * drop 2 aborted when /clock and the stamps jump back: invalid, 'time jumped back ...'.

    details: ``runs`` (every /estimates/gravitational/run in order: run_index, valid, reason,
    i_echiv_kg_m2), ``diagnostics`` (time_jumps_back, stream_time_resets,
    runs_aborted_by_time, runs_interrupted_by_restart, rejected_non_monotonic_stamp),
    ``bag_times_s``, ``truth_kg_m2``."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    bag = workdir / 'drops'
    times = write_drop_bag(bag)
    with _lab(workdir, rate, record=False) as lab:
        op = lab.op
        lab.start_node('gravitational_estimator', 'gravitational_estimator')
        # every run must reach the watcher (a latched topic keeps only the latest one)
        lab.wait('the watcher matched with the estimator',
                 lambda: op.run_sub.get_publisher_count() >= 1, 60.0)
        loop = _play(bag, '-r', repr(rate), '--loop', '--playback-duration', repr(BAG_LOOP_S),
                     '--wait-for-subscribers', '60')
        try:
            lab.wait('two loops (5 runs)', lambda: len(op.run_log) >= 5, 60.0)
            lab.wait('the diagnostics of run 5', lambda: int(op.estimator('runs') or 0) >= 5)
            diag = {k: op.estimator(k) for k in (
                'time_jumps_back', 'stream_time_resets', 'runs_aborted_by_time',
                'runs_interrupted_by_restart', 'rejected_non_monotonic_stamp')}
        finally:
            os.killpg(loop.pid, signal.SIGKILL)       # a tool of the scenario, not under test
            loop.communicate(timeout=30)
    runs = [{k: r.get(k, '') for k in ('run_index', 'valid', 'reason', 'i_echiv_kg_m2')}
            for r in op.run_log]
    reasons = [r['reason'] for r in runs] + [''] * 5
    details = {'runs': runs, 'diagnostics': diag, 'bag_times_s': times,
               'truth_kg_m2': TRUTH_IV_KG_M2}
    started = reasons[0].startswith(RESTART_REASON)
    jumped = reasons[2].startswith(TIME_BACK_REASON) and \
        reasons[3].startswith(TIME_BACK_REASON)
    same = len(runs) >= 5 and runs[1]['valid'] == runs[4]['valid'] == 'true' and \
        runs[1]['i_echiv_kg_m2'] == runs[4]['i_echiv_kg_m2']
    return [Outcome('looped_replay:mid_run_start',
                    'estimator started while the sprocket turns (no state file)', started,
                    'invalid' if started else 'unaffected', None, details),
            Outcome('looped_replay:jump_back',
                    'bag play --loop --clock: /clock and stamps jump back mid-run', jumped,
                    ('invalid' if jumped else 'unaffected')
                    + ('; the replayed drop again bit-identical' if same else ''),
                    None, details)]


# -- the whole campaign ------------------------------------------------------------------------
CAMPAIGN_ARGS = ('--gears', GEAR, '--drops', '1', '--classical-drops', '1', '--pendulum-items',
                 '--no-starting-run', '--quiet')


def _processes_naming(text: str) -> list[str]:
    """Command lines of the running processes that contain ``text`` (from /proc)."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmd = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
        except OSError:
            continue
        if text in cmd:
            found.append(f'{entry.name}: {cmd.strip()}')
    return found


def campaign_signal(workdir: Path, sig: int = signal.SIGINT) -> list[Outcome]:
    """``inertia-lab campaign`` (gear IV, one drop of each mass, no pendulum, no starting run)
    as a process, ``sig`` (SIGINT or SIGTERM) sent to it once the first drop is released.
    Expected: exit code 128 + sig (130, 143) with 'interrupted; the bag was closed' on stderr,
    within seconds; the bag has its metadata.yaml and reads completely
    (:func:`~inertia_lab.bag.reader.read_info`, :func:`~inertia_lab.bag.reader.read_messages`,
    no ``bag recover``); every message the simulators published is in it; no process of the
    campaign is left running.

    details: ``signalled_during`` ('drop', or 'gear change' if no release came 15 s after the
    gear was accepted), ``exit_code``, ``stderr`` (its last line), ``stop_s`` (wall time from
    the signal to the exit), ``left_running``, ``metadata`` (bool), ``counts`` (per topic,
    from metadata.yaml), ``read`` (messages read back), ``published`` (simulators' own
    counts), ``lost_by_topic`` (published - recorded), ``recorder_loss`` (received - written).
    """
    # here, not at the top: cli.summary loads diagnostic_msgs (crash_time: without ROS)
    from inertia_lab.cli.summary import published_counts
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    bag = workdir / 'bag'
    logs = workdir / 'bag_logs'
    proc = subprocess.Popen([sys.executable, '-m', 'inertia_lab.cli.main', 'campaign',
                             '--params-file', str(default_params_file()), '-o', str(bag),
                             *CAMPAIGN_ARGS], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120.0
        rig_log, gear_log = logs / 'rs38_encoder.log', logs / 'gear_select.log'
        engaged: float | None = None
        at = 'drop'
        while not (rig_log.exists() and 'release:' in rig_log.read_text(errors='replace')):
            if proc.poll() is not None or time.monotonic() > deadline:
                out, err = proc.communicate()
                raise RuntimeError(f'the campaign never released a weight: {err[-2000:]}')
            if engaged is None and gear_log.exists() and \
                    'accepted' in gear_log.read_text(errors='replace'):
                engaged = time.monotonic()
            if engaged is not None and time.monotonic() - engaged > 15.0:
                at = 'gear change'        # a campaign slow to release: signal it there
                break
            time.sleep(0.05)
        time.sleep(0.2)                                   # in the middle of the drop
        t0 = time.monotonic()
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=90)
        stop_s = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    time.sleep(0.5)
    left = _processes_naming(str(bag))
    metadata = (bag / 'metadata.yaml').is_file()
    info = read_info(bag)
    read = sum(1 for _ in read_messages(bag))
    published = published_counts(logs)
    lost = {t: n - info.counts.get(t, 0) for t, n in published.items()}
    doc = safe_load((bag / 'metadata.yaml').read_text(encoding='utf-8')) if metadata else {}
    stored = parse_loss((doc or {}).get('rosbag2_bagfile_information', {}).get('custom_data'))
    recorder_loss = {t: int(v.get('received', 0)) - int(v.get('written', 0))
                     for t, v in (stored or {}).items()}
    name = signal.Signals(sig).name
    clean = proc.returncode == 128 + sig and metadata and not left and \
        read == sum(info.counts.values())
    details = {'signalled_during': at, 'exit_code': proc.returncode,
               'stderr': (err.strip().splitlines() or [''])[-1], 'stop_s': stop_s,
               'left_running': left, 'metadata': metadata, 'counts': dict(info.counts),
               'read': read, 'published': published, 'lost_by_topic': lost,
               'recorder_loss': recorder_loss}
    return [Outcome(f'campaign_signal[{name}]', f'{name} to inertia-lab campaign mid-drop',
                    clean, 'n/a', sum(lost.values()) + sum(recorder_loss.values()), details)]


def run_all(workdir: Path) -> list[Outcome]:
    """Every scenario above in turn (each in a subdirectory of ``workdir``)."""
    workdir = Path(workdir)
    rows: list[Outcome] = []
    rows += estimator_restart_mid_run(workdir / 'estimator_restart')
    rows += simulator_restart_mid_run(workdir / 'simulator_restart')
    rows += clock_stall_and_jump_back(workdir / 'clock')
    rows += looped_replay(workdir / 'replay')
    for sig in (signal.SIGINT, signal.SIGTERM):
        rows += campaign_signal(workdir / f'campaign_{signal.Signals(sig).name}', sig)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run every scenario and print: fault | detected | estimate | lost."""
    args = sys.argv[1:] if argv is None else argv
    workdir = Path(args[0]) if args else Path(tempfile.mkdtemp(prefix='crash_time_'))
    rows = run_all(workdir)
    width = max(len(r.fault) for r in rows)
    print(f'{"fault":<{width}}  detected  {"estimate":<12}  lost')
    for r in rows:
        fault, detected, estimate, lost = r.row()
        print(f'{fault:<{width}}  {detected:<8}  {estimate:<12}  {lost}')
    print(f'(work directory: {workdir})')
    return 0 if all(r.detected for r in rows) else 1


if __name__ == '__main__':
    raise SystemExit(main())
