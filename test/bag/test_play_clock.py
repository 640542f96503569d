"""The bag time of a playback (inertia_lab.bag.play_clock), without ROS: pause, resume, single
steps, rate and stop, with the answers of the player's services."""

from __future__ import annotations

import threading
import time

from inertia_lab.bag.play_clock import PlayClock

S = 1_000_000_000


def test_the_services_answer_and_a_paused_clock_stands_still() -> None:
    clock = PlayClock(5 * S, 1.0, True)
    assert clock.now() == 5 * S
    assert clock.pause() == (False, 'already paused')
    assert clock.resume() == (True, 'resumed')
    assert clock.resume() == (False, 'not paused')
    assert clock.play_next() == (False, 'not paused')
    assert clock.pause() == (True, 'paused')
    held = clock.now()
    time.sleep(0.01)
    assert clock.now() == held >= 5 * S


def test_play_next_lets_one_message_go_and_jumps_to_it() -> None:
    clock = PlayClock(0, 1.0, True)
    assert clock.play_next() == (True, 'next message')
    assert clock.wait_until(7 * S) is True                # at once: one step was asked
    assert clock.now() == 7 * S and clock.step == 0
    clock.stop()
    assert clock.play_next() == (False, 'not paused')
    assert clock.wait_until(8 * S) is False


def test_bag_time_runs_at_the_rate_and_stop_wakes_a_waiting_publisher() -> None:
    clock = PlayClock(0, 1000.0, False)
    started = time.monotonic()
    assert clock.wait_until(S // 2) is True               # 0.5 s of bag time at 1000x
    assert time.monotonic() - started < 0.4 and clock.now() >= S // 2
    clock.set_paused(True)
    clock.jump(0)
    assert clock.now() == 0
    result: list[bool] = []
    waiter = threading.Thread(target=lambda: result.append(clock.wait_until(S)))
    waiter.start()
    time.sleep(0.05)
    assert waiter.is_alive()                              # paused: it waits
    clock.stop()
    waiter.join(timeout=2.0)
    assert result == [False]
