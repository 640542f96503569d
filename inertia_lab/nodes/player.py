"""``inertia-lab bag play``: publish the messages of a bag as they were recorded.

Messages are read in log-time order (ties in file order) and published raw (serialized CDR)
on publishers with the recorded offered QoS (reliability and durability; transient-local topics
with the recorded depth, others deep, depth 1000). Timing follows the log times, scaled by
``--rate``. ``--start-offset S`` skips the first S seconds, but re-sends the last message of
every transient-local (latched) topic from before the offset, so that state topics are right.
``--clock [HZ]`` publishes ``/clock`` = the bag time being played (for nodes on use_sim_time).

The node ``player`` offers ``~/pause``, ``~/resume`` and ``~/play_next`` (std_srvs/Trigger);
``--start-paused`` waits for ``resume`` or ``play_next``. It spins in a background thread;
the main thread publishes. SIGINT/SIGTERM stop the playback cleanly.
"""

from __future__ import annotations

import argparse
import re
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inertia_lab.params.argtypes import non_negative_float, positive_float
from inertia_lab.errors import BagError, InertiaLabError
from inertia_lab.bag.reader import check_files_complete, read_info, read_messages
from inertia_lab.ros.introspect import import_msg_type, qos_from_bag

__all__ = ['NODE_NAME', 'PlayClock', 'add_arguments', 'main_play', 'parse_remaps']

NODE_NAME = 'player'
_TOPIC = re.compile(r'~?/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*\Z')
#: Depth of the publishers of volatile topics.
STREAM_DEPTH = 1000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``bag play``."""
    parser.add_argument('bag', type=Path, help='bag directory or .mcap file')
    parser.add_argument('-r', '--rate', type=positive_float, default=1.0,
                        help='playback speed factor (default 1.0)')
    parser.add_argument('-l', '--loop', action='store_true', help='play again and again')
    parser.add_argument('--start-offset', type=non_negative_float, default=0.0, metavar='S',
                        help='start S seconds into the bag (latched topics re-sent)')
    parser.add_argument('--playback-duration', type=positive_float, default=None, metavar='S',
                        help='play only S seconds of bag time')
    parser.add_argument('--topics', nargs='+', metavar='T', default=None,
                        help='play only these topics')
    parser.add_argument('-e', '--regex', metavar='R', default=None,
                        help='play only topics whose name matches R (re.search)')
    parser.add_argument('-x', '--exclude-regex', metavar='R', default=None,
                        help='do not play topics whose name matches R (re.search)')
    parser.add_argument('-m', '--remap', nargs='+', metavar='OLD:=NEW', default=[],
                        help='publish topic OLD as NEW')
    parser.add_argument('--clock', type=positive_float, nargs='?', const=40.0, default=None,
                        metavar='HZ', help='publish /clock from the bag time at HZ '
                                           '(default 40 Hz)')
    parser.add_argument('--start-paused', action='store_true',
                        help='wait for ~/resume or ~/play_next before the first message')
    parser.add_argument('-d', '--delay', type=non_negative_float, default=0.0, metavar='S',
                        help='wait S seconds (wall) before playing (discovery)')
    parser.add_argument('--wait-for-subscribers', type=non_negative_float, nargs='?', const=10.0,
                        default=None, metavar='S',
                        help='wait (at most S s, default 10) until every topic played has a '
                             'subscriber')


def parse_remaps(items: list[str]) -> dict[str, str]:
    """``['/a:=/b', ...]`` → ``{'/a': '/b'}``; InertiaLabError on a malformed item."""
    out: dict[str, str] = {}
    for item in items:
        old, sep, new = item.partition(':=')
        if not sep or not _TOPIC.match(old) or not _TOPIC.match(new):
            raise InertiaLabError(f'--remap {item!r}: expected OLD:=NEW with two topic names '
                                  '(e.g. /a:=/b)')
        out[old if old.startswith('/') else '/' + old] = new if new.startswith('/') \
            else '/' + new
    return out


def _compile(option: str, pattern: str | None) -> re.Pattern[str] | None:
    if pattern is None:
        return None
    try:
        return re.compile(pattern)
    except (re.error, OverflowError, RecursionError) as exc:   # OverflowError: 'a{99999999999}'
        raise InertiaLabError(f'{option} {pattern!r}: {exc}') from None


class PlayClock:
    """Bag time (int ns) as a function of wall time: rate, pause, jumps."""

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


@dataclass
class _Topic:
    name: str          # in the bag
    out: str           # published as
    msgtype: str
    qos: Any
    latched: bool
    publisher: Any = None
    sent: int = 0


def _offered_profile(offered: tuple[Any, ...]) -> Any:
    """One rclpy profile for a topic's offered QoS (several publishers: the weakest)."""
    if not offered:
        # rclpy here, not at the top: nodes.player is imported without ROS
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    # rclpy here, not at the top: nodes.player is imported without ROS
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    profiles = [qos_from_bag(q) for q in offered]
    best = profiles[0]
    if any(p.reliability == ReliabilityPolicy.BEST_EFFORT for p in profiles):
        best.reliability = ReliabilityPolicy.BEST_EFFORT
    if any(p.durability == DurabilityPolicy.VOLATILE for p in profiles):
        best.durability = DurabilityPolicy.VOLATILE
    if best.durability == DurabilityPolicy.TRANSIENT_LOCAL:
        best.depth = max(p.depth for p in profiles)
    else:
        best.depth = STREAM_DEPTH
    return best


