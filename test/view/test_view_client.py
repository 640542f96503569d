"""``view`` seen by a real Foxglove WebSocket client (the ``websockets`` package speaking
Foxglove's protocol, subprotocol ``foxglove.sdk.v1``; not the server's own code): during one
drop, the raw CDR of ``/estimates/gravitational/run`` it receives, decoded with ``rosbags``
(not the lab's decoder), equals what the estimator published, and the typed channel carries
the same numbers as JSON numbers."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import Bool, String
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from inertia_lab.cli.launch import ProcessGroup
from inertia_lab.cli.operator import LabOperator, operator_session
from inertia_lab.ros.qos import LATCHED

ROOT = Path(__file__).resolve().parents[2]
ROS = ['--ros-args', '--params-file', str(ROOT / 'config' / 'lab.yaml'),
       '-p', 'use_sim_time:=true']
RUN = '/estimates/gravitational/run'
TYPED_RUN = '/typed' + RUN
STORE = get_typestore(Stores.ROS2_JAZZY)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return int(s.getsockname()[1])


class FoxgloveClient:
    """A minimal client of the Foxglove WebSocket protocol: it takes the advertised channels,
    subscribes to the ones asked for and keeps every message (topic → list of payloads)."""

    def __init__(self, url: str) -> None:
        self.ws = connect(url, subprotocols=['foxglove.sdk.v1'], open_timeout=10)
        self.channels: dict[str, dict] = {}
        self.got: dict[str, list[bytes]] = {}
        self._subs: dict[int, str] = {}
        self._cv = threading.Condition()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            for frame in self.ws:
                with self._cv:
                    if isinstance(frame, str):
                        msg = json.loads(frame)
                        if msg.get('op') == 'advertise':
                            for ch in msg['channels']:
                                self.channels[ch['topic']] = ch
                    elif frame[0] == 1:               # message data
                        sub_id, = struct.unpack_from('<I', frame, 1)
                        self.got.setdefault(self._subs[sub_id], []).append(bytes(frame[13:]))
                    self._cv.notify_all()
        except ConnectionClosed:
            pass

    def wait(self, what: str, predicate, timeout_s: float = 60.0) -> None:
        with self._cv:
            assert self._cv.wait_for(predicate, timeout_s), f'client: no {what}'

    def subscribe(self, *topics: str) -> None:
        self.wait(f'advertisement of {topics}', lambda: all(t in self.channels for t in topics))
        subs = []
        with self._cv:
            for topic in topics:
                sub_id = len(self._subs) + 1
                self._subs[sub_id] = topic
                subs.append({'id': sub_id, 'channelId': self.channels[topic]['id']})
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))

    def close(self) -> None:
        self.ws.close()
        self._thread.join(5)


@pytest.fixture()
def lab(tmp_path: Path) -> Iterator[tuple[ProcessGroup, LabOperator, FoxgloveClient]]:
    port = _free_port()
    group = ProcessGroup(tmp_path / 'logs', dict(os.environ))
    group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                ['--ros-args', '-p', 'speed_factor:=20.0'])
    group.start('view', 'inertia_lab.nodes.view', ['--port', str(port), *ROS])
    group.start('rs38_encoder', 'inertia_lab.nodes.rs38_encoder', ROS)
    group.start('gravitational_estimator', 'inertia_lab.nodes.gravitational_estimator', ROS)
    client = None
    try:
        with operator_session(use_sim_time=True, wall_timeout_s=60.0) as operator:
            operator.hold_lab_time()
            operator.begin_lab_time()
            served = re.compile(r'^view: serving the lab on ws://[\d.]+:\d+$', re.M)
            operator.wait_for('the view to serve', lambda: served.search(
                (tmp_path / 'logs' / 'view.log').read_text(errors='replace')) is not None)
            client = FoxgloveClient(f'ws://127.0.0.1:{port}')
            yield group, operator, client
    finally:
        if client is not None:
            client.close()
        group.stop_all()


def test_a_client_gets_the_run_estimate_as_published_in_cdr_and_as_typed_json(lab) -> None:
    group, operator, client = lab
    client.subscribe(RUN, TYPED_RUN)
    assert client.channels[RUN]['encoding'] == 'cdr'
    assert client.channels[RUN]['schemaEncoding'] == 'ros2msg'
    assert client.channels[RUN]['schemaName'] == 'diagnostic_msgs/msg/DiagnosticStatus'
    assert client.channels[TYPED_RUN]['encoding'] == 'json'
    operator.create_publisher(String, '/transmission/gear', LATCHED).publish(String(data='IV'))
    operator.create_publisher(Bool, '/transmission/shift_in_progress', LATCHED).publish(
        Bool(data=False))
    operator.wait_for('the rig to see the gear',
                      lambda: operator.diagnostic('rs38_encoder', 'gear') == 'IV')
    changed, reason = operator.set_double('rs38_encoder', 'drop_mass_kg', 600.0)
    assert changed, reason
    operator.wait_for('the estimator to see gear and mass', lambda: (
        operator.diagnostic('gravitational_estimator', 'gear') == 'IV'
        and operator.diagnostic('gravitational_estimator', 'mass_kg') == '600.0'))
    # the estimator must see the sprocket at rest before the release, as in a campaign
    # (``settle_before_release_s``); else it rightly calls the run one it never saw start
    operator.sleep_lab(1.0)
    operator.wait_lab('the estimator to see the sprocket at rest', lambda: operator.diagnostic(
        'gravitational_estimator', 'phase') == 'rest', lab_timeout_s=30.0)
    operator.release(timeout_lab_s=120.0)
    published = operator.wait_estimate(1, lab_timeout_s=60.0)
    assert published.get("i_echiv_kg_m2"), "\n".join(f"{k}={v}" for k, v in published.items() if v)

    def decoded() -> list[dict[str, str]]:
        msgs = [STORE.deserialize_cdr(p, 'diagnostic_msgs/msg/DiagnosticStatus')
                for p in client.got.get(RUN, [])]
        return [{kv.key: kv.value for kv in m.values} for m in msgs]
    client.wait('the run estimate', lambda: any(
        d.get('run_index') == '1' and d.get('i_echiv_kg_m2') for d in decoded()))
    got = [d for d in decoded() if d.get('run_index') == '1' and d.get('i_echiv_kg_m2')][-1]
    assert got == published
    print(f"client: {sorted(client.channels)[:6]}... ({len(client.channels)} channels); "
          f"run 1 I_echiv {got['i_echiv_kg_m2']} kg·m², valid {got['valid']}")

    client.wait('the typed run estimate', lambda: any(
        json.loads(p).get('run_index') == 1 for p in client.got.get(TYPED_RUN, [])))
    typed = [json.loads(p) for p in client.got[TYPED_RUN]]
    typed = [t for t in typed if t.get('run_index') == 1 and t.get('i_echiv_kg_m2') is not None]
    assert typed, client.got[TYPED_RUN]
    t = typed[-1]
    assert t['i_echiv_kg_m2'] == float(published['i_echiv_kg_m2'])
    assert isinstance(t['i_echiv_kg_m2'], float) and t['valid'] is (published['valid'] == 'true')
    assert t['gear'] == 'IV' and t['mass_kg'] == 600.0
    assert not group.failed()


def _estimate_bag(path: Path) -> dict[str, str]:
    """A bag written by rosbags alone: 20 run estimates, 50 ms apart."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    values = {'run_index': '1', 'gear': 'IV', 'mass_kg': '600.0', 'valid': 'true',
              'i_echiv_kg_m2': '836.4328799511458', 'reason': ''}
    KeyValue = STORE.types['diagnostic_msgs/msg/KeyValue']
    Status = STORE.types['diagnostic_msgs/msg/DiagnosticStatus']
    msg = Status(level=0, name='run', message='', hardware_id='',
                 values=[KeyValue(key=k, value=v) for k, v in values.items()])
    raw = bytes(STORE.serialize_cdr(msg, 'diagnostic_msgs/msg/DiagnosticStatus'))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(RUN, 'diagnostic_msgs/msg/DiagnosticStatus', typestore=STORE)
        for i in range(20):
            writer.write(conn, 1_700_000_000_000_000_000 + i * 50_000_000, raw)
    return values


