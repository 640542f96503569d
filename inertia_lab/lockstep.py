"""Closed-loop lab time: how far /clock may advance, from what the lab reports (pure, no rclpy).

Every node that must not be outrun reports its progress on ``/lab/progress``
(:mod:`inertia_lab.ros.progress` carries a :class:`Report` as a DiagnosticStatus):

* a **producer** (a simulator) reports the lab time it has published every sample up to
  (``progress_ns``) and, per sample stream, the stamp of the last message it published;
* a **consumer** (the recorder, an estimator) reports, per stream it takes, the stamp of the
  last message it received;
* a **hold** (the campaign's operator) reports a lab instant the clock must not pass.

:class:`Lockstep` turns the latest reports into a limit: lab time may run ``lead_ns`` past the
instant up to which every producer has published and every consumer has received (the
*acknowledged* time), and never past a hold. The lab clock publishes at most that; the model is
Gazebo's and PX4 SITL's lockstep, with a lead so that a Python graph is not paced by one round
trip per sample.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

__all__ = ['Holder', 'Limit', 'Lockstep', 'Report', 'Role', 'parse_report', 'report_values']


class Role(enum.Enum):
    """What a participant's report means."""

    PRODUCER = 'producer'
    CONSUMER = 'consumer'
    HOLD = 'hold'


@dataclass(frozen=True)
class Report:
    """One participant's progress.

    Attributes:
        node: ROS node name.
        role: :class:`Role`.
        instance: Distinguishes a restarted process of the same node (e.g. its pid).
        progress_ns: Producer: lab time (ns) up to which every due sample is published
            (0: no lab time seen yet). Others: the node's lab time when it reported.
        streams: Sample topic → stamp (ns) of the last message published (producer) or
            received (consumer); None: none yet.
        hold_ns: Hold: the lab instant (ns) /clock must not pass; None: no hold.
        leaving: The node is shutting down; forget it.
    """

    node: str
    role: Role
    instance: str = ''
    progress_ns: int = 0
    streams: Mapping[str, int | None] = field(default_factory=dict)
    hold_ns: int | None = None
    leaving: bool = False


_PROGRESS, _HOLD, _INSTANCE, _LEAVING = 'progress_ns', 'hold_ns', 'instance', 'leaving'


def report_values(report: Report) -> list[tuple[str, str]]:
    """The report's key/value pairs (the DiagnosticStatus ``values``; streams keyed by topic)."""
    pairs = [(_INSTANCE, report.instance), (_PROGRESS, str(int(report.progress_ns)))]
    if report.hold_ns is not None:
        pairs.append((_HOLD, str(int(report.hold_ns))))
    if report.leaving:
        pairs.append((_LEAVING, 'true'))
    pairs.extend((topic, '' if stamp is None else str(int(stamp)))
                 for topic, stamp in report.streams.items())
    return pairs


def parse_report(node: str, role: str, values: Iterable[tuple[str, str]]) -> Report:
    """Inverse of :func:`report_values`; ValueError for a role or number that is not one."""
    kinds = {r.value: r for r in Role}
    if role not in kinds:
        raise ValueError(f'unknown role {role!r} in the progress report of {node!r}')
    items = dict(values)
    streams = {k: (int(v) if v != '' else None) for k, v in items.items() if k.startswith('/')}
    hold = items.get(_HOLD)
    return Report(node=node, role=kinds[role], instance=items.get(_INSTANCE, ''),
                  progress_ns=int(items.get(_PROGRESS, '0') or 0), streams=streams,
                  hold_ns=int(hold) if hold not in (None, '') else None,
                  leaving=items.get(_LEAVING) == 'true')


@dataclass
class _Participant:
    report: Report
    joined_ns: int            # the clock's lab time when this instance first reported
    seen_wall_s: float        # wall time (monotonic s) of its latest report
    restarted: bool = False   # an earlier instance of the node reported before this one


@dataclass(frozen=True)
class Holder:
    """Who limits lab time: ``node`` and why (``what``: 'progress', a topic, or 'hold')."""

    node: str
    what: str
    at_ns: int


