"""lab_clock: drives /clock; lab time never runs ahead of the lab.

Closed loop (``closed_loop``, the default): every simulator reports on ``/lab/progress`` the lab
time it has published every sample up to, every consumer that must not lose data (the
recorder, the estimators) the last sample it received, and the campaign's operator the instant
it wants lab time held at (:mod:`inertia_lab.lockstep`, :mod:`inertia_lab.ros.progress`).
/clock advances at most ``max_lead_s`` past what they have all acknowledged, never past a
hold, and no faster than ``speed_factor`` × wall time (a ceiling; 0 = as fast as the lab can
go). With nobody reporting it runs open loop at ``speed_factor``, as does ``closed_loop:
false``. A participant drops out when it says it is leaving or its node leaves the graph.

It runs on wall time itself and checks at ``publish_rate_hz`` (wall); it also publishes at once
when a report lets lab time go a step further. Every other lab node runs with
``use_sim_time:=true``. Services ~/start and ~/pause hold and resume lab time (the campaign
starts it once the recorder is subscribed). Once per wall second while it runs it publishes
its state on /diagnostics: lab time, who holds it and for how long each participant has been
silent.
"""

from __future__ import annotations

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from inertia_lab.errors import ConfigError
from inertia_lab.lockstep import Limit, Lockstep
from inertia_lab.params.nodes import CLOCK_SPECS
from inertia_lab.ros.diagnostics import diagnostic_array, status
from inertia_lab.ros.parameters import declare_and_resolve
from inertia_lab.ros.progress import PROGRESS, PROGRESS_TOPIC, forget_gone, report_from_msg
from inertia_lab.ros.qos import CLOCK, STATUS
from inertia_lab.ros.runner import run_node
from inertia_lab.ros.stamps import ns_to_stamp

__all__ = ['LabClockNode', 'main']

#: Wall seconds between two looks at the graph for participants that are gone.
GRAPH_CHECK_S = 0.5
#: A report publishes at once when lab time may move at least max_lead_s / this.
MIN_STEP_DIVISOR = 5
#: Ticks without progress after which the held lab time is published again.
REPEAT_TICKS = 10


