"""The test engineer at the console: an in-process node that drives the lab through its
services, the way a person would with ``ros2 service call`` (engage a gear, swap the weight,
release it, wait for the sprocket to stop).

It reads ``/sim/rig/run`` only to know that a run is over and to print the simulator's own
account of it; it estimates nothing.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Collection, Iterator
from contextlib import contextmanager
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import Trigger

from inertia_lab.errors import InertiaLabError
from inertia_lab.ros.qos import LATCHED, STATUS
from inertia_lab.ros.runner import spin_in_thread

__all__ = ['LabOperator', 'OperatorError', 'operator_session']


class OperatorError(InertiaLabError):
    """The lab did not do what it was asked in time."""


class LabOperator(Node):
    """Drives gear_select, rs38_encoder and lab_clock; waits in lab time.

    Args:
        use_sim_time: Follow /clock (True in a faster-than-real-time session).
        wall_timeout_s: Longest wall time any single wait may take.
    """

    def __init__(self, use_sim_time: bool, wall_timeout_s: float = 60.0) -> None:
        super().__init__('campaign_operator',
                         parameter_overrides=[Parameter('use_sim_time', value=use_sim_time)])
        self.wall_timeout_s = wall_timeout_s
        self.gear: str | None = None
        self.shifting = True
        #: Messages received per state topic (compared with the recorder's counts).
        self.received: dict[str, int] = {}
        self.mass: float | None = None
        self.runs: dict[int, dict[str, str]] = {}
        self._cv = threading.Condition()
        self.create_subscription(String, '/transmission/gear', self._on_gear, LATCHED)
        self.create_subscription(Bool, '/transmission/shift_in_progress', self._on_shift,
                                 LATCHED)
        self.create_subscription(DiagnosticStatus, '/sim/rig/run', self._on_run, LATCHED)
        self.pendulum_samples: list[dict[str, str]] = []
        self.pendulum_series: list[dict[str, str]] = []
        self.pendulum_runs: dict[int, dict[str, str]] = {}
        self.item: str | None = None
        for topic, store in (('/estimates/pendulum/sample', self.pendulum_samples),
                             ('/estimates/pendulum/series', self.pendulum_series)):
            self.create_subscription(DiagnosticStatus, topic,
                                     lambda m, s=store: self._append(s, m), LATCHED)
        self.create_subscription(DiagnosticStatus, '/sim/pendulum/run', self._on_swing_run,
                                 LATCHED)
        self.create_subscription(String, '/pendulum/item', self._on_item, LATCHED)
        self.create_subscription(Float64, '/rig/drop_mass', self._on_mass, LATCHED)
        self.diagnostics: dict[str, dict[str, str]] = {}
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, STATUS)
        self.delta_gears: dict[str, dict[str, str]] = {}
        self.create_subscription(DiagnosticArray, '/estimates/delta/gears', self._on_delta,
                                 LATCHED)
        self.estimates: dict[int, dict[str, str]] = {}
        self.create_subscription(DiagnosticStatus, '/estimates/gravitational/run',
                                 self._on_estimate, LATCHED)
        # the measured inertias, as delta_estimator reads them (results only, never /sim/)
        self.gravitational_gears: dict[str, dict[str, str]] = {}
        self.create_subscription(DiagnosticArray, '/estimates/gravitational/gears',
                                 self._on_gravitational_gears, LATCHED)
        self.reduced: dict[str, str] = {}
        self.create_subscription(DiagnosticStatus, '/estimates/pendulum/reduced',
                                 lambda m: self._store('reduced', m), LATCHED)
        # the starting run
        self.starting_performance: dict[str, str] = {}
        self.create_subscription(DiagnosticStatus, '/vehicle/starting_performance',
                                 lambda m: self._store('starting_performance', m), LATCHED)
        self.indirect_delta: dict[str, str] = {}
        self.create_subscription(DiagnosticStatus, '/estimates/indirect_delta/status',
                                 lambda m: self._store('indirect_delta', m), LATCHED)
        self._service_clients: dict[str, Any] = {}

    # -- callbacks (executor thread) ---------------------------------------------------------
    def _notify(self) -> None:
        with self._cv:
            self._cv.notify_all()

    def _count(self, topic: str) -> None:
        self.received[topic] = self.received.get(topic, 0) + 1

    def _on_gear(self, msg: String) -> None:
        self.gear = msg.data
        self._count('/transmission/gear')
        self._notify()

    def _on_mass(self, msg: Float64) -> None:
        self.mass = float(msg.data)
        self._count('/rig/drop_mass')
        self._notify()

    def _on_shift(self, msg: Bool) -> None:
        self.shifting = msg.data
        self._notify()

    def _on_run(self, msg: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.runs[int(values['run_id'])] = values
        self._notify()

    def _append(self, store: list[dict[str, str]], msg: DiagnosticStatus) -> None:
        store.append({kv.key: kv.value for kv in msg.values})
        self._notify()

    def _on_swing_run(self, msg: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.pendulum_runs[int(values['run_id'])] = values
        self._notify()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            self.diagnostics[st.name] = {kv.key: kv.value for kv in st.values}
        self._notify()

    def diagnostic(self, name: str, key: str) -> str:
        """The latest value of ``key`` in the ``/diagnostics`` status ``name`` ('' if none)."""
        return self.diagnostics.get(name, {}).get(key, '')

    def _on_delta(self, msg: DiagnosticArray) -> None:
        self.delta_gears = {str(v.get('gear')): v for v in
                            ({kv.key: kv.value for kv in st.values} for st in msg.status)}
        self._notify()

    def _on_gravitational_gears(self, msg: DiagnosticArray) -> None:
        self.gravitational_gears = {str(v.get('gear')): v for v in
                                    ({kv.key: kv.value for kv in st.values} for st in msg.status)}
        self._notify()

    def _store(self, attribute: str, msg: DiagnosticStatus) -> None:
        setattr(self, attribute, {kv.key: kv.value for kv in msg.values})
        self._notify()

    def _on_item(self, msg: String) -> None:
        self.item = msg.data
        self._count('/pendulum/item')
        self._notify()

    def _on_estimate(self, msg: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.estimates[int(values['run_index'])] = values
        self._notify()

    # -- waiting (main thread) ---------------------------------------------------------------
    def now_s(self) -> float:
        """Lab time (s)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def wait_for(self, what: str, predicate: Callable[[], bool],
                 wall_timeout_s: float | None = None) -> None:
        """Block until ``predicate()`` holds; raise OperatorError after the wall timeout."""
        deadline = time.monotonic() + (wall_timeout_s or self.wall_timeout_s)
        with self._cv:
            while not predicate():
                left = deadline - time.monotonic()
                if left <= 0:
                    raise OperatorError(f'timed out waiting for {what}')
                self._cv.wait(min(left, 0.005))

    def sleep_lab(self, seconds: float) -> None:
        """Wait ``seconds`` of lab time."""
        end = self.now_s() + seconds
        self.wait_for(f'{seconds:g} s of lab time', lambda: self.now_s() >= end)

    # -- services ----------------------------------------------------------------------------
    def call_trigger(self, service: str) -> tuple[bool, str]:
        """Call a std_srvs/Trigger service; return (success, message)."""
        client = self._service_clients.get(service)
        if client is None:
            client = self._service_clients[service] = self.create_client(Trigger, service)
        self.wait_for(f'service {service}', client.service_is_ready)
        future = client.call_async(Trigger.Request())
        self.wait_for(f'answer of {service}', future.done)
        result = future.result()
        return bool(result.success), str(result.message)

    def set_parameter(self, node: str, name: str, value: float | str) -> tuple[bool, str]:
        """Set a double or string parameter of another node (like ``ros2 param set``);
        return (successful, reason)."""
        service = f'/{node}/set_parameters'
        client = self._service_clients.get(service)
        if client is None:
            client = self._service_clients[service] = self.create_client(SetParameters, service)
        self.wait_for(f'service {service}', client.service_is_ready)
        if isinstance(value, str):
            param = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        else:
            param = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
        future = client.call_async(
            SetParameters.Request(parameters=[ParameterMsg(name=name, value=param)]))
        self.wait_for(f'answer of {service}', future.done)
        result = future.result().results[0]
        return bool(result.successful), str(result.reason)

    def set_double(self, node: str, name: str, value: float) -> tuple[bool, str]:
        """Set a double parameter of another node."""
        return self.set_parameter(node, name, float(value))

    def set_string(self, node: str, name: str, value: str) -> tuple[bool, str]:
        """Set a string parameter of another node (e.g. gx1_imu's ``part``)."""
        return self.set_parameter(node, name, str(value))

    def engage(self, gear: str) -> None:
        """Engage ``gear`` and wait until the unit reports it engaged."""
        ok, message = self.call_trigger(f'/gear_select/engage_{gear}')
        if not ok:
            raise OperatorError(f'gear {gear} refused: {message}')
        self.wait_for(f'gear {gear} engaged',
                      lambda: self.gear == gear and not self.shifting)

    def release(self, timeout_lab_s: float, speed_factor: float) -> dict[str, str]:
        """Release the weight and wait for the run to complete; return the rig's account."""
        ok, message = self.call_trigger('/rs38_encoder/release')
        if not ok:
            raise OperatorError(f'release refused: {message}')
        run_id = int(message.split()[1].rstrip(':'))
        wall = timeout_lab_s / speed_factor + 30.0
        self.wait_for(f'run {run_id} to stop',
                      lambda: self.runs.get(run_id, {}).get('complete') == 'True', wall)
        return self.runs[run_id]

    def wait_estimate(self, run_index: int, wall_timeout_s: float = 30.0) -> dict[str, str]:
        """The gravitational estimator's latched result for its run ``run_index``, or {}."""
        try:
            self.wait_for(f'estimate of run {run_index}',
                          lambda: run_index in self.estimates, wall_timeout_s)
        except OperatorError:
            return {}
        return self.estimates[run_index]

    def recorder_count(self, topic: str) -> int:
        """Messages the recorder has received on ``topic`` so far."""
        ok, text = self.call_trigger('/recorder/received_counts')
        return int(json.loads(text).get(topic, 0)) if ok else 0

    def wait_recorded(self, node: str, timeout_s: float = 15.0, poll_s: float = 0.25) -> None:
        """Wait until the recorder has received every message the simulator ``node`` says it
        has published (its ``~/published_counts``). A quiescence wait alone is not enough for a
        fast burst: a reliable sample lost on the wire is resent only at the writer's next
        heartbeat (seconds later, while the counts look settled). Returns after ``timeout_s``
        anyway (the caller's loss check shows what is missing), or at once when ``node`` or
        the recorder does not answer."""
        try:
            ok, text = self.call_trigger(f'/{node}/published_counts')
        except InertiaLabError:         # the node is gone or does not answer
            return
        published = json.loads(text) if ok else {}
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                ok, text = self.call_trigger('/recorder/received_counts')
            except InertiaLabError:
                return
            received = json.loads(text) if ok else {}
            if all(int(received.get(t, 0)) >= int(n) for t, n in published.items()):
                return
            time.sleep(poll_s)

    def wait_writers_matched(self, nodes: Collection[str], timeout_s: float = 10.0) -> None:
        """Wait until the sample writers of each simulator among ``nodes`` (its
        ``~/matched_subscriptions``) have matched every subscription that ``nodes`` have on
        their topics (ROS node names; a ``#k`` suffix of a restarted process is dropped).

        DDS matches the two sides of a topic independently: a recorder may count the
        publisher (reader side) before the writer has matched the reader, and a reliable,
        volatile sample written meanwhile never reaches it. Subscriptions of other nodes (e.g.
        a killed process the graph still lists) are not waited for; after ``timeout_s`` (an
        incompatible subscriber never matches) this returns anyway."""
        from inertia_lab.topics import SIMULATORS
        own = {n.split('#')[0] for n in nodes}
        deadline = time.monotonic() + timeout_s
        for node in sorted(own & set(SIMULATORS)):
            while time.monotonic() < deadline:
                try:
                    ok, text = self.call_trigger(f'/{node}/matched_subscriptions')
                except InertiaLabError:
                    break
                matched = json.loads(text) if ok else {}
                if all(int(n) >= sum(i.node_name in own
                                     for i in self.get_subscriptions_info_by_topic(topic))
                       for topic, n in matched.items()):
                    break
                time.sleep(0.02)

    def unsubscribed(self, node: str, topics: list[str]) -> list[str]:
        """Topics among ``topics`` on which ``node`` has no visible subscription yet."""
        return [name for name in topics if not any(
            i.node_name == node for i in self.get_subscriptions_info_by_topic(name))]

    def unmatched(self, recorder: str, topics: dict[str, str]) -> list[str]:
        """Topics (name → publishing node) whose publisher or ``recorder`` subscription is not
        yet visible in the graph."""
        missing = []
        for name, publisher in topics.items():
            subs = self.get_subscriptions_info_by_topic(name)
            pubs = self.get_publishers_info_by_topic(name)
            if not any(i.node_name == recorder for i in subs) or \
                    not any(i.node_name == publisher for i in pubs):
                missing.append(name)
        return missing


@contextmanager
def operator_session(use_sim_time: bool, wall_timeout_s: float = 60.0) -> Iterator[LabOperator]:
    """rclpy initialised, a :class:`LabOperator` spinning in a background thread; all torn
    down on exit. The caller's thread blocks in ``wait_for``; callbacks run in the thread."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    # No rclpy signal handlers: they would shut the context down on SIGINT/SIGTERM, and the
    # caller's clean-up (hold lab time, wait for the recorder, stop the nodes) needs it.
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    operator = LabOperator(use_sim_time, wall_timeout_s)
    executor = SingleThreadedExecutor()
    executor.add_node(operator)
    try:
        with spin_in_thread(executor):
            yield operator
    finally:
        operator.destroy_node()
        rclpy.try_shutdown()
