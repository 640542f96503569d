"""LabClock: lab time from the wall clock, the speed ceiling and the progress reports."""

from __future__ import annotations

from inertia_lab.lab_time_source import REPEAT_TICKS, LabClock
from inertia_lab.lockstep import Report, Role

S = 1_000_000_000
T0 = 1000 * S
LEAD = 2 * S
TICK_S = 0.01


def clock(speed: float = 0.0, running: bool = True, closed: bool = True) -> LabClock:
    return LabClock(T0, speed, closed, LEAD, TICK_S, running, wall_ns=0)


def producer(progress_ns: int, node: str = 'rs38_encoder') -> Report:
    return Report(node, Role.PRODUCER, 'a', progress_ns, {'/drive_wheel/joint_states': None})


def hold(at_ns: int) -> Report:
    return Report('campaign_operator', Role.HOLD, 'b', 0, {}, hold_ns=at_ns)


def test_the_first_tick_publishes_the_start_and_a_held_clock_nothing() -> None:
    c = clock()
    assert c.tick(1) == T0 + LEAD                 # nobody to follow: one lead a tick
    held = clock(running=False)
    assert held.tick(1) is None and held.lab_ns == T0


def test_the_speed_ceiling_follows_wall_time_and_never_runs_two_ticks_ahead() -> None:
    c = clock(speed=60.0, closed=False)
    assert c.tick(0) == T0                        # nothing published yet: the start
    assert c.tick(TICK_S * S // 1) == T0 + round(60 * TICK_S * S)
    # a long wall pause is not made up: at most two ticks of lab time at once
    out = c.tick(10 * S)
    assert out == T0 + round(60 * TICK_S * S) + round(2 * 60 * TICK_S * S)


def test_closed_loop_lab_time_stops_one_lead_past_the_slowest_producer() -> None:
    c = clock()
    new, out = c.report(producer(T0 + S), wall_ns=1, wall_s=0.0)
    # its first lab time at once (the limit before it), then the step it allows
    assert new and out == [T0 + LEAD, T0 + S + LEAD]
    assert c.tick(2) is None                     # held there: nothing new to publish
    new, out = c.report(producer(T0 + 3 * S), wall_ns=3, wall_s=0.1)
    assert not new and out == [T0 + 3 * S + LEAD]


def test_a_small_step_waits_for_the_tick_and_a_hold_caps_exactly() -> None:
    c = clock()
    c.report(producer(T0), wall_ns=1, wall_s=0.0)
    _, out = c.report(producer(T0 + LEAD // 10), wall_ns=2, wall_s=0.0)
    assert out == []                             # less than a fifth of the lead: the tick's
    assert c.tick(3) == T0 + LEAD + LEAD // 10
    c.report(hold(T0 + LEAD + LEAD // 5), wall_ns=4, wall_s=0.0)
    c.report(producer(T0 + 10 * S), wall_ns=5, wall_s=0.0)
    assert c.tick(6) == T0 + LEAD + LEAD // 5    # up to the hold
    assert c.tick(7) is None and c.lab_ns == T0 + LEAD + LEAD // 5     # never past it


def test_held_time_is_published_again_every_repeat_ticks() -> None:
    c = clock()
    c.report(producer(T0), wall_ns=1, wall_s=0.0)
    sent = [c.tick(2 + k) for k in range(3 * REPEAT_TICKS)]
    assert [k for k, x in enumerate(sent) if x is not None] == \
        [REPEAT_TICKS - 1, 2 * REPEAT_TICKS - 1, 3 * REPEAT_TICKS - 1]
    assert {x for x in sent if x is not None} == {T0 + LEAD}


def test_pause_start_and_speed_changes() -> None:
    c = clock(speed=10.0, closed=False)
    c.tick(0)
    assert c.pause(S // 100) == T0 + S // 10 and not c.running
    assert c.tick(S) is None and c.lab_ns == T0 + S // 10
    assert c.start(2 * S) == T0 + S // 10        # no lab time made up for the pause
    c.set_speed(0.0, 2 * S)
    assert c.tick(3 * S) == T0 + S // 10 + LEAD


def test_the_status_names_a_silent_holder() -> None:
    c = clock()
    c.report(producer(T0), wall_ns=1, wall_s=0.0)
    st = c.status(wall_s=0.5, silent_warn_s=2.0)
    assert st.level == 'ok' and st.values['held_by'] == 'rs38_encoder'
    st = c.status(wall_s=5.0, silent_warn_s=2.0)
    assert st.level == 'warn' and 'silent: rs38_encoder 5.0 s' in st.text
    assert st.values['participants'] == 'rs38_encoder'
