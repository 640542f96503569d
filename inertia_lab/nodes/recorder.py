"""``recorder``: record lab topics into a rosbag2 MCAP bag (the lab's ``ros2 bag record``).

Subscribes raw (serialized CDR, no deserialization) to every lab topic of
:data:`inertia_lab.topics.TOPICS` at start, with the QoS of its registry profile (latched topics
transient-local, so that states published before the recorder started are still recorded), and
every 0.5 s looks for further topics, subscribing with a QoS adapted to the publishers' offered
QoS (transient-local if all publishers offer it, reliable if all offer it). The publishers'
offered QoS profiles are stored in the bag. Log time = the node clock at receive (int ns; lab
time with ``use_sim_time``; what arrives before the first ``/clock`` is logged at the first lab
time, in arrival order, not at 0).

Readiness: once subscribed to every lab topic it publishes the latched std_msgs/String
``/recorder/status`` = ``'recording <bag path>'`` and prints the same line on stdout.

SIGINT and SIGTERM close the bag cleanly (MCAP summary + metadata.yaml) after draining the
messages already received, and print per-topic counts (received, written).

Usage: ``recorder [-o DIR] [--all | --topics T ...] [-e R] [-x R] [-b BYTES] [-d S]
[--compression-format zstd] [--use-sim-time] [--ros-args ...]`` (see :func:`add_arguments`).
"""

from __future__ import annotations

from inertia_lab.ros.env import apply_ros_defaults

apply_ros_defaults()

import argparse  # noqa: E402
import datetime  # noqa: E402
import importlib  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from dataclasses import dataclass, field  # noqa: E402
from pathlib import Path  # noqa: E402
from types import FrameType  # noqa: E402
from typing import Any, NoReturn  # noqa: E402

import rclpy  # noqa: E402
from rclpy.clock import Clock, ClockType  # noqa: E402
from rclpy.duration import Duration, Infinite  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from rclpy.utilities import remove_ros_args  # noqa: E402
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,  # noqa: E402
                                QosReliability, QosTime)

from inertia_lab.bag.loss import CUSTOM_DATA_KEY as LOSS_KEY  # noqa: E402
from inertia_lab.bag.loss import LossTracker, header_checker  # noqa: E402
from inertia_lab.bag.writer import BagWriter, default_typestore  # noqa: E402
from inertia_lab.params.argtypes import LabArgumentParser  # noqa: E402
from inertia_lab.errors import BagError  # noqa: E402
from inertia_lab.lockstep import Role  # noqa: E402
from inertia_lab.ros import qos as lab_qos  # noqa: E402
from inertia_lab.ros.progress import ProgressReporter  # noqa: E402
from inertia_lab.ros.runner import make_executor, spin_turn  # noqa: E402
from inertia_lab.ros.stamps import clock_reader  # noqa: E402
from inertia_lab.topics import TOPICS  # noqa: E402

__all__ = ['COUNTS_SERVICE', 'DISCOVERY_PERIOD_S', 'MATCHED_SERVICE', 'NODE_NAME', 'STATUS_TOPIC',
           'Recorder', 'add_arguments', 'check_arguments', 'default_output', 'main',
           'parse_args',
           'qos_to_bag', 'record',
           'recorder_subscribed']

NODE_NAME = 'recorder'
#: Latched std_msgs/String 'recording <path>', published once subscribed to every lab topic.
STATUS_TOPIC = '/recorder/status'
#: Trigger service answering a JSON map topic → matched publisher count.
MATCHED_SERVICE = '~/matched_publishers'
#: Trigger service answering a JSON map topic → messages received so far.
COUNTS_SERVICE = '~/received_counts'
#: Period of the topic discovery (s of wall time).
DISCOVERY_PERIOD_S = 0.5
#: Depth of the subscriptions to discovered (non-lab) topics (messages).
DISCOVERED_DEPTH = 50000  # as deep as the lab's sensor streams: a burst is not dropped
#: Topics left out of the default selection (recorded with --all or --topics).
_INFRA_TOPICS = frozenset({'/rosout', '/parameter_events', '/lab/progress'})
#: Longest drain of already-received messages at shutdown (s).
_DRAIN_S = 1.0
#: Longest wait of one executor turn (s): bounds the reaction time to SIGINT/SIGTERM.
_SPIN_S = 0.1
#: Longest wall time (s) a chunk stays open after its first message (--max-chunk-interval).
DEFAULT_CHUNK_INTERVAL_S = 1.0