class LabClockNode(Node):
    """Publishes lab time: ``min(ceiling, acknowledged + lead, hold)``."""

    def __init__(self) -> None:
        super().__init__('lab_clock')
        p = declare_and_resolve(self, CLOCK_SPECS)
        if self.get_parameter('use_sim_time').value:
            raise ConfigError("parameter 'use_sim_time' must be false: lab_clock is the "
                              'clock source and runs on wall time')
        self._speed = float(p['speed_factor'])
        self._closed = bool(p['closed_loop'])
        self._lead_ns = round(float(p['max_lead_s']) * 1e9)
        self._silent_warn_s = float(p['silent_warn_s'])
        self._tick_s = 1.0 / float(p['publish_rate_hz'])
        start = float(p['start_time_s'])
        self._lab_ns = time.time_ns() if start < 0 else round(start * 1e9)
        self._ceiling_ns = self._lab_ns
        self._running = not bool(p['start_paused'])
        self._published = False
        self._idle_ticks = 0
        # While held nothing is published: a node started meanwhile has no lab time yet and
        # produces no sample before the recorder is connected to it.
        self._last_wall = time.monotonic_ns()
        self._lockstep = Lockstep()
        self._limit = Limit(None, None, None)
        self._pub = self.create_publisher(Clock, '/clock', CLOCK)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', STATUS)
        self._speed_spec = next(spec for spec in CLOCK_SPECS if spec.name == 'speed_factor')
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/pause', self._on_pause)
        self.create_subscription(DiagnosticStatus, PROGRESS_TOPIC, self._on_report, PROGRESS)
        self.create_timer(self._tick_s, self._tick)
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(GRAPH_CHECK_S, self._forget_gone, clock=steady)
        self.create_timer(1.0, self._diagnostics, clock=steady)

    # -- lab time ----------------------------------------------------------------------------
    def _target_ns(self) -> int:
        target = self._ceiling_ns if self._speed > 0 else math.inf
        if self._closed:
            cap = self._limit.cap_ns(self._lead_ns)
            if cap is not None:
                target = min(target, cap)
        if self._speed <= 0 and target == math.inf:
            target = self._lab_ns + self._lead_ns      # nobody to follow: one lead a tick
        return int(max(self._lab_ns, target))

    def _advance_ceiling(self) -> None:
        wall = time.monotonic_ns()
        if self._running and self._speed > 0:
            # a ceiling, not a schedule: time lost while the lab was slow is not made up
            slack = round(2 * self._speed * self._tick_s * 1e9)     # two ticks, no burst
            self._ceiling_ns = min(self._ceiling_ns + round((wall - self._last_wall)
                                                            * self._speed),
                                   self._lab_ns + slack)
        self._last_wall = wall

    def _publish(self, force: bool = False) -> None:
        target = self._target_ns()
        if target > self._lab_ns or force or not self._published:
            self._lab_ns = target
            self._ceiling_ns = max(self._ceiling_ns, target)
            self._pub.publish(Clock(clock=ns_to_stamp(self._lab_ns)))
            self._published = True
            self._idle_ticks = 0

    def _tick(self) -> None:
        self._advance_ceiling()
        if self._running:
            self._idle_ticks += 1
            # held: the same time again now and then, for a node that has just subscribed
            self._publish(force=self._idle_ticks >= REPEAT_TICKS)

    def _on_report(self, msg: DiagnosticStatus) -> None:
        try:
            report = report_from_msg(msg)
        except ValueError as err:
            self.get_logger().warning(f'bad progress report ignored: {err}')
            return
        if self._lockstep.update(report, self._lab_ns, time.monotonic()):
            self.get_logger().info(f'{report.node} ({report.role.value}) takes part in lab '
                                   'time')
            if self._running:
                self._publish(force=True)       # its first lab time, now
        self._limit = self._lockstep.limit(self._lead_ns)
        if not self._running or not self._closed:
            return
        self._advance_ceiling()
        # a step is free: publish now rather than at the next tick (at most one round trip of
        # the lab per step, so the lab's own pace sets the step, down to a fifth of the lead)
        if self._target_ns() - self._lab_ns >= self._lead_ns // MIN_STEP_DIVISOR:
            self._publish()

    def _forget_gone(self) -> None:
        for name in forget_gone(self, self._lockstep, time.monotonic(), GRAPH_CHECK_S):
            self.get_logger().info(f'{name} left the graph: lab time no longer waits for it')
        self._limit = self._lockstep.limit(self._lead_ns)

    # -- parameters and services -------------------------------------------------------------
    def _on_set_parameters(self, params):  # type: ignore[no-untyped-def]
        for param in params:
            if param.name != 'speed_factor':
                return SetParametersResult(
                    successful=False, reason=f"'{param.name}' can only be set at start")
            try:
                speed = float(self._speed_spec.check(param.value))
            except ConfigError as err:
                return SetParametersResult(successful=False, reason=str(err))
            self._advance_ceiling()     # the ceiling so far at the old speed
            self._speed = speed
        return SetParametersResult(successful=True)

    def _on_start(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self._advance_ceiling()
        self._running = True
        self._publish(force=True)
        speed = 'as fast as the lab goes' if self._speed <= 0 else f'at most {self._speed:g}x'
        res.success, res.message = True, f'lab time running {speed}'
        return res

    def _on_pause(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self._tick()                # the last tick: every node sees the held time
        self._running = False
        res.success, res.message = True, 'lab time held'
        return res

    def _diagnostics(self) -> None:
        if not self._running:
            return      # held: nothing to say, and a launcher waits for the recorder to settle
        limit, silent = self._limit, self._lockstep.silent_s(time.monotonic())
        holder = limit.holder
        at_cap = self._closed and self._running and holder is not None and \
            limit.cap_ns(self._lead_ns) is not None and \
            self._lab_ns >= limit.cap_ns(self._lead_ns)  # type: ignore[operator]
        mute = sorted(n for n, s in silent.items() if s > self._silent_warn_s)
        level = 'warn' if at_cap and holder is not None and holder.node in mute else 'ok'
        held = f'held by {holder.node} ({holder.what})' if at_cap and holder else ''
        text = ('running' if self._running else 'paused') + (f', {held}' if held else '')
        if mute:
            text += '; silent: ' + ', '.join(f'{n} {silent[n]:.1f} s' for n in mute)
        self._diag_pub.publish(diagnostic_array(ns_to_stamp(self._lab_ns), status(
            'lab_clock', 'lab_clock', level, text,
            {'lab_time_ns': self._lab_ns, 'running': self._running,
             'speed_factor': self._speed, 'closed_loop': self._closed,
             'acked_ns': '' if limit.acked_ns is None else limit.acked_ns,
             'hold_ns': '' if limit.hold_ns is None else limit.hold_ns,
             'held_by': holder.node if at_cap and holder else '',
             'held_on': holder.what if at_cap and holder else '',
             'participants': ','.join(sorted(silent)),
             'silent_s': ','.join(f'{n}={silent[n]:.1f}' for n in sorted(silent))})))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``lab_clock``."""
    return run_node(LabClockNode, args, 'lab_clock')


if __name__ == '__main__':
    raise SystemExit(main())
