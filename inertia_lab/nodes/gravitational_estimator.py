"""gravitational_estimator: the computer-assisted gravitational method, live (Alexa et al. 2020).

Subscribes only what the instrument and the engineer provide: ``/drive_wheel/joint_states``
(RS-38 samples), ``/transmission/gear`` (latched label) and ``/rig/drop_mass`` (latched marked
weight, kg; the mass is not a parameter). Every message goes to one
:class:`~inertia_lab.estimation.gravitational_session.GravitationalSession`, the same object
``inertia-lab analyze`` feeds from a bag, so live and offline results are equal.

Publishes:

* ``/estimates/gravitational/fit`` (DiagnosticStatus) and ``/estimates/gravitational/epsilon``
  (Float64, rad/s², the running ε of the configured ``method``) at every FitUpdate;
* ``/estimates/gravitational/run`` (DiagnosticStatus, latched) at every run: Eq. 22's I_echiv,
  or ``valid=false`` with the reason;
* ``/estimates/gravitational/gears`` (Table 5 analogue) and ``/estimates/gravitational/classical``
  (Table 3 analogue, Eq. 19), DiagnosticArray, latched, republished after each run;
* ``/estimates/gravitational/joint_fit`` (DiagnosticStatus, latched) at every run: the
  whole-run non-linear fit (I, M_c, c, landing time, standard uncertainties, 95 % intervals;
  or ``valid=false``, the reason and the paper's Eq. 22 value as the labelled fallback), and
  ``/estimates/gravitational/joint_fit_gears`` (DiagnosticArray, latched): per gear with two
  or more masses, the joint fit across its runs (keys: ``joint_fit_values``);
* ``/diagnostics`` once per ``diagnostics_period_s`` (lab time): state and sample/reject counts;
  at once (and from a wall-clock timer while lab time stalls) after a time event. Sensor faults
  (README "Faults"): ``fault_<kind>`` counters, WARN while they touch the latest run.

Crashes and time (README "Crashes and time"): with ``state_file`` set, the results and the
phase are kept on disk at every phase change and result, and a restarted estimator picks them
up (numbering, Table 5/3 analogues); a run in progress when the previous instance stopped, or
one already turning at the first sample, is published ``valid=false``, reason 'estimator
restarted mid-run: ...'. Lab time going back (the rcl jump callback, or the sample stamps) aborts
the run in progress ('time jumped back ...') and restarts the segmentation; a stall is reported.

Key names: :mod:`inertia_lab.estimation.gravitational_session` (``fit_values``, ``run_values``,
``gear_values``, ``classical_values``, ``diagnostic_values``).
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.drop import DropResult, FitUpdate, Phase, PhaseChange
from inertia_lab.estimation.gravitational_session import (
    GravitationalSession,
    classical_values,
    diagnostic_values,
    drop_config_from,
    fault_status,
    fit_values,
    gear_values,
    joint_fit_config_from,
    joint_fit_values,
    run_values,
)
from inertia_lab.estimation.restart import (RESTART_REASON, TIME_BACK_REASON, MidRunCheck,
                                            TimelineGuard, interrupted_result,
                                            result_from_state, result_state)
from inertia_lab.params.gravitational import GRAVITATIONAL_SPECS
from inertia_lab.ros.logging import log_outcome
from inertia_lab.ros.diagnostics import diagnostic_array, status
from inertia_lab.ros.lab_time import LabTimeWatch
from inertia_lab.lockstep import Role
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import ProgressReporter
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stamps import clock_reader
from inertia_lab.ros.state_file import StateFile

__all__ = ['GravitationalEstimatorNode', 'main']

HARDWARE_ID = 'rs38_drive_sprocket'
_NS = 1_000_000_000
_RUNNING = ('falling', 'rundown', 'tail')
#: Wall time (s) a /clock jump back waits for the samples to follow it (they may lag behind
#: the clock: a backlog in flight is real data) before the run in progress is aborted anyway.
JUMP_CONFIRM_S = 1.0


class GravitationalEstimatorNode(Node):
    """ROS wrapper of :class:`GravitationalSession` (no estimation logic of its own)."""

    def __init__(self) -> None:
        super().__init__('gravitational_estimator')
        p = declare_and_resolve(self, GRAVITATIONAL_SPECS)
        self.session = GravitationalSession(drop_config_from(p),   # ConfigError: exit 2
                                            joint_fit=joint_fit_config_from(p))
        self._method = self.session.config.method
        self._fit_pub = self.create_publisher(DiagnosticStatus, '/estimates/gravitational/fit',
                                              STATUS)
        self._eps_pub = self.create_publisher(Float64, '/estimates/gravitational/epsilon',
                                              STATUS)
        self._run_pub = self.create_publisher(DiagnosticStatus, '/estimates/gravitational/run',
                                              LATCHED)
        self._gears_pub = self.create_publisher(DiagnosticArray,
                                                '/estimates/gravitational/gears', LATCHED)
        self._classical_pub = self.create_publisher(DiagnosticArray,
                                                    '/estimates/gravitational/classical',
                                                    LATCHED)
        # joint fit, beside the paper's result
        self._joint_pub = self.create_publisher(DiagnosticStatus,
                                                '/estimates/gravitational/joint_fit', LATCHED)
        self._joint_gears_pub = self.create_publisher(
            DiagnosticArray, '/estimates/gravitational/joint_fit_gears', LATCHED)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        # -- crashes and time ----------------------------------------------------
        self._state = StateFile(str(p['state_file']), 'gravitational_estimator')
        saved = self._state.load()                                   # ConfigError: exit 2
        self._saved_results: list[dict] = []
        self._run_mass: float | None = None
        self._mid_run = MidRunCheck(self.session.config.release_counts)
        self._mid_reason = (f'{RESTART_REASON}: the sprocket was already turning at its first '
                            'sample')
        self._mid_counter = 'runs_interrupted_by_restart'
        self._jump_ns = round(float(p['time_jump_back_s']) * _NS)
        self._timeline = TimelineGuard(self._jump_ns)
        self._now_ns = clock_reader(self.get_clock())
        self._stale = False              # after a jump: drop samples ahead of the new time
        self._pending_jump: tuple[float, int] | None = None     # (wall deadline, delta ns)
        self._counts = {'runs_picked_up': 0, 'runs_interrupted_by_restart': 0,
                        'runs_aborted_by_time': 0, 'stream_time_resets': 0,
                        'samples_dropped_after_jump': 0}
        self._restart_covered = False
        self._state_failed = False
        self.create_subscription(JointState, '/drive_wheel/joint_states', self._on_joint,
                                 SENSOR_STREAM)
        self._progress = ProgressReporter(self, Role.CONSUMER, ('/drive_wheel/joint_states',))
        self.create_subscription(String, '/transmission/gear', self._on_gear, LATCHED)
        self.create_subscription(Float64, '/rig/drop_mass', self._on_mass, LATCHED)
        self.create_timer(float(p['diagnostics_period_s']), self._diagnostics)
        self._time = LabTimeWatch(self, float(p['time_jump_back_s']),
                                  float(p['clock_stall_timeout_s']), self._on_time_jump,
                                  self._on_stall, lambda: self.session.messages,
                                  self._resolve_jump)
        if saved is not None:
            self._resume(saved)

    # -- inputs ------------------------------------------------------------------------------
    def _on_gear(self, msg: String) -> None:
        self.session.on_gear(msg.data)
        self._diagnostics()     # at once: an operator holding lab time waits for it

    def _on_mass(self, msg: Float64) -> None:
        try:
            self.session.on_drop_mass(msg.data)
        except ConfigError as err:
            self.get_logger().warning(f'/rig/drop_mass ignored: {err}')
        self._diagnostics()     # at once: an operator holding lab time waits for it

    def _on_joint(self, msg: JointState) -> None:
        stamp = msg.header.stamp
        stamp_ns = stamp.sec * _NS + stamp.nanosec
        try:
            self._take_joint(msg, stamp_ns)
        finally:    # after what it published: lab time goes on once the sample is handled
            self._progress.received('/drive_wheel/joint_states', stamp_ns)

    def _take_joint(self, msg: JointState, stamp_ns: int) -> None:
        if self._time.pending:
            self._time.dispatch()
        if self._stale:
            if stamp_ns > self._now_ns() + self._jump_ns:      # the old timeline, in flight
                self._counts['samples_dropped_after_jump'] += 1
                return
            self._stale = False
        if self._timeline.check(stamp_ns):
            self._pending_jump = None                   # the samples followed the clock
            self._counts['stream_time_resets'] += 1
            self._time_reset(f'{TIME_BACK_REASON} (the encoder stamps went back)')
        events = self.session.on_joint_state(msg)
        if not self._mid_run.done:
            self._mid_run.update(self.session.last_count)
        if events:
            self._handle(events)

    def _handle(self, events: list) -> None:
        for e in events:
            if isinstance(e, FitUpdate):
                self._publish_fit(e)
            elif isinstance(e, DropResult):
                self._publish_run(e)
            elif isinstance(e, PhaseChange):
                self._on_phase(e)
                self._diagnostics()     # the phase as of this sample, before lab time goes on

    # -- crashes and time ------------------------------------------------------------
    def _resume(self, saved: dict) -> None:
        """Pick up what the previous instance left in the state file."""
        try:
            results = [result_from_state(d) for d in saved.get('results', [])]
            run_index = int(saved.get('run_index', 0))
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigError(f"parameter 'state_file' = '{self._state.path}' holds results "
                              f'this estimator cannot read ({type(err).__name__}: {err})'
                              ) from None
        self.session.restore(results)
        self._saved_results = [result_state(r) for r in results]
        self._counts['runs_picked_up'] = len(results)
        self.get_logger().info(f'picked up {len(results)} runs (last run index {run_index}) '
                               f'from {self._state.path}')
        phase = str(saved.get('phase', ''))
        if phase in _RUNNING and run_index not in {r.run_index for r in results}:
            self._restart_covered = True
            mass = saved.get('run_mass_kg')
            self._interrupted(
                'runs_interrupted_by_restart', run_index, str(saved.get('run_gear', '')),
                float(mass) if mass is not None else float('nan'), int(saved.get('stamp_ns', 0)),
                f'{RESTART_REASON}: run {run_index} was in progress ({phase}) when the previous '
                'instance stopped')
        elif results:
            self._publish_run(results[-1], republish=True)

    def _interrupted(self, counter: str, run_index: int, gear: str, mass: float,
                     stamp_ns: int, reason: str) -> None:
        r = interrupted_result(run_index, gear, mass, stamp_ns, reason, self._method)
        self.session.add_result(r)
        self._counts[counter] += 1
        self._publish_run(r)

    def _on_phase(self, e: PhaseChange) -> None:
        if e.phase is Phase.FALLING:
            self._run_mass = self.session.mass_kg
        elif e.phase is Phase.REST and not self._mid_run.done:
            self._mid_run.done = True
            if self._mid_run.moving and not self._restart_covered:
                s = self.session
                self._interrupted(self._mid_counter, s.estimator.run_index + 1, s.gear,
                                  s.mass_kg if s.mass_kg is not None else float('nan'),
                                  e.stamp_ns, self._mid_reason)
                return                                  # _publish_run saved the state
        self._save(e.stamp_ns)

    def _save(self, stamp_ns: int) -> None:
        if not self._state.enabled:
            return
        s = self.session
        try:
            self._state.save({'run_index': s.estimator.run_index, 'phase': s.phase,
                              'run_gear': s.run_gear, 'run_mass_kg': self._run_mass,
                              'stamp_ns': int(stamp_ns), 'results': self._saved_results})
        except (OSError, TypeError, ValueError) as err:
            if not self._state_failed:
                self._state_failed = True
                self.get_logger().error(f'cannot write the state file: {err}')

    def _on_time_jump(self, kind: str, delta_ns: int) -> None:
        if kind != 'back':
            self._timeline.reset()
            self._stale = True
            self._time_reset('time source changed (ROS time activated or deactivated)')
            return
        self._pending_jump = (time.monotonic() + JUMP_CONFIRM_S, delta_ns)
        self._diagnostics()

    def _resolve_jump(self) -> None:
        """A /clock jump back the samples did not follow within JUMP_CONFIRM_S: if the last
        sample is still ahead of lab time (the stream stopped, or goes on in the old timeline),
        the run in progress is aborted; else the samples were on the new timeline already."""
        pending = self._pending_jump
        if pending is None or time.monotonic() < pending[0]:
            return
        self._pending_jump = None
        delta = pending[1] * 1e-9
        last = self.session.last_stamp_ns
        if last is None or last <= self._now_ns() + self._jump_ns:
            self.get_logger().info(f'{TIME_BACK_REASON} (/clock {delta:+.3f} s); the samples '
                                   'follow it already')
            return
        self._timeline.reset()
        self._stale = True
        self._time_reset(f'{TIME_BACK_REASON} (/clock {delta:+.3f} s)')

    def _time_reset(self, reason: str) -> None:
        events = self.session.abort(reason)
        # a new timeline: a sprocket turning at its first sample is a run not seen from its start
        self._mid_run = MidRunCheck(self.session.config.release_counts)
        self._mid_reason = (f'{TIME_BACK_REASON} into a run: the sprocket was already turning '
                            'at the first sample after the jump')
        self._mid_counter = 'runs_aborted_by_time'
        self._restart_covered = False
        aborted = [e.run_index for e in events if isinstance(e, DropResult)]
        self._counts['runs_aborted_by_time'] += len(aborted)
        self.get_logger().warning(f'{reason}: ' + (f'run {aborted[0]} aborted' if aborted
                                                   else 'no run in progress')
                                  + '; segmentation restarted')
        self._handle(events)
        self._diagnostics()

    def _on_stall(self, stalled: bool) -> None:
        if stalled and self._time.stalled_s < self._time.stall_timeout_s + 0.5:
            self.get_logger().warning(self._time.text())
        elif not stalled:
            self.get_logger().info('lab time moves again')
        self._diagnostics()

    # -- outputs -----------------------------------------------------------------------------
    def _publish_fit(self, fit: FitUpdate) -> None:
        s = self.session
        self._fit_pub.publish(status(
            'gravitational_fit', HARDWARE_ID, 'ok',
            f'run {fit.run_index} {fit.phase.value}, n = {fit.n}',
            fit_values(fit, s.run_gear, s.last_count)))
        eps = fit.eps_position if self._method == 'position' else fit.eps_velocity
        if eps is not None:
            self._eps_pub.publish(Float64(data=float(eps)))

    def _publish_run(self, r: DropResult, republish: bool = False) -> None:
        if not republish:
            self._saved_results.append(result_state(r))
        if r.valid:
            text = (f'run {r.run_index} gear {r.gear}: I_echiv = {r.i_echiv_kg_m2:.1f} kg·m² '
                    f'(Eq. 22, {r.method} fit)')
        else:
            text = f'run {r.run_index} gear {r.gear} invalid: {r.reason}'
        if republish:
            text = f'(picked up from the state file) {text}'
        log_outcome(self, r.valid, text)
        self._run_pub.publish(status('gravitational_run', HARDWARE_ID,
                                     'ok' if r.valid else 'warn', text, run_values(r)))
        summary = self.session.summary()
        stamp = self.get_clock().now().to_msg()
        self._gears_pub.publish(diagnostic_array(stamp, *(
            status(f'gravitational_gear_{g.gear}', HARDWARE_ID, 'ok',
                   f'gear {g.gear}: {g.n} runs, mean {g.mean_kg_m2:.1f} kg·m²', gear_values(g))
            for g in summary.computer_assisted)))
        self._classical_pub.publish(diagnostic_array(stamp, *(
            status(f'gravitational_classical_{c.gear}', HARDWARE_ID, 'ok',
                   f'gear {c.gear}: I = {c.i_echiv_kg_m2:.1f} kg·m² (Eq. 19)',
                   classical_values(c))
            for c in summary.classical)))
        self._publish_joint_fit(r, stamp)
        if not republish:
            self._save(r.stamp_ns)

    def _publish_joint_fit(self, r: DropResult, stamp: object) -> None:
        s = self.session
        if len(s.joint_fits) != len(s.results):
            return
        j = s.joint_fits[-1]
        if j.valid:
            lo, hi = j.ci95['I']
            text = (f'run {r.run_index} gear {r.gear}: I = {j.inertia_kg_m2:.2f} ± '
                    f'{(hi - lo) / 2:.2f} kg·m² (95 %, joint fit)')
        else:
            text = f'run {r.run_index} gear {r.gear}: joint fit not valid ({j.reason}); ' \
                   'paper Eq. 22 fallback'
        self._joint_pub.publish(status('gravitational_joint_fit', HARDWARE_ID,
                                       'ok' if j.valid else 'warn', text,
                                       joint_fit_values(j, r.gear, r.i_echiv_kg_m2,
                                                        r.run_index)))
        paper = {g.gear: g.mean_kg_m2 for g in s.summary().computer_assisted}
        self._joint_gears_pub.publish(diagnostic_array(stamp, *(
            status(f'gravitational_joint_fit_gear_{g}', HARDWARE_ID,
                   'ok' if jg.valid else 'warn',
                   f'gear {g}: joint fit over runs {list(jg.run_indices)}'
                   + ('' if jg.valid else f' not valid ({jg.reason})'),
                   joint_fit_values(jg, g, paper.get(g)))
            for g, jg in s.gear_joint_fits.items())))

    def _diagnostics(self) -> None:
        s = self.session
        watch = self._time
        level = 'ok' if s.gear and s.mass_kg is not None and not watch.stalled else 'warn'
        text = f'{s.phase}, gear {s.gear or "unknown"}, {len(s.results)} runs'
        events = watch.text()
        values = diagnostic_values(s)
        faults = fault_status(s)                 # sensor faults: WARN, say which
        if faults:
            level = 'warn'
            text = f'{text}; {faults}'
        values.update(watch.values())
        values.update({k: str(v) for k, v in self._counts.items()})
        self._diag_pub.publish(diagnostic_array(
            self.get_clock().now().to_msg(),
            status('gravitational_estimator', HARDWARE_ID, level,
                   f'{text}; {events}' if events else text, values)))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``gravitational_estimator``."""
    return run_node(GravitationalEstimatorNode, args, 'gravitational_estimator')


if __name__ == '__main__':
    raise SystemExit(main())