def test_bag_play_view_serves_the_bag_to_a_client(tmp_path: Path) -> None:
    values = _estimate_bag(tmp_path / 'bag')
    port = _free_port()
    play = subprocess.Popen(
        [sys.executable, '-m', 'inertia_lab.cli.main', 'bag', 'play', str(tmp_path / 'bag'),
         '--view', '--view-port', str(port), '--clock', '--loop'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    client = None
    try:
        while client is None:                 # until the view listens (or the player exits)
            assert play.poll() is None, play.communicate()[0][-2000:]
            try:
                client = FoxgloveClient(f'ws://127.0.0.1:{port}')
            except OSError:
                threading.Event().wait(0.1)
        client.subscribe(RUN, TYPED_RUN)      # the bag loops: its messages keep coming
        try:
            client.wait('a played estimate',
                        lambda: RUN in client.got and TYPED_RUN in client.got)
        except AssertionError:
            os.killpg(play.pid, signal.SIGINT)
            raise AssertionError(f'no played estimate; channels {sorted(client.channels)}; '
                                 f'got {sorted(client.got)}; player and view said:\n'
                                 + play.communicate(timeout=30)[0][-3000:]) from None
        msg = STORE.deserialize_cdr(client.got[RUN][0], 'diagnostic_msgs/msg/DiagnosticStatus')
        assert {kv.key: kv.value for kv in msg.values} == values
        typed = json.loads(client.got[TYPED_RUN][0])
        assert typed['i_echiv_kg_m2'] == 836.4328799511458 and typed['valid'] is True
        assert typed['reason'] is None and typed['run_index'] == 1
    finally:
        if client is not None:
            client.close()
        if play.poll() is None:
            os.killpg(play.pid, signal.SIGINT)
        out = play.communicate(timeout=30)[0] if play.stdout and not play.stdout.closed else ''
    assert 'view: served' in out, out[-2000:]