def _recording(profile: QoSProfile) -> QoSProfile:
    """``profile``'s reliability and durability with a history as deep as the sensor
    streams': a busy recorder queues a burst of latched state changes (two gear messages
    while 6000 encoder samples/s arrive) instead of keeping only the newest of them, which
    lost a gear change at 60x lab time."""
    return QoSProfile(history=profile.history, depth=max(profile.depth, DISCOVERED_DEPTH),
                      reliability=profile.reliability, durability=profile.durability)


_PROFILES: dict[str, QoSProfile] = {
    'sensor': lab_qos.SENSOR_STREAM, 'latched': _recording(lab_qos.LATCHED),
    'status': _recording(lab_qos.STATUS), 'clock': lab_qos.CLOCK,
}


# -- CLI ----------------------------------------------------------------------------------------
class _Parser(LabArgumentParser):
    def error(self, message: str) -> NoReturn:
        print(f'ERROR: {message}', file=sys.stderr)
        raise SystemExit(1)


def default_output(now: datetime.datetime | None = None) -> Path:
    """The default bag directory: ``bags/inertia_lab_YYYYmmdd_HHMMSS`` (local time)."""
    now = now or datetime.datetime.now()
    return Path('bags') / now.strftime('inertia_lab_%Y%m%d_%H%M%S')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the recorder's options to ``parser`` (the node's and ``bag record``'s)."""
    from inertia_lab.bag.writer import COMPRESSIONS
    from inertia_lab.params.argtypes import non_negative_float, non_negative_int
    parser.add_argument('-o', '--output', type=Path, default=None,
                        help='bag directory to create (must not exist); default '
                             'bags/inertia_lab_YYYYmmdd_HHMMSS')
    sel = parser.add_mutually_exclusive_group()
    sel.add_argument('-a', '--all', action='store_true',
                     help='also record /rosout and /parameter_events (default: the lab topics '
                          'and every further discovered topic except those two)')
    sel.add_argument('--topics', nargs='+', metavar='T', default=None,
                     help='record only these topics')
    parser.add_argument('-e', '--regex', metavar='R', default=None,
                        help='record only topics whose name matches R (re.search)')
    parser.add_argument('-x', '--exclude-regex', metavar='R', default=None,
                        help='do not record topics whose name matches R (re.search)')
    parser.add_argument('-b', '--max-bag-size', type=non_negative_int, default=0,
                        metavar='BYTES',
                        help='start a new file of the bag once the current one is this big '
                             '(bytes; 0 = no split, else at least 4096)')
    parser.add_argument('-d', '--max-bag-duration', type=non_negative_float, default=0.0,
                        metavar='S',
                        help='start a new file of the bag every S seconds of log time '
                             '(0 = no split)')
    parser.add_argument('--max-chunk-interval', type=non_negative_float,
                        default=DEFAULT_CHUNK_INTERVAL_S, metavar='S',
                        help='write the open chunk to the file at the latest S seconds of wall '
                             'time after its first message, or at its size limit (1 MiB), '
                             'whichever comes first: a killed recorder loses at most that '
                             f'much (0 = by size only; default {DEFAULT_CHUNK_INTERVAL_S:g})')
    parser.add_argument('--compression-format', choices=COMPRESSIONS, default='none',
                        help='compress each MCAP chunk (zstd, as rosbag2\'s MCAP storage '
                             'presets do; the files stay .mcap)')
    parser.add_argument('--use-sim-time', action='store_true',
                        help='log time from /clock (lab time); same as '
                             '--ros-args -p use_sim_time:=true')