def select_topics(info: Any, args: argparse.Namespace, remaps: dict[str, str]
                  ) -> dict[str, _Topic]:
    """The topics of the bag to play, with their output names and QoS."""
    # rclpy here, not at the top: nodes.player is imported without ROS
    from rclpy.qos import DurabilityPolicy
    include = _compile('--regex', args.regex)
    exclude = _compile('--exclude-regex', args.exclude_regex)
    if args.topics:
        unknown = [t for t in args.topics if t not in info.topics]
        if unknown:
            raise BagError(f'bag {info.path} has no topic ' + ', '.join(unknown))
    chosen: dict[str, _Topic] = {}
    for name, topic in info.topics.items():
        if args.topics and name not in args.topics:
            continue
        if include is not None and not include.search(name):
            continue
        if exclude is not None and exclude.search(name):
            continue
        qos = _offered_profile(topic.offered_qos)
        chosen[name] = _Topic(name, remaps.get(name, name), topic.type, qos,
                              qos.durability == DurabilityPolicy.TRANSIENT_LOCAL)
    return chosen


def _messages(info: Any, topics: dict[str, _Topic], start_ns: int, end_ns: int | None
              ) -> Iterator[tuple[bool, Any]]:
    """``(is_latched_resend, message)``: the latched messages from before ``start_ns``
    first, then every message from ``start_ns`` to ``end_ns``."""
    latched: dict[str, Any] = {}
    resent = False
    for msg in read_messages(info.path, topics=set(topics)):
        if msg.log_time_ns < start_ns:
            if topics[msg.topic].latched:
                latched.pop(msg.topic, None)
                latched[msg.topic] = msg          # insertion order = order of the last ones
            continue
        if not resent:
            resent = True
            for old in latched.values():
                yield True, old
        if end_ns is not None and msg.log_time_ns > end_ns:
            break
        yield False, msg
    if not resent:
        for old in latched.values():
            yield True, old


def _first_time(info: Any, topics: dict[str, _Topic]) -> int:
    """The bag's start: the earliest of metadata's start and the first message's log time
    (some writers store a start later than their first message)."""
    stream = read_messages(info.path, topics=set(topics), check_counts=False)
    try:
        first = next(iter(stream), None)
    finally:
        close = getattr(stream, 'close', None)
        if callable(close):
            close()
    return info.start_ns if first is None else min(info.start_ns, first.log_time_ns)


