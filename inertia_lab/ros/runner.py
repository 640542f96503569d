"""The one ``main()`` shape every lab node uses (Jazzy: init, spin, clean shutdown)."""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from inertia_lab.errors import ConfigError
from inertia_lab.params.yamlfile import load_node_parameters
from inertia_lab.ros.env import apply_ros_defaults

__all__ = ['make_executor', 'run_node', 'spin', 'spin_in_thread']


def run_node(factory: Callable[[], object], args: list[str] | None = None,
             name: str = 'node') -> int:
    """Create the node from ``factory`` and spin it until SIGINT/SIGTERM; return an exit code.

    An invalid parameter (ConfigError) stops the node before it does anything, with the
    parameter's name and allowed range on stderr and exit code 2.
    """
    apply_ros_defaults()
    # rclpy here, not at the top: it loads after apply_ros_defaults()
    import rclpy
    from rclpy.executors import ExternalShutdownException

    try:
        check_params_files(sys.argv if args is None else args)
    except ConfigError as err:
        print(f'ERROR: [{name}] {err}', file=sys.stderr)
        return 2
    # rclpy's default signal handlers turn SIGINT and SIGTERM into a clean shutdown: they shut
    # the context down (a publish after that raises, spin() ends) and chain to Python's own
    # handler. Python's default would also raise KeyboardInterrupt wherever the main thread
    # is, e.g. right after a publish that went out and before the node counted it (a message
    # 'recorded but never published' in the loss check), so SIGINT here only notes itself.
    interrupted: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, _frame: interrupted.append(signum))
    try:
        rclpy.init(args=args)
    except Exception as err:  # rcl's argument/parameter parsing (RCLError)
        print(f'ERROR: [{name}] invalid ROS arguments: {err}', file=sys.stderr)
        return 2
    node = None
    try:
        if interrupted:                   # SIGINT before rclpy's handler was in place
            return 0
        try:
            node = factory()
        except ConfigError as err:
            print(f'ERROR: [{name}] {err}', file=sys.stderr)
            return 2
        executor = make_executor()
        executor.add_node(node)  # type: ignore[arg-type]
        spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        close = getattr(node, 'close', None)
        if callable(close):
            close()
        if node is not None:
            node.destroy_node()  # type: ignore[attr-defined]
        rclpy.try_shutdown()
    return 0


def check_params_files(argv: list[str]) -> None:
    """Read every ``--params-file`` argument with the lab's safe YAML loader first, so that a
    malformed file gives one clear line naming it rather than rcl's parser error."""
    for i, arg in enumerate(argv):
        if arg == '--params-file':
            if i + 1 >= len(argv):
                raise ConfigError('--params-file needs a file name')
            load_node_parameters(argv[i + 1], 'any')


def spin(executor) -> None:  # type: ignore[no-untyped-def]
    """Spin until shutdown, in turns of 0.25 s (:func:`spin_turn`).

    Turns with a timeout, not ``spin()``: measured here, rclpy 7.1.6's EventsExecutor.spin()
    busy-waits at 100 % of a core and ignores SIGINT/SIGTERM, and the SingleThreadedExecutor
    misses a SIGTERM while its wait set has nothing to wake it. A turn of the EventsExecutor
    handles its events in C++ (``spin_once`` crossed into Python for each one): on the default
    campaign the two estimators took about a quarter less CPU.
    """
    # rclpy here, not at the top: ros.runner loads before apply_ros_defaults() runs
    import rclpy
    while rclpy.ok():
        try:
            spin_turn(executor, 0.25)
        except Exception:
            # A callback that was running when SIGINT/SIGTERM shut the context down fails to
            # publish; that is the end of the run, not an error.
            if rclpy.ok():
                raise
            break


def spin_turn(executor: Any, timeout_s: float) -> None:
    """Handle callbacks for ``timeout_s`` seconds (a loop's turn between two checks of its
    stop condition).

    With the EventsExecutor one turn is one ``spin_until_future_complete`` on a future that
    never completes: its C++ loop handles every event of the turn, where ``spin_once`` would
    cross into Python once per event (measured: about 1.3 calls per message at 20 kHz); it
    returns at the timeout and sleeps meanwhile (0.07 s of CPU in 3 s idle). Other executors:
    ``spin_once``.
    """
    # rclpy.experimental.EventsExecutor is a factory function; the class is pybind11's
    if type(executor).__name__ == 'EventsExecutor':
        # rclpy here, not at the top: ros.runner loads before apply_ros_defaults() runs
        from rclpy.task import Future
        executor.spin_until_future_complete(Future(), timeout_sec=timeout_s)
    else:
        executor.spin_once(timeout_sec=timeout_s)


@contextmanager
def spin_in_thread(executor: Any, period_s: float = 0.05) -> Iterator[None]:
    """Spin ``executor`` in a background thread for the duration of the ``with`` block (a
    caller's thread blocks on its own conditions; callbacks run in the thread)."""
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            try:
                spin_turn(executor, period_s)
            except Exception:  # shutting down
                if stop.is_set():
                    return
                raise

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=2.0)


def make_executor() -> Any:
    """The EventsExecutor (≈3x the throughput of the default one) unless
    ``INERTIA_LAB_EXECUTOR=single`` asks for the SingleThreadedExecutor."""
    if os.environ.get('INERTIA_LAB_EXECUTOR') == 'single':
        # rclpy here, not at the top: ros.runner loads before apply_ros_defaults() runs
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    try:
        # rclpy here, not at the top: ros.runner loads before apply_ros_defaults() runs
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    except ImportError:  # pragma: no cover - older rclpy
        from rclpy.executors import SingleThreadedExecutor  # rclpy here: as above
        return SingleThreadedExecutor()
