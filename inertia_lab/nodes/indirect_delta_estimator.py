"""indirect_delta_estimator: δ(t) by Eq. 15 from the published starting-process signals only
(Alexa et al. 2020, Section 4, Fig. 11-12).

Subscribes ``/vehicle/traction_force``, ``/vehicle/resistance``, ``/vehicle/accel`` (matched
by header stamp), ``/vehicle/mass`` (M_a) and ``/vehicle/transmission`` (gear / shift /
lock-up changes stamped with their sample instant, for the shift mask). A sample is evaluated
once a sample :data:`LAG_S` later is complete (or, at the end of a run, after a lab second
without new ones), so that a transmission change published with it has arrived; samples are
evaluated in stamp order - one still lacking a signal, or a gap in the regular stamps, holds the
later ones back until a sample :data:`STALE_S` later has arrived (then the incomplete one is
dropped) - because the shift mask is a state machine over time (in a fast-running lab a
reliable sample lost on the wire arrives late, after later ones). All the work is done by
:class:`inertia_lab.estimation.indirect_delta.IndirectDeltaEstimator`.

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

from inertia_lab.estimation.indirect_delta import IndirectDeltaEstimator
from inertia_lab.params.vehicle import INDIRECT_DELTA_SPECS, indirect_delta_config_from
from inertia_lab.ros.diagnostics import status
from inertia_lab.ros.logging import log_outcome
from inertia_lab.lockstep import Role
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import ProgressReporter
from inertia_lab.ros.qos import LATCHED, SENSOR_STREAM, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stamps import stamp_to_ns

__all__ = ['IndirectDeltaEstimatorNode', 'main']

MAX_PENDING = 100_000       #: samples kept while waiting for /vehicle/mass or a partner topic
LAG_S = 0.5                 #: lab time a sample waits for late transmission changes (s)
#: The signals of Eq. 15, in slot order: F_t, R, dv/dt.
SIGNALS = ('/vehicle/traction_force', '/vehicle/resistance', '/vehicle/accel')
STALE_S = 10.0              #: lab time an incomplete sample holds the later ones back (s)


class IndirectDeltaEstimatorNode(Node):
    """ROS wrapper of :class:`IndirectDeltaEstimator`."""

    def __init__(self) -> None:
        super().__init__('indirect_delta_estimator')
        self._p = declare_and_resolve(self, INDIRECT_DELTA_SPECS)
        indirect_delta_config_from(self._p, 1.0)                # ConfigError: exit 2
        self.estimator: IndirectDeltaEstimator | None = None
        self._pending: dict[int, list[float | None]] = {}
        self._last: tuple[int, float] | None = None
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
        self._timeline: list[tuple[int, str, bool]] = []     # (stamp ns, gear, shifting)
        self._newest_ns = 0
        self._latest_ns = 0                 # newest stamp of any signal
        self._incomplete = 0
        self._done_ns: int | None = None    # stamp of the last sample evaluated
        self._period_ns: int | None = None  # shortest step between evaluated stamps
        self._idle_ticks = 0
        self._status_second = -1
        self.create_timer(1.0, self._tick)
        self._publish_status()

    def _on_mass(self, msg: Float64) -> None:
        if self.estimator is None:
            try:
                self.estimator = IndirectDeltaEstimator(
                    indirect_delta_config_from(self._p, float(msg.data)))
            except ValueError as err:
                log_outcome(self, False, f'/vehicle/mass refused: {err}')
                return
            log_outcome(self, True, f'M_a = {msg.data:g} kg')
            self._drain()

    def _on_transmission(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name != 'transmission':
                continue
            kv = {v.key: v.value for v in st.values}
            self._timeline.append((stamp_to_ns(msg.header.stamp), kv.get('gear', ''),
                                   kv.get('shifting') == 'True'))
            self._timeline.sort()

    def _state_at(self, ns: int) -> tuple[str | None, bool]:
        gear, shifting = None, False
        keep = 0
        for k, (t, g, sh) in enumerate(self._timeline):
            if t > ns:
                break
            gear, shifting, keep = g, sh, k
        del self._timeline[:keep]         # older changes are no longer needed
        return gear, shifting

    def _tick(self) -> None:
        self._idle_ticks += 1
        if self._idle_ticks >= 2:         # no new sample for a lab second: flush the rest
            self._drain(flush=True)
            self._publish_status()

    def _on_signal(self, msg, slot: int, value: float) -> None:  # type: ignore[no-untyped-def]
        ns = stamp_to_ns(msg.header.stamp)
        row = self._pending.setdefault(ns, [None, None, None])
        row[slot] = float(value)
        self._idle_ticks = 0
        self._latest_ns = max(self._latest_ns, ns)
        if None not in row:
            self._newest_ns = max(self._newest_ns, ns)
        if len(self._pending) > MAX_PENDING:
            self._pending.pop(min(self._pending))
        self._drain()
        second = ns // 1_000_000_000
        if second > self._status_second:
            # once per lab second of the samples' own stamps, not of a timer: the status at
            # an instant is the same however fast the lab runs
            self._status_second = second
            self._publish_status()
        self._progress.received(SIGNALS[slot], ns)   # after its results: lab time goes on

    def _drain(self, flush: bool = False) -> None:
        if self.estimator is None:
            return
        horizon = self._newest_ns - round(LAG_S * 1e9)
        stale = self._latest_ns - round(STALE_S * 1e9)
        for ns in sorted(self._pending):
            if ns > horizon and not flush:
                break
            row = self._pending[ns]
            gap = self._done_ns is not None and self._period_ns is not None and \
                ns - self._done_ns > 1.5 * self._period_ns
            if (None in row or gap) and not flush and ns > stale:
                break                         # a late sample may still come: keep the order
            if None in row:
                del self._pending[ns]
                self._incomplete += 1
                continue
            if self._done_ns is not None and ns > self._done_ns:
                step = ns - self._done_ns
                self._period_ns = step if self._period_ns is None else min(self._period_ns,
                                                                           step)
            self._done_ns = ns
            f_t, r, a = self._pending.pop(ns)
            gear, shifting = self._state_at(ns)
            p = self.estimator.update(ns * 1e-9, f_t, r, a, shifting,  # type: ignore[arg-type]
                                      gear)
            if p.delta is not None:
                self._delta_pub.publish(Float64(data=p.delta))
                self._last = (ns, p.delta)
        if self.estimator is not None and len(self.estimator.spans()) != self._spans_seen:
            self._publish_status()

    def _publish_status(self) -> None:
        est = self.estimator
        if est is None:
            self._status_pub.publish(status('indirect_delta', 'tracked_vehicle', 'warn',
                                            'waiting for /vehicle/mass', {}))
            return
        spans = est.spans()
        self._spans_seen = len(spans)
        values = {'valid_samples': est.valid, 'masked_samples': est.masked,
                  'last_delta': '' if self._last is None else repr(self._last[1]),
                  'last_stamp_ns': '' if self._last is None else self._last[0],
                  'incomplete_samples': self._incomplete,
                  'min_abs_accel_m_s2': est.config.min_abs_accel_m_s2,
                  'shift_guard_s': est.config.shift_guard_s,
                  'masked_spans': json.dumps([[s.start_s, s.end_s, s.reason, s.samples]
                                              for s in spans])}
        text = (f'δ = {self._last[1]:.4f} (Eq. 15), {len(spans)} masked spans'
                if self._last else f'no valid δ yet, {len(spans)} masked spans')
        self._status_pub.publish(status('indirect_delta', 'tracked_vehicle', 'ok', text, values))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``indirect_delta_estimator``."""
    return run_node(IndirectDeltaEstimatorNode, args, 'indirect_delta_estimator')


if __name__ == '__main__':
    raise SystemExit(main())
