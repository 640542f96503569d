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
  at once (and from a wall-clock timer while lab time stalls) after a time event. Sensor
  faults (docs/faults.md "Sensor faults"): ``fault_<kind>`` counters, WARN while they touch
  the latest run.

Crashes and time (docs/faults.md "Crashes and time"): with ``state_file`` set, the results and the
phase are kept on disk at every phase change and result, and a restarted estimator picks them
up (numbering, Table 5/3 analogues); a run in progress when the previous instance stopped, or
one already turning at the first sample, is published ``valid=false``, reason 'estimator
restarted mid-run: ...'. Lab time going back (the rcl jump callback, or the sample stamps) aborts
the run in progress ('time jumped back ...') and restarts the segmentation; a stall is reported.

Key names: :mod:`inertia_lab.ros.gravitational_values`; the messages:
:mod:`inertia_lab.ros.gravitational_messages`.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.continuity import (DiagnosticsDue, GravitationalContinuity, JumpKind,
                                               Notice, NoticeLevel, Output, Republish,
                                               SaveState)
from inertia_lab.estimation.drop import DropResult, FitMethod, FitUpdate
from inertia_lab.estimation.gravitational_session import (GravitationalSession,
                                                          drop_config_from,
                                                          joint_fit_config_from)
from inertia_lab.params.gravitational import GRAVITATIONAL_SPECS
from inertia_lab.ros.logging import log_outcome
from inertia_lab.ros.gravitational_messages import (classical_array, estimator_status,
                                                    fit_status, gears_array,
                                                    joint_fit_gears_array, joint_fit_status,
                                                    run_status, run_text)
from inertia_lab.ros.lab_time import LabTimeWatch
from inertia_lab.lockstep import Role
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import ProgressReporter
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.sensor_messages import joint_state_fields
from inertia_lab.ros.stamps import clock_reader
from inertia_lab.ros.state_file import StateFile

__all__ = ['GravitationalEstimatorNode', 'main']

_NS = 1_000_000_000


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
        self._state_failed = False
        self._continuity = GravitationalContinuity(
            self.session, round(float(p['time_jump_back_s']) * 1e9),
            clock_reader(self.get_clock()))
        self.create_subscription(JointState, '/drive_wheel/joint_states', self._on_joint,
                                 SENSOR_STREAM, raw=True)
        self._progress = ProgressReporter(self, Role.CONSUMER, ('/drive_wheel/joint_states',))
        self.create_subscription(String, '/transmission/gear', self._on_gear, LATCHED)
        self.create_subscription(Float64, '/rig/drop_mass', self._on_mass, LATCHED)
        self.create_timer(float(p['diagnostics_period_s']), self._diagnostics)
        self._time = LabTimeWatch(self, float(p['time_jump_back_s']),
                                  float(p['clock_stall_timeout_s']), self._on_time_jump,
                                  self._on_stall, lambda: self.session.messages,
                                  self._resolve_jump)
        if saved is not None:
            self._emit(self._continuity.resume(saved, str(self._state.path)))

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

    def _on_joint(self, raw: bytes) -> None:
        fields = joint_state_fields(raw)      # raw: the CDR fast path (ros.sensor_messages)
        try:
            if self._time.pending:
                self._time.dispatch()
            self._emit(self._continuity.on_sample(*fields))
        finally:    # after what it published: lab time goes on once the sample is handled
            self._progress.received('/drive_wheel/joint_states', fields[0] * _NS + fields[1])

    def _on_time_jump(self, kind: JumpKind, delta_ns: int) -> None:
        self._emit(self._continuity.clock_jumped(kind, delta_ns, time.monotonic()))

    def _resolve_jump(self) -> None:
        self._emit(self._continuity.resolve_jump(time.monotonic()))

    def _emit(self, outputs: Iterable[Output]) -> None:
        """Publish what the session and its continuity give, in their order."""
        for out in outputs:
            if isinstance(out, FitUpdate):
                self._publish_fit(out)
            elif isinstance(out, DropResult):
                self._publish_run(out)
            elif isinstance(out, Republish):
                self._publish_run(out.result, republish=True)
            elif isinstance(out, SaveState):
                self._save(out.state)
            elif isinstance(out, Notice):
                self._log(out)
            elif isinstance(out, DiagnosticsDue):
                self._diagnostics()

    def _log(self, notice: Notice) -> None:
        # one call site per severity: rclpy refuses a second severity from the same line
        if notice.level == NoticeLevel.ERROR:
            self.get_logger().error(notice.text)
        elif notice.level == NoticeLevel.WARNING:
            self.get_logger().warning(notice.text)
        else:
            self.get_logger().info(notice.text)

    def _save(self, state: dict[str, Any]) -> None:
        if not self._state.enabled:
            return
        try:
            self._state.save(state)
        except (OSError, TypeError, ValueError) as err:
            if not self._state_failed:
                self._state_failed = True
                self.get_logger().error(f'cannot write the state file: {err}')

    def _on_stall(self, stalled: bool) -> None:
        if stalled and self._time.stalled_s < self._time.stall_timeout_s + 0.5:
            self.get_logger().warning(self._time.text())
        elif not stalled:
            self.get_logger().info('lab time moves again')
        self._diagnostics()

    # -- outputs -----------------------------------------------------------------------------
    def _publish_fit(self, fit: FitUpdate) -> None:
        self._fit_pub.publish(fit_status(fit, self.session))
        eps = fit.eps_position if self._method is FitMethod.POSITION else fit.eps_velocity
        if eps is not None:
            self._eps_pub.publish(Float64(data=float(eps)))

    def _publish_run(self, r: DropResult, republish: bool = False) -> None:
        text = run_text(r, republish)
        log_outcome(self, r.valid, text)
        s, stamp = self.session, self.get_clock().now().to_msg()
        self._run_pub.publish(run_status(r, text))
        self._gears_pub.publish(gears_array(s, stamp))
        self._classical_pub.publish(classical_array(s, stamp))
        joint = joint_fit_status(s, r)
        if joint is not None:
            self._joint_pub.publish(joint)
            self._joint_gears_pub.publish(joint_fit_gears_array(s, stamp))

    def _diagnostics(self) -> None:
        values = self._time.values()
        values.update({k: str(v) for k, v in self._continuity.counts.items()})
        self._diag_pub.publish(estimator_status(self.session, self.get_clock().now().to_msg(),
                                                self._time.stalled, self._time.text(), values))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``gravitational_estimator``."""
    return run_node(GravitationalEstimatorNode, args, 'gravitational_estimator')


if __name__ == '__main__':
    raise SystemExit(main())