def check_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Validate the options of :func:`add_arguments` (``parser.error`` on a bad one)."""
    from inertia_lab.bag.writer import MIN_SPLIT_SIZE
    args.include = args.exclude = None
    for name in ('regex', 'exclude_regex'):
        text = getattr(args, name)
        if text is not None:
            try:
                pattern = re.compile(text)
            except (re.error, OverflowError, RecursionError) as exc:  # 'a{99999999999}'
                parser.error(f'--{name.replace("_", "-")} {text!r}: {exc}')
            setattr(args, 'include' if name == 'regex' else 'exclude', pattern)
    if args.topics is not None:
        bad = [t for t in args.topics if not t.startswith('/')]
        if bad:
            parser.error('--topics: names must be absolute (start with /): ' + ' '.join(bad))
    if 0 < args.max_bag_size < MIN_SPLIT_SIZE:
        parser.error(f'--max-bag-size {args.max_bag_size}: must be 0 (no split) or at least '
                     f'{MIN_SPLIT_SIZE} bytes')
    if args.output is None:
        args.output = default_output()
    if args.output.exists():
        parser.error(f'output {args.output} exists already; not overwriting it')


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """Parse the recorder's own arguments (ROS arguments removed, no program name)."""
    parser = _Parser(prog='recorder', description='Record lab topics into a rosbag2 MCAP bag.')
    add_arguments(parser)
    args = parser.parse_args(list(argv))
    check_arguments(parser, args)
    return args


# -- QoS --------------------------------------------------------------------------------------
def _enum(cls: Any, value: Any, unknown: Any) -> Any:
    try:
        return cls(int(value))
    except (ValueError, TypeError):
        return unknown


def _qos_time(duration: Duration) -> QosTime:
    nanoseconds = duration.nanoseconds
    if nanoseconds <= 0 or nanoseconds >= Infinite.nanoseconds:
        # rosbag2's encoding of 'infinite' (RMW_DURATION_INFINITE / unspecified).
        return QosTime(0, 0) if nanoseconds <= 0 else QosTime(2147483647, 4294967295)
    return QosTime(nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000)


def qos_to_bag(profile: QoSProfile) -> Qos:
    """Convert an rclpy QoS profile into the rosbags record stored in ``offered_qos_profiles``."""
    return Qos(_enum(QosHistory, profile.history, QosHistory.UNKNOWN), int(profile.depth),
               _enum(QosReliability, profile.reliability, QosReliability.UNKNOWN),
               _enum(QosDurability, profile.durability, QosDurability.UNKNOWN),
               _qos_time(profile.deadline), _qos_time(profile.lifespan),
               _enum(QosLiveliness, profile.liveliness, QosLiveliness.UNKNOWN),
               _qos_time(profile.liveliness_lease_duration),
               bool(profile.avoid_ros_namespace_conventions))


def _adapted_qos(offered: Sequence[QoSProfile], depth: int) -> QoSProfile:
    """Reliable / transient-local only if every publisher offers it (always compatible)."""
    from inertia_lab.ros.introspect import adapted_subscription_qos
    return adapted_subscription_qos(offered, depth)


def _compatible(requested: QoSProfile, offered: Sequence[QoSProfile]) -> bool:
    for pub in offered:
        if requested.reliability == ReliabilityPolicy.RELIABLE \
                and pub.reliability != ReliabilityPolicy.RELIABLE:
            return False
        if requested.durability == DurabilityPolicy.TRANSIENT_LOCAL \
                and pub.durability != DurabilityPolicy.TRANSIENT_LOCAL:
            return False
    return True


def _import_type(msgtype: str) -> type:
    """``pkg/msg/Type`` → the rclpy message class; raise ValueError if it cannot be imported."""
    parts = msgtype.split('/')
    if len(parts) != 3 or parts[1] != 'msg':
        raise ValueError(f'not a message type: {msgtype!r}')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ValueError(f'cannot import {msgtype}: {exc}') from None


# -- the node -----------------------------------------------------------------------------------
@dataclass
class _TopicRecord:
    name: str
    msgtype: str
    qos: QoSProfile
    subscription: Any
    received: int = 0
    written: int = 0
    offered: list[Qos] | None = None
    errors: int = 0
    #: Keeps the header stamp of a written message (None: the type has no header).
    keep_stamp: Callable[[bytes], None] | None = None
    #: Reports receipt for closed-loop lab time (sample streams only).
    progress: Callable[[str, bytes], None] | None = None


