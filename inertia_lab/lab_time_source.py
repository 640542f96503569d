"""The lab's time source: when ``lab_clock`` publishes /clock and what (pure, no rclpy).

:class:`LabClock` holds lab time and moves it to ``min(ceiling, acknowledged + lead, hold)``:

* the *ceiling* follows wall time at ``speed`` (0: none; a ceiling, not a schedule: time lost
  while the lab was slow is not made up, and it never runs more than two ticks ahead);
* *acknowledged + lead* and the *hold* come from the participants' progress reports
  (:class:`~inertia_lab.lockstep.Lockstep`) when the clock runs closed loop;
* with no ceiling and nobody to follow it moves one lead per tick.

Wall time comes in as arguments (``wall_ns`` from ``time.monotonic_ns()``, ``wall_s`` from
``time.monotonic()``); every method that may move lab time returns the instant to publish
(ns), or None when nothing is due.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inertia_lab.lockstep import Limit, Lockstep, Report

__all__ = ['MIN_STEP_DIVISOR', 'REPEAT_TICKS', 'ClockStatus', 'LabClock']

#: A report publishes at once when lab time may move at least max_lead_s / this.
MIN_STEP_DIVISOR = 5
#: Ticks without progress after which the held lab time is published again.
REPEAT_TICKS = 10


@dataclass(frozen=True)
class ClockStatus:
    """What the clock tells on /diagnostics: level 'ok' or 'warn', a line, its key/values."""

    level: str
    text: str
    values: dict[str, object]


class LabClock:
    """Lab time from the wall clock, the speed ceiling and the lab's progress reports.

    Args:
        start_ns: Lab time to start at (ns).
        speed: Ceiling, lab seconds per wall second (0: none, as fast as the lab goes).
        closed_loop: Follow the progress reports (else open loop at ``speed``).
        lead_ns: How far lab time may run past the acknowledged instant (ns).
        tick_s: Wall seconds between two ticks.
        running: Start running (else held until :meth:`start`).
        wall_ns: Wall time now (monotonic ns).
    """

    def __init__(self, start_ns: int, speed: float, closed_loop: bool, lead_ns: int,
                 tick_s: float, running: bool, wall_ns: int) -> None:
        self.lab_ns = int(start_ns)
        self.speed = float(speed)
        self.closed_loop = bool(closed_loop)
        self.lead_ns = int(lead_ns)
        self.tick_s = float(tick_s)
        self.running = bool(running)
        self.lockstep = Lockstep()
        self.limit = Limit(None, None, None)
        self._ceiling_ns = self.lab_ns
        self._published = False
        self._idle_ticks = 0
        # While held nothing is published: a node started meanwhile has no lab time yet and
        # produces no sample before the recorder is connected to it.
        self._last_wall = int(wall_ns)

    # -- lab time ----------------------------------------------------------------------------
    def target_ns(self) -> int:
        """The latest lab time the clock may show now (ns)."""
        target: float = self._ceiling_ns if self.speed > 0 else math.inf
        if self.closed_loop:
            cap = self.limit.cap_ns(self.lead_ns)
            if cap is not None:
                target = min(target, cap)
        if self.speed <= 0 and target == math.inf:
            target = self.lab_ns + self.lead_ns      # nobody to follow: one lead a tick
        return int(max(self.lab_ns, target))

    def advance_ceiling(self, wall_ns: int) -> None:
        """Move the speed ceiling on to wall time ``wall_ns``."""
        if self.running and self.speed > 0:
            # a ceiling, not a schedule: time lost while the lab was slow is not made up
            slack = round(2 * self.speed * self.tick_s * 1e9)     # two ticks, no burst
            self._ceiling_ns = min(self._ceiling_ns + round((wall_ns - self._last_wall)
                                                            * self.speed),
                                   self.lab_ns + slack)
        self._last_wall = wall_ns

    def publish(self, force: bool = False) -> int | None:
        """Move lab time to the target; the instant to publish if it moved (or ``force``, or
        nothing was published yet)."""
        target = self.target_ns()
        if target > self.lab_ns or force or not self._published:
            self.lab_ns = target
            self._ceiling_ns = max(self._ceiling_ns, target)
            self._published = True
            self._idle_ticks = 0
            return self.lab_ns
        return None

    def tick(self, wall_ns: int) -> int | None:
        """One tick of the wall-clock timer; held, the same time again every
        :data:`REPEAT_TICKS` (for a node that has just subscribed)."""
        self.advance_ceiling(wall_ns)
        if not self.running:
            return None
        self._idle_ticks += 1
        return self.publish(force=self._idle_ticks >= REPEAT_TICKS)

    def report(self, report: Report, wall_ns: int, wall_s: float) -> tuple[bool, list[int]]:
        """A progress report: (the participant is new, the instants to publish, in order)."""
        out: list[int] = []
        new = self.lockstep.update(report, self.lab_ns, wall_s)
        if new and self.running:
            out.append(self._forced())                  # its first lab time, now
        self.limit = self.lockstep.limit(self.lead_ns)
        if not self.running or not self.closed_loop:
            return new, out
        self.advance_ceiling(wall_ns)
        # a step is free: publish now rather than at the next tick (at most one round trip of
        # the lab per step, so the lab's own pace sets the step, down to a fifth of the lead)
        if self.target_ns() - self.lab_ns >= self.lead_ns // MIN_STEP_DIVISOR:
            step = self.publish()
            if step is not None:
                out.append(step)
        return new, out

    def _forced(self) -> int:
        out = self.publish(force=True)
        assert out is not None                          # a forced publish always publishes
        return out

    def participants_changed(self) -> None:
        """The participants changed outside a report (some were forgotten)."""
        self.limit = self.lockstep.limit(self.lead_ns)

    # -- control -----------------------------------------------------------------------------
    def set_speed(self, speed: float, wall_ns: int) -> None:
        """A new ceiling; the one so far at the old speed."""
        self.advance_ceiling(wall_ns)
        self.speed = float(speed)

    def start(self, wall_ns: int) -> int:
        """Run; the instant to publish now."""
        self.advance_ceiling(wall_ns)
        self.running = True
        return self._forced()

    def pause(self, wall_ns: int) -> int | None:
        """Hold after a last tick (every node sees the held time); what that tick publishes."""
        out = self.tick(wall_ns)
        self.running = False
        return out

    def status(self, wall_s: float, silent_warn_s: float) -> ClockStatus:
        """Lab time, who holds it, the silent participants (WARN when a silent one holds it)."""
        limit, silent = self.limit, self.lockstep.silent_s(wall_s)
        holder = limit.holder
        cap = limit.cap_ns(self.lead_ns)
        at_cap = self.closed_loop and self.running and holder is not None and \
            cap is not None and self.lab_ns >= cap
        mute = sorted(n for n, s in silent.items() if s > silent_warn_s)
        level = 'warn' if at_cap and holder is not None and holder.node in mute else 'ok'
        held = f'held by {holder.node} ({holder.what})' if at_cap and holder else ''
        text = ('running' if self.running else 'paused') + (f', {held}' if held else '')
        if mute:
            text += '; silent: ' + ', '.join(f'{n} {silent[n]:.1f} s' for n in mute)
        return ClockStatus(level, text, {
            'lab_time_ns': self.lab_ns, 'running': self.running,
            'speed_factor': self.speed, 'closed_loop': self.closed_loop,
            'acked_ns': '' if limit.acked_ns is None else limit.acked_ns,
            'hold_ns': '' if limit.hold_ns is None else limit.hold_ns,
            'held_by': holder.node if at_cap and holder else '',
            'held_on': holder.what if at_cap and holder else '',
            'participants': ','.join(sorted(silent)),
            'silent_s': ','.join(f'{n}={silent[n]:.1f}' for n in sorted(silent))})
