"""``inertia-lab topic list|echo|hz|bw|info``: the lab's ``ros2 topic`` (not on PyPI).

Each command runs a node of its own (hidden name ``_inertia_lab_topic_<pid>``) in a
``spin_once`` loop until Ctrl-C, or until its limit: ``--once`` / ``--count N`` (messages)
/ ``--duration S`` (wall seconds). ``echo`` subscribes with a QoS adapted to the publishers'
offered QoS (transient-local if all offer it, so that latched topics show at once; reliable if
all offer it), unless ``--qos-*`` flags choose. ``info`` also names, for every publisher /
subscription pair that cannot connect, the policy that mismatches.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import statistics
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, NoReturn

from inertia_lab.params.argtypes import positive_float, positive_int
from inertia_lab.errors import InertiaLabError
from inertia_lab.ros.introspect import (adapted_subscription_qos, describe_qos, get_field,
                                        import_msg_type, incompatibility, to_csv, to_yaml)

if TYPE_CHECKING:
    from rclpy.executors import Executor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.topic_endpoint_info import TopicEndpointInfo

__all__ = ['add_arguments', 'one_line_errors', 'rate_stats']

#: Seconds a command spins to let discovery find the graph (list, info).
DISCOVERY_S = 2.0


#: Characters that end a line (``str.splitlines``); escaped in a one-line error.
_LINE_BREAKS = re.compile('[\n\r\x0b\x0c\x1c-\x1e\x85\u2028\u2029]')


def one_line_errors(parser: argparse.ArgumentParser) -> None:
    """Make ``parser`` report a usage error as one ``ERROR:`` line and exit 1 (line breaks
    in the user's arguments, which argparse quotes as they are, printed escaped)."""
    def error(message: str) -> NoReturn:
        text = _LINE_BREAKS.sub(lambda m: repr(m.group())[1:-1], message)
        print(f'ERROR: {parser.prog}: {text}', file=sys.stderr)
        raise SystemExit(1)
    parser.error = error  # type: ignore[method-assign]


def _limits(parser: argparse.ArgumentParser, count: bool = True) -> None:
    if count:
        parser.add_argument('--count', type=positive_int, default=None, metavar='N',
                            help='stop after N messages')
    parser.add_argument('--duration', type=positive_float, default=None, metavar='S',
                        help='stop after S seconds (wall)')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``topic`` subcommands."""
    one_line_errors(parser)
    sub = parser.add_subparsers(dest='topic_command', required=True, metavar='TOPIC_COMMAND')
    lst = sub.add_parser('list', help='topics seen in the graph')
    lst.add_argument('-t', '--show-types', action='store_true', help='with their types')
    lst.add_argument('--spin-time', type=positive_float, default=DISCOVERY_S, metavar='S',
                     help=f'discovery time (default {DISCOVERY_S} s)')
    lst.set_defaults(func=main_list)

    echo = sub.add_parser('echo', help='print the messages of a topic (YAML)')
    echo.add_argument('topic')
    echo.add_argument('--once', action='store_true', help='print one message and exit')
    echo.add_argument('--field', default=None, metavar='A.B',
                      help='print only this field of each message')
    echo.add_argument('--csv', action='store_true', help='one comma-separated line each')
    echo.add_argument('--qos-reliability', choices=('reliable', 'best_effort'), default=None)
    echo.add_argument('--qos-durability', choices=('volatile', 'transient_local'),
                      default=None)
    echo.add_argument('--qos-depth', type=positive_int, default=10, metavar='N')
    _limits(echo)
    echo.set_defaults(func=main_echo)

    hz = sub.add_parser('hz', help='message rate of a topic')
    hz.add_argument('topic')
    hz.add_argument('-w', '--window', type=positive_int, default=10000, metavar='N',
                    help='intervals over the last N messages (default 10000)')
    hz.add_argument('--use-header-stamp', action='store_true',
                    help='intervals between header stamps instead of receive times')
    _limits(hz)
    hz.set_defaults(func=main_hz)

    bw = sub.add_parser('bw', help='bandwidth of a topic')
    bw.add_argument('topic')
    bw.add_argument('-w', '--window', type=positive_int, default=100, metavar='N',
                    help='over the last N messages (default 100)')
    _limits(bw)
    bw.set_defaults(func=main_bw)

    info = sub.add_parser('info', help='publishers, subscriptions, types, QoS of a topic')
    info.add_argument('topic')
    info.add_argument('-v', '--verbose', action='store_true',
                      help='every endpoint with its node and QoS')
    info.add_argument('--spin-time', type=positive_float, default=DISCOVERY_S, metavar='S',
                      help=f'discovery time (default {DISCOVERY_S} s)')
    info.set_defaults(func=main_info)
    for child in (lst, echo, hz, bw, info):
        one_line_errors(child)


# -- the session ------------------------------------------------------------------------------
class _Session:
    def __init__(self, node: Node, executor: Executor, stop: threading.Event) -> None:
        self.node, self.executor, self.stop = node, executor, stop

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while not self.stop.is_set() and time.monotonic() < deadline:
            left = max(0.0, deadline - time.monotonic())
            self.executor.spin_once(timeout_sec=min(0.05, left))

    def spin_until(self, done: Callable[[], bool], duration: float | None) -> None:
        deadline = None if duration is None else time.monotonic() + duration
        while not self.stop.is_set() and not done():
            left = 0.1 if deadline is None else deadline - time.monotonic()
            if left <= 0:
                break
            self.executor.spin_once(timeout_sec=min(0.1, left))


@contextmanager
def _session() -> Iterator[_Session]:
    # rclpy here, not at the top: cli.topictools is imported without ROS
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    stop = threading.Event()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, lambda *_: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node = Node(f'_inertia_lab_topic_{os.getpid()}')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        yield _Session(node, executor, stop)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()


def _wait_for_type(session: _Session, topic: str, duration: float | None) -> str | None:
    """The type of ``topic`` once a publisher of it is seen (None if stopped first)."""
    found: list[str] = []

    def seen() -> bool:
        for name, types in session.node.get_topic_names_and_types():
            if name == topic and session.node.get_publishers_info_by_topic(topic):
                if len(types) != 1:
                    raise InertiaLabError(f'topic {topic} has several types: '
                                          + ', '.join(types))
                found.append(types[0])
                return True
        return False
    start = time.monotonic()
    session.spin_until(seen, duration)
    if found:
        return found[0]
    if duration is not None and time.monotonic() - start >= duration:
        return None
    return None


def _subscription_qos(session: _Session, topic: str, args: argparse.Namespace) -> QoSProfile:
    # rclpy here, not at the top: cli.topictools is imported without ROS
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    offered = [i.qos_profile for i in session.node.get_publishers_info_by_topic(topic)]
    qos = adapted_subscription_qos(offered, getattr(args, 'qos_depth', 10) or 10)
    if getattr(args, 'qos_reliability', None) is not None:
        qos.reliability = ReliabilityPolicy.RELIABLE if args.qos_reliability == 'reliable' \
            else ReliabilityPolicy.BEST_EFFORT
    if getattr(args, 'qos_durability', None) is not None:
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL \
            if args.qos_durability == 'transient_local' else DurabilityPolicy.VOLATILE
    return qos


def _absolute(topic: str) -> str:
    return topic if topic.startswith('/') else '/' + topic


# -- list ---------------------------------------------------------------------------------------
def main_list(args: argparse.Namespace) -> int:
    """``topic list [-t]``."""
    with _session() as session:
        session.spin_for(args.spin_time)
        for name, types in sorted(session.node.get_topic_names_and_types()):
            print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


# -- echo ---------------------------------------------------------------------------------------
def main_echo(args: argparse.Namespace) -> int:
    """``topic echo TOPIC``."""
    topic = _absolute(args.topic)
    limit = 1 if args.once else args.count
    if args.field is not None:
        for part in args.field.split('.'):
            if not part.isidentifier():
                raise InertiaLabError(f'--field {args.field}: {part!r} is not a field name')
    printed = [0]
    errors: list[InertiaLabError] = []
    started = time.monotonic()
    with _session() as session:
        msgtype = _wait_for_type(session, topic, args.duration)
        if msgtype is None:
            if not session.stop.is_set():
                print(f'no publisher of {topic} seen', file=sys.stderr)
            return 0
        cls = import_msg_type(msgtype)
        qos = _subscription_qos(session, topic, args)

        def on_message(msg: Any) -> None:        # of the type named at run time: Any
            if errors or (limit is not None and printed[0] >= limit):
                return
            try:
                value = get_field(msg, args.field) if args.field else msg
            except InertiaLabError as exc:
                errors.append(exc)
                return
            if args.csv:
                print(to_csv(value), flush=True)
            else:
                print(to_yaml(value) + '\n---', flush=True)
            printed[0] += 1
        session.node.create_subscription(cls, topic, on_message, qos)
        left = None if args.duration is None \
            else max(0.0, args.duration - (time.monotonic() - started))
        session.spin_until(lambda: bool(errors) or (limit is not None
                                                    and printed[0] >= limit), left)
    if errors:
        raise errors[0]
    return 0


# -- hz and bw ----------------------------------------------------------------------------------
def rate_stats(times_s: Sequence[float]) -> tuple[float, float, float, float] | None:
    """``(rate Hz, min interval, max interval, std dev of the intervals)`` or None."""
    intervals = [b - a for a, b in zip(times_s, list(times_s)[1:])]
    if not intervals:
        return None
    mean = sum(intervals) / len(intervals)
    if mean <= 0:
        return None
    std = statistics.pstdev(intervals) if len(intervals) > 1 else 0.0
    return 1.0 / mean, min(intervals), max(intervals), std


def _monitor(args: argparse.Namespace, on_raw: Callable[[Any], None], report: Callable[[], str],
             header: bool = False) -> int:
    """Subscribe to ``args.topic`` (raw unless ``header``) and report once a second. ``on_raw``
    takes each message: its bytes, or with ``header`` the message of the topic's type."""
    topic = _absolute(args.topic)
    started = time.monotonic()
    with _session() as session:
        msgtype = _wait_for_type(session, topic, args.duration)
        if msgtype is None:
            if not session.stop.is_set():
                print(f'no publisher of {topic} seen', file=sys.stderr)
            return 0
        cls = import_msg_type(msgtype)
        qos = _subscription_qos(session, topic, args)
        qos.depth = 1000
        received = [0]

        def callback(msg: Any) -> None:          # bytes, or a message (see on_raw)
            received[0] += 1
            on_raw(msg)
        session.node.create_subscription(cls, topic, callback, qos, raw=not header)
        next_report = time.monotonic() + 1.0
        deadline = None if args.duration is None else started + args.duration
        while not session.stop.is_set():
            if args.count is not None and received[0] >= args.count:
                break
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                break
            if now >= next_report:
                text = report()
                if text:
                    print(text, flush=True)
                next_report = now + 1.0
            session.executor.spin_once(timeout_sec=0.05)
    text = report()
    print(text if text else f'no messages on {topic}', flush=True)
    return 0


def main_hz(args: argparse.Namespace) -> int:
    """``topic hz TOPIC``."""
    times: deque[float] = deque(maxlen=args.window + 1)
    errors: list[str] = []

    def on_msg(msg: Any) -> None:                # a message of the topic's type, or bytes
        if args.use_header_stamp:
            header = getattr(msg, 'header', None)
            if header is None:
                if not errors:
                    errors.append(f'{args.topic}: messages have no header')
                return
            times.append(header.stamp.sec + header.stamp.nanosec * 1e-9)
        else:
            times.append(time.monotonic())

    def report() -> str:
        stats = rate_stats(times)
        if stats is None:
            return ''
        rate, lo, hi, std = stats
        return (f'average rate: {rate:.3f}\n\tmin: {lo:.6f}s max: {hi:.6f}s '
                f'std dev: {std:.5f}s window: {len(times)}')
    code = _monitor(args, on_msg, report, header=args.use_header_stamp)
    if errors:
        raise InertiaLabError(errors[0] + ' (--use-header-stamp needs a header)')
    return code


def _bytes(n: float) -> str:
    if n < 1000:
        return f'{n:.2f} B'
    if n < 1e6:
        return f'{n / 1000:.2f} KB'
    return f'{n / 1e6:.2f} MB'


def main_bw(args: argparse.Namespace) -> int:
    """``topic bw TOPIC``."""
    window: deque[tuple[float, int]] = deque(maxlen=args.window)

    def on_raw(data: bytes) -> None:
        window.append((time.monotonic(), len(data)))

    def report() -> str:
        if len(window) < 2:
            return ''
        span = window[-1][0] - window[0][0]
        if span <= 0:
            return ''
        sizes = [s for _, s in window]
        rate = sum(sizes[1:]) / span
        return (f'{_bytes(rate)}/s from {len(window)} messages\n'
                f'\tMessage size mean: {_bytes(sum(sizes) / len(sizes))} '
                f'min: {_bytes(min(sizes))} max: {_bytes(max(sizes))}')
    return _monitor(args, on_raw, report)


# -- info ---------------------------------------------------------------------------------------
def main_info(args: argparse.Namespace) -> int:
    """``topic info TOPIC [-v]``."""
    topic = _absolute(args.topic)
    with _session() as session:
        session.spin_for(args.spin_time)
        node = session.node
        # discovery on a loaded machine can take longer than --spin-time: give an unseen
        # topic up to twice as long again before calling it unknown
        deadline = time.monotonic() + 2 * args.spin_time
        while not node.get_publishers_info_by_topic(topic) and \
                not node.get_subscriptions_info_by_topic(topic) and time.monotonic() < deadline:
            session.spin_for(0.1)
        session.spin_for(0.2)
        types = dict(node.get_topic_names_and_types()).get(topic)
        pubs = node.get_publishers_info_by_topic(topic)
        subs = node.get_subscriptions_info_by_topic(topic)
    if types is None and not pubs and not subs:
        raise InertiaLabError(f'unknown topic {topic} (nothing publishes or subscribes it)')
    print(f'Type: {", ".join(types or [])}')
    print(f'Publisher count: {len(pubs)}')
    if args.verbose:
        _endpoints(pubs, 'PUBLISHER', describe_qos)
    print(f'Subscription count: {len(subs)}')
    if args.verbose:
        _endpoints(subs, 'SUBSCRIPTION', describe_qos)
    bad = 0
    for pub in pubs:
        for sub in subs:
            reasons = incompatibility(pub.qos_profile, sub.qos_profile)
            if reasons:
                bad += 1
                print(f'Incompatible QoS: publisher {_node(pub)} -> subscription '
                      f'{_node(sub)}: ' + '; '.join(reasons))
    if pubs and subs and not bad:
        print('QoS: every publisher / subscription pair is compatible')
    return 0


def _node(info: TopicEndpointInfo) -> str:
    ns = info.node_namespace.rstrip('/')
    return f'{ns}/{info.node_name}'


def _endpoints(infos: Iterable[TopicEndpointInfo], kind: str,
               describe: Callable[[QoSProfile], str]) -> None:
    for info in infos:
        print(f'  Node name: {info.node_name}\n  Node namespace: {info.node_namespace}\n'
              f'  Topic type: {info.topic_type}\n  Endpoint type: {kind}\n'
              f'  QoS profile: {describe(info.qos_profile)}')
        print()