def main_play(args: argparse.Namespace) -> int:
    """``bag play BAG``."""
    remaps = parse_remaps(args.remap)
    info = read_info(args.bag)
    check_files_complete(info.files)
    topics = select_topics(info, args, remaps)
    if not topics:
        raise BagError(f'bag {args.bag}: no topic selected to play')
    classes = {name: import_msg_type(t.msgtype) for name, t in topics.items()}

    # rclpy here, not at the top: nodes.player is imported without ROS
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from std_srvs.srv import Trigger

    start_ns = _first_time(info, topics) + int(round(args.start_offset * 1e9))
    end_ns = None if args.playback_duration is None \
        else start_ns + int(round(args.playback_duration * 1e9))
    clock = PlayClock(start_ns, args.rate, True)   # held until the playback starts
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, lambda *_: clock.stop())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node = Node(NODE_NAME)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinning = threading.Event()
    spinning.set()
    thread = threading.Thread(target=_spin, args=(executor, spinning), daemon=True)
    try:
        for name, topic in topics.items():
            topic.publisher = node.create_publisher(classes[name], topic.out, topic.qos)

        def on_pause(_req: Any, res: Any) -> Any:
            res.success = clock.set_paused(True)
            res.message = 'paused' if res.success else 'already paused'
            return res

        def on_resume(_req: Any, res: Any) -> Any:
            res.success = clock.set_paused(False)
            res.message = 'resumed' if res.success else 'not paused'
            return res

        def on_next(_req: Any, res: Any) -> Any:
            with clock.cv:
                res.success = clock.paused and not clock.stopped
                if res.success:
                    clock.step += 1
                    clock.cv.notify_all()
            res.message = 'next message' if res.success else 'not paused'
            return res

        node.create_service(Trigger, '~/pause', on_pause)
        node.create_service(Trigger, '~/resume', on_resume)
        node.create_service(Trigger, '~/play_next', on_next)
        if args.clock is not None:
            # rclpy here, not at the top: nodes.player is imported without ROS
            from rosgraph_msgs.msg import Clock

            # ros.qos loads rclpy: here, not at the top (as above)
            from inertia_lab.ros.qos import CLOCK
            clock_pub = node.create_publisher(Clock, '/clock', CLOCK)

            def tick() -> None:
                now = clock.now()
                msg = Clock()
                msg.clock.sec, msg.clock.nanosec = divmod(now, 1_000_000_000)
                clock_pub.publish(msg)
            node.create_timer(1.0 / args.clock, tick)
        thread.start()
        if args.wait_for_subscribers is not None:
            _wait_for_subscribers(topics, args.wait_for_subscribers, clock)
        if args.delay:
            time.sleep(args.delay)
        clock.jump(start_ns)
        if not args.start_paused:
            clock.set_paused(False)
        sent = 0
        while not clock.stopped:
            for resend, msg in _messages(info, topics, start_ns, end_ns):
                if not resend and not clock.wait_until(msg.log_time_ns):
                    break
                topic = topics[msg.topic]
                topic.publisher.publish(msg.data)
                topic.sent += 1
                sent += 1
            if not args.loop or clock.stopped:
                break
            clock.jump(start_ns)
        clock.set_paused(True)                    # /clock stays at the last message
        _wait_acked(topics)
        print(f'played {sent} messages from {args.bag}'
              + ('' if not clock.stopped else ' (stopped)'))
        for topic in topics.values():
            name = topic.name if topic.out == topic.name else f'{topic.name} -> {topic.out}'
            print(f'  {name}: {topic.sent}')
    finally:
        spinning.clear()
        if thread.is_alive():
            thread.join(timeout=2.0)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _spin(executor: Any, spinning: threading.Event) -> None:
    while spinning.is_set():
        try:
            executor.spin_once(timeout_sec=0.05)
        except Exception:  # noqa: BLE001 - shutting down
            if not spinning.is_set():
                return
            raise


def _wait_for_subscribers(topics: dict[str, _Topic], timeout: float, clock: PlayClock) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not clock.stopped:
        if all(t.publisher.get_subscription_count() > 0 for t in topics.values()):
            return
        time.sleep(0.02)


def _wait_acked(topics: dict[str, _Topic]) -> None:
    """Let reliable subscribers get the last messages before the publishers go."""
    # rclpy here, not at the top: nodes.player is imported without ROS
    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy
    deadline = time.monotonic() + 5.0
    for topic in topics.values():
        if topic.qos.reliability != ReliabilityPolicy.RELIABLE or not topic.sent:
            continue
        left = deadline - time.monotonic()
        if left <= 0:
            return
        try:
            topic.publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # noqa: BLE001 - not supported by the rmw: best effort
            return
