"""indirect_delta_estimator: δ(t) by Eq. 15 from the published starting-process signals only
(Alexa et al. 2020, Section 4, Fig. 11-12).

Subscribes ``/vehicle/traction_force``, ``/vehicle/resistance``, ``/vehicle/accel`` (matched
by header stamp), ``/vehicle/mass`` (M_a) and ``/vehicle/transmission`` (gear / shift /
lock-up changes stamped with their sample instant, for the shift mask). The samples are lined up
and evaluated in stamp order by :class:`inertia_lab.estimation.indirect_join.IndirectDeltaJoin`
(see there for when a sample is evaluated), the same join ``inertia-lab report`` runs on the
bag; after a lab second without new samples the rest is evaluated (the end of a run).

Publishes ``/estimates/indirect_delta/delta`` (std_msgs/Float64) for every valid sample and
nothing at a masked one; ``/estimates/indirect_delta/status`` (DiagnosticStatus, latched) with
the counts and the masked spans, whenever a span opens or closes and once per lab second.
"""

from __future__ import annotations

import json

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Float64

from inertia_lab.estimation.indirect_join import IndirectDeltaJoin
from inertia_lab.lockstep import Role
from inertia_lab.params.vehicle import INDIRECT_DELTA_SPECS, indirect_delta_config_from
from inertia_lab.ros.diagnostics import status
from inertia_lab.ros.logging import log_outcome
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import ProgressReporter
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stamps import stamp_to_ns
from inertia_lab.ros.starting_messages import transmission_changes

__all__ = ['IndirectDeltaEstimatorNode', 'main']

#: The signals of Eq. 15, in slot order: F_t, R, dv/dt.
SIGNALS = ('/vehicle/traction_force', '/vehicle/resistance', '/vehicle/accel')


class IndirectDeltaEstimatorNode(Node):
    """ROS wrapper of :class:`IndirectDeltaJoin`."""

    def __init__(self) -> None:
        super().__init__('indirect_delta_estimator')
        p = declare_and_resolve(self, INDIRECT_DELTA_SPECS)
        indirect_delta_config_from(p, 1.0)                      # ConfigError: exit 2
        self.join = IndirectDeltaJoin(p['min_abs_accel_m_s2'], p['shift_guard_s'])
        self._spans_seen = 0
        self._delta_pub = self.create_publisher(Float64, '/estimates/indirect_delta/delta',
                                                STATUS)
        self._status_pub = self.create_publisher(DiagnosticStatus,
                                                 '/estimates/indirect_delta/status', LATCHED)
        self.create_subscription(WrenchStamped, SIGNALS[0],
                                 lambda m: self._on_signal(m, 0, m.wrench.force.x),
                                 SENSOR_STREAM)
        self.create_subscription(WrenchStamped, SIGNALS[1],
                                 lambda m: self._on_signal(m, 1, m.wrench.force.x),
                                 SENSOR_STREAM)
        self.create_subscription(AccelStamped, SIGNALS[2],
                                 lambda m: self._on_signal(m, 2, m.accel.linear.x),
                                 SENSOR_STREAM)
        self.create_subscription(Float64, '/vehicle/mass', self._on_mass, LATCHED)
        self._progress = ProgressReporter(self, Role.CONSUMER, SIGNALS)
        self.create_subscription(DiagnosticArray, '/vehicle/transmission',
                                 self._on_transmission, STATUS)
        self._idle_ticks = 0
        self._status_second = -1
        self.create_timer(1.0, self._tick)
        self._publish_status()

    def _on_mass(self, msg: Float64) -> None:
        try:
            taken = self.join.set_mass(msg.data)
        except ValueError as err:
            log_outcome(self, False, f'/vehicle/mass refused: {err}')
            return
        if taken:
            log_outcome(self, True, f'M_a = {msg.data:g} kg')
            self._drain()

    def _on_transmission(self, msg: DiagnosticArray) -> None:
        for stamp_ns, gear, shifting, _locked in transmission_changes(msg):
            self.join.add_transmission(stamp_ns, gear, shifting)

    def _tick(self) -> None:
        self._idle_ticks += 1
        if self._idle_ticks >= 2:         # no new sample for a lab second: flush the rest
            self._drain(flush=True)
            self._publish_status()

    def _on_signal(self, msg: WrenchStamped | AccelStamped, slot: int, value: float) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        self.join.add_signal(slot, ns, value)
        self._idle_ticks = 0
        self._drain()
        second = ns // 1_000_000_000
        if second > self._status_second:
            # once per lab second of the samples' own stamps, not of a timer: the status at
            # an instant is the same however fast the lab runs
            self._status_second = second
            self._publish_status()
        self._progress.received(SIGNALS[slot], ns)   # after its results: lab time goes on

    def _drain(self, flush: bool = False) -> None:
        for joined in self.join.drain(flush):
            if joined.point.delta is not None:
                self._delta_pub.publish(Float64(data=joined.point.delta))
        est = self.join.estimator
        if est is not None and len(est.spans()) != self._spans_seen:
            self._publish_status()

    def _publish_status(self) -> None:
        est, last = self.join.estimator, self.join.last
        if est is None:
            self._status_pub.publish(status('indirect_delta', 'tracked_vehicle', 'warn',
                                            'waiting for /vehicle/mass', {}))
            return
        spans = est.spans()
        self._spans_seen = len(spans)
        values = {'valid_samples': est.valid, 'masked_samples': est.masked,
                  'last_delta': '' if last is None else repr(last[1]),
                  'last_stamp_ns': '' if last is None else last[0],
                  'incomplete_samples': self.join.incomplete,
                  'min_abs_accel_m_s2': est.config.min_abs_accel_m_s2,
                  'shift_guard_s': est.config.shift_guard_s,
                  'masked_spans': json.dumps([[s.start_s, s.end_s, s.reason, s.samples]
                                              for s in spans])}
        text = (f'δ = {last[1]:.4f} (Eq. 15), {len(spans)} masked spans'
                if last else f'no valid δ yet, {len(spans)} masked spans')
        self._status_pub.publish(status('indirect_delta', 'tracked_vehicle', 'ok', text, values))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``indirect_delta_estimator``."""
    return run_node(IndirectDeltaEstimatorNode, args, 'indirect_delta_estimator')


if __name__ == '__main__':
    raise SystemExit(main())