@dataclass(frozen=True)
class Limit:
    """The result of :meth:`Lockstep.limit`.

    Attributes:
        acked_ns: Lab time up to which every producer has published and every consumer has
            received (None: nobody to wait for, the clock runs open loop).
        hold_ns: The earliest hold (None: none).
        holder: The participant that sets the limit (None when nothing limits).
    """

    acked_ns: int | None
    hold_ns: int | None
    holder: Holder | None

    def cap_ns(self, lead_ns: int) -> int | None:
        """The latest lab time /clock may show: acknowledged + ``lead_ns``, never past a hold
        (None: no limit)."""
        caps = [c for c in (None if self.acked_ns is None else self.acked_ns + lead_ns,
                            self.hold_ns) if c is not None]
        return min(caps) if caps else None


class Lockstep:
    """The latest report of every participant, and the limit they set on lab time."""

    def __init__(self) -> None:
        self._participants: dict[str, _Participant] = {}
        self._departed: set[str] = set()      # nodes that left or were forgotten

    def update(self, report: Report, clock_ns: int, wall_s: float) -> bool:
        """Take ``report`` (``clock_ns``: the clock's lab time now; ``wall_s``: monotonic wall
        seconds). Return True if the participant is new (or a new instance)."""
        old = self._participants.get(report.node)
        if report.leaving:
            if old is not None and old.report.instance == report.instance:
                del self._participants[report.node]
                self._departed.add(report.node)
            return False
        if old is None or old.report.instance != report.instance:
            again = old is not None or report.node in self._departed
            self._participants[report.node] = _Participant(report, clock_ns, wall_s,
                                                           restarted=again)
            return True
        old.report, old.seen_wall_s = report, wall_s
        return False

    def forget(self, node: str) -> None:
        """Drop ``node`` (gone from the graph)."""
        if self._participants.pop(node, None) is not None:
            self._departed.add(node)

    def nodes(self) -> dict[str, Report]:
        """Node name → latest report."""
        return {name: p.report for name, p in self._participants.items()}

    def silent_s(self, wall_s: float) -> dict[str, float]:
        """Node name → wall seconds since its latest report."""
        return {name: wall_s - p.seen_wall_s for name, p in self._participants.items()}

    def limit(self, lead_ns: int = 0, started_only: bool = False) -> Limit:
        """The acknowledged lab time, the earliest hold, and who sets the tighter of the two
        caps (acknowledged + ``lead_ns``, hold).

        ``started_only``: a producer that has seen no lab time yet acknowledges nothing (just
        before where it joined) instead of where it joined: what an operator holding lab time
        waits on, so that it does not move on before a simulator it has just started has
        published at the held instant (its first sample is then there, whenever it heard of
        /clock). The clock itself takes the producer's joining instant, so that a node that
        is slow to hear of /clock does not stop the lab.
        """
        candidates: list[Holder] = []
        last_published: dict[str, list[int]] = {}
        restarted: dict[str, int] = {}   # topic -> when a restarted producer of it rejoined
        holds: list[Holder] = []
        for name, p in self._participants.items():
            r = p.report
            if r.role is Role.PRODUCER:
                # before its first lab time a producer has published nothing that could be
                # missed: it may hold the clock at most one lead past where it joined
                unstarted = p.joined_ns - 1 if started_only else p.joined_ns
                candidates.append(Holder(name, 'progress', r.progress_ns or unstarted))
                for topic, stamp in r.streams.items():
                    if stamp is not None:
                        last_published.setdefault(topic, []).append(stamp)
                    if p.restarted:
                        restarted[topic] = max(p.joined_ns, restarted.get(topic, p.joined_ns))
            elif r.role is Role.HOLD and r.hold_ns is not None:
                holds.append(Holder(name, 'hold', r.hold_ns))
        for name, p in self._participants.items():
            r = p.report
            if r.role is not Role.CONSUMER:
                continue
            for topic, stamp in r.streams.items():
                sent = last_published.get(topic)
                if not sent:
                    continue
                if stamp is None or stamp < restarted.get(topic, -1):
                    # nothing received yet, or only what a restarted simulator's predecessor
                    # sent before it (what went out before the consumer matched cannot come,
                    # such as the successor's first samples): it holds lab time where it
                    # joined or, later, where it last reported
                    candidates.append(Holder(name, topic, max(p.joined_ns, r.progress_ns)))
                elif stamp < max(sent):
                    candidates.append(Holder(name, topic, stamp))
        acked = min(candidates, key=lambda h: h.at_ns) if candidates else None
        hold = min(holds, key=lambda h: h.at_ns) if holds else None
        holder = acked if hold is None or (
            acked is not None and acked.at_ns + lead_ns < hold.at_ns) else hold
        return Limit(acked.at_ns if acked else None, hold.at_ns if hold else None, holder)