@dataclass
class _Selection:
    lab_only_listed: tuple[str, ...] | None = None
    include_infra: bool = False
    exclude: re.Pattern[str] | None = None
    include: re.Pattern[str] | None = None
    own: frozenset[str] = field(default_factory=lambda: frozenset({STATUS_TOPIC}))

    def wants(self, name: str) -> bool:
        if name in self.own:
            return False
        if self.exclude is not None and self.exclude.search(name):
            return False
        if self.include is not None and not self.include.search(name):
            return False
        if self.lab_only_listed is not None:
            return name in self.lab_only_listed
        if any(part.startswith('_') for part in name.split('/')):
            return False  # hidden topics (e.g. /_action/...)
        return self.include_infra or name not in _INFRA_TOPICS


class Recorder:
    """The recording logic of the ``recorder`` node: subscriptions, discovery, the bag."""

    def __init__(self, node: Node, writer: BagWriter, selection: _Selection) -> None:
        """Subscribe to the selected lab topics now and start the discovery timer."""
        self.node = node
        self.writer = writer
        self.selection = selection
        self.records: dict[str, _TopicRecord] = {}
        self._warned: set[str] = set()
        self.closing = False
        self._sim_time = bool(node.get_parameter('use_sim_time').value)
        self._now_ns = clock_reader(node.get_clock())
        #: (record, data) received on use_sim_time before the first /clock.
        self._early: list[tuple[_TopicRecord, bytes]] = []
        #: Received vs written counts and header-stamp gaps, stored in custom_data at close.
        self.loss = LossTracker(header_checker(default_typestore()))
        # lab time waits until the recorder holds every sample stream it records
        streams = [t.name for t in TOPICS if t.qos == 'sensor' and selection.wants(t.name)]
        self._progress = ProgressReporter(node, Role.CONSUMER, streams)
        self._streams = frozenset(streams)
        for item in TOPICS:
            if selection.wants(item.name):
                self._subscribe(item.name, item.type, _PROFILES[item.qos])
        # wall time: at 100x lab time a lab-time timer would poll the graph 200 times a second
        self._timer = node.create_timer(DISCOVERY_PERIOD_S, self.discover,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._status = node.create_publisher(_import_type('std_msgs/msg/String'),
                                             STATUS_TOPIC, lab_qos.LATCHED)
        from std_srvs.srv import Trigger
        node.create_service(Trigger, MATCHED_SERVICE, self._on_matched)
        node.create_service(Trigger, COUNTS_SERVICE, self._on_counts)

    def matched_publishers(self) -> dict[str, int]:
        """Topic → publishers its subscription has matched at the DDS level."""
        return {name: r.subscription.get_publisher_count() for name, r in self.records.items()}

    def _on_counts(self, _request: Any, response: Any) -> Any:
        # A launcher holds lab time and waits until these stop growing before it stops any
        # publisher, so that nothing still in flight is lost with it.
        response.success = True
        response.message = json.dumps({name: r.received for name, r in self.records.items()})
        return response

    def _on_matched(self, _request: Any, response: Any) -> Any:
        # A launcher starts lab time only once every publisher it started is matched here:
        # the graph can show both endpoints before DDS has matched them.
        response.success = True
        response.message = json.dumps(self.matched_publishers())
        return response

    # readiness
    def announce(self) -> str:
        """Publish (latched) and print 'recording <path>'; return the line."""
        line = f'recording {self.writer.path}'
        msg = self._status.msg_type()
        msg.data = line
        self._status.publish(msg)
        print(f'recorder: {line}', flush=True)
        return line

    # subscriptions
    def _subscribe(self, name: str, msgtype: str, qos: QoSProfile) -> bool:
        if not self.writer.knows_type(msgtype):
            self._warn_once(name, f'not recording {name}: type {msgtype} is unknown to the '
                                  'bag typestore')
            return False
        try:
            cls = _import_type(msgtype)
        except ValueError as exc:
            self._warn_once(name, f'not recording {name}: {exc}')
            return False
        record = self.records.get(name)
        old = record.subscription if record is not None else None
        if record is None:
            record = _TopicRecord(name, msgtype, qos, None,
                                  keep_stamp=self.loss.stamp_sink(name, msgtype),
                                  progress=self._progress.received_raw
                                  if name in self._streams else None)
        callback: Callable[[bytes], None] = (
            lambda data, on=self._on_message, r=record: on(r, data))
        record.subscription = self.node.create_subscription(cls, name, callback, qos, raw=True)
        record.qos = qos
        self.records[name] = record
        if old is not None:
            self.node.destroy_subscription(old)
        return True

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.node.get_logger().warning(text)

    def discover(self) -> None:
        """Subscribe to new selected topics; re-subscribe where publishers' QoS is weaker."""
        if self.closing:
            return
        for name, types in self.node.get_topic_names_and_types():
            if not self.selection.wants(name):
                continue
            record = self.records.get(name)
            if record is None and len(types) != 1:
                self._warn_once(name, f'not recording {name}: several types {types}')
                continue
            infos = self.node.get_publishers_info_by_topic(name)
            offered = [info.qos_profile for info in infos]
            if not offered:
                continue
            if record is None:
                qos = _adapted_qos(offered, DISCOVERED_DEPTH)
                if self._subscribe(name, types[0], qos):
                    self.node.get_logger().info(
                        f'recording {name} ({types[0]}, {_describe(qos)})')
            elif not _compatible(record.qos, offered):
                qos = _adapted_qos(offered, record.qos.depth)
                self.node.get_logger().warning(
                    f'{name}: publishers offer weaker QoS than {_describe(record.qos)}; '
                    f're-subscribing {_describe(qos)}')
                self._subscribe(name, record.msgtype, qos)

    def _offered(self, record: _TopicRecord) -> list[Qos]:
        infos = self.node.get_publishers_info_by_topic(record.name)
        if infos:
            return [qos_to_bag(info.qos_profile) for info in infos]
        return [qos_to_bag(record.qos)]

    def _on_message(self, record: _TopicRecord, data: bytes) -> None:
        # the hot path: one call per message received
        record.received += 1
        if record.progress is not None:
            record.progress(record.name, data)
        stamp = self._now_ns()
        if stamp == 0 and self._sim_time:
            # On use_sim_time before the first /clock the node's time is 0: a message logged
            # at 0 would sit decades before the rest of the bag (and a player would wait that
            # long). Such messages (latched states, mostly) wait for the first lab time.
            self._early.append((record, data))
            return
        if self._early:
            self.flush_early(stamp)
        self._write(record, data, stamp)

    def flush_early(self, stamp: int | None = None) -> None:
        """Write the messages received before the first /clock, logged at ``stamp`` (default:
        the node's time now), in the order they came."""
        early, self._early = self._early, []
        if stamp is None:
            stamp = self._now_ns()
        for record, data in early:
            self._write(record, data, stamp)

    def _write(self, record: _TopicRecord, data: bytes, stamp: int) -> None:
        if record.offered is None:
            record.offered = self._offered_or_own(record)
        try:
            self.writer.write(record.name, record.msgtype, stamp, data, record.offered)
        except BagError as exc:
            record.errors += 1
            self._warn_once(f'write:{record.name}', f'{exc}')
            return
        record.written += 1
        if record.keep_stamp is not None:
            record.keep_stamp(data)

    def _offered_or_own(self, record: _TopicRecord) -> list[Qos]:
        try:
            return self._offered(record)
        except Exception as exc:  # noqa: BLE001 - never lose the message for metadata
            self._warn_once(f'qos:{record.name}', f'{record.name}: offered QoS unknown ({exc})')
            return [qos_to_bag(record.qos)]

    def flush_due(self) -> None:
        """Hand the bag's open chunk to the OS if it is ``--max-chunk-interval`` old."""
        try:
            self.writer.flush_due()
        except BagError as exc:
            self._warn_once('flush', f'{exc}')

    def store_loss_counters(self) -> None:
        """Put the loss counters into the bag's custom_data (call before closing it)."""
        if self.writer.is_open:
            for name, record in self.records.items():
                self.loss.set_counts(name, record.received, record.written)
            self.writer.set_custom_data(LOSS_KEY, json.dumps(self.loss.summary()))

    @property
    def received(self) -> int:
        """Messages received in total."""
        return sum(r.received for r in self.records.values())

    def stop_discovery(self) -> None:
        """Stop looking for new topics (at shutdown)."""
        self.closing = True
        self._timer.cancel()
        self._progress.leave()

    def summary(self) -> str:
        """Per-topic counts, one line per topic."""
        width = max((len(n) for n in self.records), default=10)
        lines = [f'  {r.name:<{width}}  received {r.received:>8}  written {r.written:>8}'
                 for r in sorted(self.records.values(), key=lambda r: r.name)]
        total_r = sum(r.received for r in self.records.values())
        total_w = sum(r.written for r in self.records.values())
        lines.append(f'  {"total":<{width}}  received {total_r:>8}  written {total_w:>8}')
        return '\n'.join(lines)


def _describe(qos: QoSProfile) -> str:
    rel = 'reliable' if qos.reliability == ReliabilityPolicy.RELIABLE else 'best-effort'
    dur = 'transient-local' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL \
        else 'volatile'
    return f'{rel}, {dur}, depth {qos.depth}'


def recorder_subscribed(node: Node, topics: Sequence[str] | None = None,
                        recorder_name: str = NODE_NAME) -> bool:
    """True if ``node`` sees a subscription of the recorder on every topic of ``topics``.

    Default: every lab topic. For a launcher that must not publish before the recorder listens.
    """
    names = [t.name for t in TOPICS] if topics is None else list(topics)
    for name in names:
        infos = node.get_subscriptions_info_by_topic(name)
        if not any(info.node_name == recorder_name for info in infos):
            return False
    return True


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``recorder``; returns the exit code (0, or 1 with ``ERROR:``)."""
    argv = list(sys.argv if args is None else args)
    try:
        own_args = remove_ros_args(argv)[1:]
    except Exception as exc:  # noqa: BLE001 - rclpy's UnknownROSArgsError and kin
        print(f'ERROR: bad --ros-args: {str(exc).splitlines()[0]}', file=sys.stderr)
        return 1
    return record(parse_args(own_args), argv)


def record(options: argparse.Namespace, argv: Sequence[str]) -> int:
    """Record with checked ``options`` (:func:`check_arguments`); ``argv`` goes to rclpy."""
    argv = list(argv)
    if options.use_sim_time:
        argv += ['--ros-args', '-p', 'use_sim_time:=true']
    selection = _Selection(
        lab_only_listed=tuple(options.topics) if options.topics is not None else None,
        include_infra=bool(options.all), exclude=options.exclude,
        include=options.include)
    try:
        writer = BagWriter(options.output, compression=options.compression_format,
                           max_bag_size=options.max_bag_size,
                           max_bag_duration_ns=round(options.max_bag_duration * 1e9),
                           max_chunk_interval_ns=round(options.max_chunk_interval * 1e9))
        writer.open()
    except BagError as exc:
        print(f'ERROR: {exc}', file=sys.stderr)
        return 1

    stop = threading.Event()

    def on_signal(_signum: int, _frame: FrameType | None) -> None:
        stop.set()

    # rclpy's own handlers would raise KeyboardInterrupt anywhere (even inside a bag write):
    # ours only set a flag, checked between two executor turns (at most _SPIN_S apart).
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - e.g. malformed --ros-args
        writer.close()
        shutil.rmtree(writer.path, ignore_errors=True)
        print(f'ERROR: cannot initialize ROS: {str(exc).splitlines()[0]}', file=sys.stderr)
        return 1
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    node: Node | None = None
    recorder: Recorder | None = None
    try:
        node = Node(NODE_NAME)
        recorder = Recorder(node, writer, selection)
        executor = make_executor()
        executor.add_node(node)
        recorder.announce()
        while not stop.is_set() and rclpy.ok():
            spin_turn(executor, _SPIN_S)
            recorder.flush_due()        # a chunk open for --max-chunk-interval goes out now
        _drain(executor, recorder)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        close_error: BagError | None = None
        try:
            if recorder is not None:
                recorder.flush_early()
                recorder.store_loss_counters()
            writer.close()
        except BagError as exc:
            close_error = exc
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if close_error is not None:
        print(f'ERROR: {close_error}', file=sys.stderr)
        return 1
    if recorder is not None:
        print(f'recorder: closed {writer.path} ({writer.message_count} messages)\n'
              + recorder.summary(), flush=True)
    return 0


def _drain(executor: Any, recorder: Recorder) -> None:
    """Handle the messages already received (until none for 50 ms, at most 1 s)."""
    recorder.stop_discovery()
    deadline = time.monotonic() + _DRAIN_S
    while rclpy.ok() and time.monotonic() < deadline:
        before = recorder.received
        executor.spin_once(timeout_sec=0.05)
        if recorder.received == before:
            break


if __name__ == '__main__':
    sys.exit(main())
