"""``view``: the lab live in Foxglove (the lab's ``foxglove_bridge``).

Subscribes raw (serialized CDR, no decoding) to every lab topic, as the recorder does
(:class:`~inertia_lab.ros.raw_subscriptions.RawSubscriptions`, the same topic selection and
QoS), and serves each on a Foxglove WebSocket server (:class:`~inertia_lab.view.bridge.LabView`):
its ``ros2msg`` schema and its bytes as they arrive, logged at lab time; ``/clock`` as the
server's time; every estimate's numbers on a typed JSON channel ``/typed/estimates/...``.

It takes no part in closed-loop lab time: lab time never waits for the view, and nothing the
lab measures depends on it being on.

Binds 127.0.0.1:8765 by default (this machine only); ``--host 0.0.0.0`` serves every lab topic
to anyone who can reach the port. In Foxglove: *Open connection* → *Foxglove WebSocket* →
``ws://127.0.0.1:8765``; *Import layout* → ``config/foxglove_layout.json``.

Usage: ``view [--host H] [--port P] [--ros-args ...]`` (``inertia-lab view``; ``-p
use_sim_time:=true`` to log at lab time, as ``inertia-lab campaign --view`` does).
"""

from __future__ import annotations

from inertia_lab.ros.env import apply_ros_defaults

apply_ros_defaults()

import argparse  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402

import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from rclpy.utilities import remove_ros_args  # noqa: E402

from inertia_lab.bag.recording import TopicSelection  # noqa: E402
from inertia_lab.ros.raw_subscriptions import RawSubscriptions  # noqa: E402
from inertia_lab.ros.record_qos import RECORDING_PROFILES  # noqa: E402
from inertia_lab.ros.runner import make_executor, spin_turn  # noqa: E402
from inertia_lab.ros.stamps import clock_reader  # noqa: E402
from inertia_lab.view.bridge import LabView  # noqa: E402
from inertia_lab.view.options import add_arguments  # noqa: E402

__all__ = ['NODE_NAME', 'ViewNode', 'main', 'serve']

NODE_NAME = 'view'
_SPIN_S = 0.1


class ViewNode:
    """The view's subscriptions, feeding a :class:`LabView`."""

    def __init__(self, node: Node, view: LabView) -> None:
        self.view = view
        now: Callable[[], int] = clock_reader(node.get_clock())
        selection = TopicSelection()
        known = view.knows_type

        def sink(topic: str, msgtype: str) -> Callable[[bytes], None]:
            view.advertise(topic, msgtype)       # called as the topic is subscribed
            return lambda raw: view.take(topic, msgtype, raw, now())

        seen: set[str] = set()

        def warn_once(key: str, text: str) -> None:
            if key not in seen:
                seen.add(key)
                node.get_logger().warning(text)
        self.subscriptions = RawSubscriptions(
            node, wants=selection.wants, can_record=lambda _t, msgtype: known(msgtype),
            sink=sink, warn_once=warn_once)
        for item in selection.lab_topics():
            self.subscriptions.subscribe(item.name, item.type, RECORDING_PROFILES[item.qos])
        self.subscriptions.start_discovery()


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``view``; returns the exit code (0, or 1 with ``ERROR:``)."""
    argv = list(sys.argv if args is None else args)
    parser = argparse.ArgumentParser(prog='view', description=__doc__.splitlines()[0])
    add_arguments(parser)
    try:
        own = remove_ros_args(argv)[1:]
    except Exception as exc:  # noqa: BLE001 - rclpy's UnknownROSArgsError and kin
        print(f'ERROR: bad --ros-args: {str(exc).splitlines()[0]}', file=sys.stderr)
        return 1
    options = parser.parse_args(own)          # a bad option: argparse's message, exit 2
    return serve(options.host, options.port, argv)


def serve(host: str, port: int, argv: Sequence[str]) -> int:
    """Serve the lab on ``host``:``port`` until SIGINT/SIGTERM; ``argv`` goes to rclpy."""
    view = LabView(host, port)
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda _signum, _frame: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node: Node | None = None
    try:
        rclpy.init(args=list(argv), signal_handler_options=SignalHandlerOptions.NO)
        node = Node(NODE_NAME)
        ViewNode(node, view)                  # every lab topic's channels, then listen
        try:
            view.start()
        except (ValueError, RuntimeError, OSError) as exc:
            print(f'ERROR: view cannot serve on {host}:{port}: {exc}', file=sys.stderr)
            return 1
        executor = make_executor()
        executor.add_node(node)
        print(f'view: serving the lab on ws://{host}:{view.port}', flush=True)
        while not stop.is_set() and rclpy.ok():
            spin_turn(executor, _SPIN_S)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        view.stop()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    counts = view.counts
    print(f'view: served {sum(counts.messages.values())} messages on '
          f'{len(counts.messages)} topics ({counts.typed} typed, '
          f'{counts.undecodable} undecodable)', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
