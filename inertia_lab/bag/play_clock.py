"""The bag time of a playback (``inertia-lab bag play``) as a function of wall time: rate,
pause, single steps and jumps. No rclpy: the player's services only call it."""

from __future__ import annotations

import threading
import time

__all__ = ['PlayClock']


class PlayClock:
    """Bag time (int ns) as a function of wall time: rate, pause, jumps.

    The publishing thread waits on it (:meth:`wait_until`); the services pause, resume and
    step it from another thread (:meth:`pause`, :meth:`resume`, :meth:`play_next`: each gives
    the service's (success, message)).
    """

    def __init__(self, start_ns: int, rate: float, paused: bool) -> None:
        """Bag time ``start_ns`` now; running at ``rate`` unless ``paused``."""
        self.rate = rate
        self.cv = threading.Condition()
        self._anchor_bag = start_ns
        self._anchor_wall = time.monotonic()
        self.paused = paused
        self.stopped = False
        self.step = 0                       # play_next requests pending

    def now(self) -> int:
        """Current bag time (ns)."""
        if self.paused:
            return self._anchor_bag
        return self._anchor_bag + int((time.monotonic() - self._anchor_wall) * self.rate * 1e9)

    def jump(self, bag_ns: int) -> None:
        """Bag time is ``bag_ns`` now."""
        with self.cv:
            self._anchor_bag, self._anchor_wall = bag_ns, time.monotonic()
            self.cv.notify_all()

    def set_paused(self, paused: bool) -> bool:
        """Pause or resume; return False if it already was so."""
        with self.cv:
            if paused == self.paused:
                return False
            now = self.now()
            self.paused = paused
            self._anchor_bag, self._anchor_wall = now, time.monotonic()
            self.cv.notify_all()
            return True

    def pause(self) -> tuple[bool, str]:
        """``~/pause``: (paused now, 'paused' or 'already paused')."""
        done = self.set_paused(True)
        return done, 'paused' if done else 'already paused'

    def resume(self) -> tuple[bool, str]:
        """``~/resume``: (resumed now, 'resumed' or 'not paused')."""
        done = self.set_paused(False)
        return done, 'resumed' if done else 'not paused'

    def play_next(self) -> tuple[bool, str]:
        """``~/play_next``: while paused, let one more message go (the bag time jumps to it)."""
        with self.cv:
            done = self.paused and not self.stopped
            if done:
                self.step += 1
                self.cv.notify_all()
        return done, 'next message' if done else 'not paused'

    def stop(self) -> None:
        """End the playback (wakes the waiting publisher)."""
        with self.cv:
            self.stopped = True
            self.cv.notify_all()

    def wait_until(self, bag_ns: int) -> bool:
        """Block until bag time reaches ``bag_ns`` (or one play_next while paused); return
        False if stopped. After a play_next the bag time jumps to ``bag_ns``."""
        with self.cv:
            while not self.stopped:
                if self.paused:
                    if self.step:
                        self.step -= 1
                        self._anchor_bag, self._anchor_wall = bag_ns, time.monotonic()
                        return True
                    self.cv.wait(0.1)
                    continue
                left = (bag_ns - self.now()) / 1e9 / self.rate
                if left <= 0:
                    return True
                self.cv.wait(min(left, 0.1))
            return False
