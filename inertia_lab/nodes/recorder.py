"""``recorder``: record lab topics into a rosbag2 MCAP bag (the lab's ``ros2 bag record``).

Subscribes raw (serialized CDR) to every selected lab topic of :data:`inertia_lab.topics.TOPICS`
at start with the QoS of its registry profile (latched topics transient-local: states published
before the recorder started are still recorded), and every 0.5 s to further topics with a QoS
adapted to their publishers' (reliable, transient-local if all offer it): see
:mod:`inertia_lab.ros.raw_subscriptions` and :mod:`inertia_lab.ros.record_qos`. Each message goes
to the bag with the publishers' offered QoS, logged at the node clock at receive (int ns; lab
time with ``use_sim_time``; what arrives before the first ``/clock`` at the first lab time, in
arrival order, not at 0): :mod:`inertia_lab.bag.recording`.

Readiness: once subscribed to every lab topic it publishes the latched std_msgs/String
``/recorder/status`` = ``'recording <bag path>'`` and prints the same line on stdout.
SIGINT and SIGTERM close the bag cleanly (MCAP summary + metadata.yaml) after draining the
messages already received, and print per-topic counts (received, written). Options:
:mod:`inertia_lab.bag.record_cli` (``inertia-lab bag record --help``).
"""

from __future__ import annotations

from inertia_lab.ros.env import apply_ros_defaults

apply_ros_defaults()

import argparse  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
from collections.abc import Sequence  # noqa: E402

import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from rclpy.utilities import remove_ros_args  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from inertia_lab.bag.record_cli import parse_args, recording_options  # noqa: E402
from inertia_lab.bag.recording import STATUS_TOPIC, Recording, TopicSelection  # noqa: E402
from inertia_lab.bag.writer import BagWriter  # noqa: E402
from inertia_lab.errors import BagError  # noqa: E402
from inertia_lab.lockstep import Role  # noqa: E402
from inertia_lab.ros.progress import ProgressReporter  # noqa: E402
from inertia_lab.ros.qos import LATCHED  # noqa: E402
from inertia_lab.ros.raw_subscriptions import RawSubscriptions  # noqa: E402
from inertia_lab.ros.record_qos import RECORDING_PROFILES  # noqa: E402
from inertia_lab.ros.runner import make_executor, spin_turn  # noqa: E402
from inertia_lab.ros.stamps import clock_reader  # noqa: E402

__all__ = ['NODE_NAME', 'Recorder', 'main', 'record']

NODE_NAME = 'recorder'
#: Longest wait of one executor turn (s): bounds the reaction time to SIGINT/SIGTERM.
_SPIN_S = 0.1


class Recorder:
    """The ``recorder`` node's parts: a :class:`Recording` fed by :class:`RawSubscriptions`,
    subscribed to the selected lab topics at once; lab time waits until the recorder holds
    every sample stream it records (its progress reports)."""

    def __init__(self, node: Node, writer: BagWriter, selection: TopicSelection) -> None:
        streams = selection.sample_streams()
        self.progress = ProgressReporter(node, Role.CONSUMER, streams)
        self.recording = Recording(writer, clock_reader(node.get_clock()),
                                   sim_time=bool(node.get_parameter('use_sim_time').value),
                                   offered_qos=lambda name: self.subscriptions.offered_qos(name),
                                   warn=node.get_logger().warning,
                                   progress=self.progress.received_raw, sample_streams=streams)
        self.subscriptions = RawSubscriptions(
            node, wants=selection.wants, can_record=self.recording.can_store,
            sink=self.recording.sink, warn_once=self.recording.warn_once)
        for item in selection.lab_topics():
            self.subscriptions.subscribe(item.name, item.type, RECORDING_PROFILES[item.qos])
        self.subscriptions.start_discovery()
        self.status = node.create_publisher(String, STATUS_TOPIC, LATCHED)
        self.subscriptions.add_services(self.recording.received_counts)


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
    """Record with checked ``options``
    (:func:`~inertia_lab.bag.record_cli.check_arguments`); ``argv`` goes to rclpy."""
    config = recording_options(options)
    argv = [*argv, '--ros-args', '-p', 'use_sim_time:=true'] if config.use_sim_time else [*argv]
    try:
        writer = config.open_writer()
    except BagError as exc:
        print(f'ERROR: {exc}', file=sys.stderr)
        return 1
    # rclpy's own handlers would raise KeyboardInterrupt anywhere (even inside a bag write):
    # ours only set a flag, checked between two executor turns (at most _SPIN_S apart).
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - e.g. malformed --ros-args
        writer.discard()
        print(f'ERROR: cannot initialize ROS: {str(exc).splitlines()[0]}', file=sys.stderr)
        return 1
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda _signum, _frame: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node: Node | None = None
    recorder: Recorder | None = None
    close_error: BagError | None = None
    try:
        node = Node(NODE_NAME)
        recorder = Recorder(node, writer, config.selection)
        executor = make_executor()
        executor.add_node(node)
        recorder.status.publish(String(data=f'recording {writer.path}'))
        print(f'recorder: recording {writer.path}', flush=True)
        while not stop.is_set() and rclpy.ok():
            spin_turn(executor, _SPIN_S)
            recorder.recording.flush_due()  # a chunk open for --max-chunk-interval goes out now
        recorder.subscriptions.stop_discovery()
        recorder.progress.leave()
        recorder.subscriptions.drain(executor, lambda: recorder.recording.received)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        try:  # a recording writes what waits for lab time and its loss counters first
            (writer if recorder is None else recorder.recording).close()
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
              + recorder.recording.summary(), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
