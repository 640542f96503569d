"""Exposure: with the lab's defaults its DDS traffic stays on loopback.

Two lab processes talk -- ``lab_clock`` publishing ``/clock`` and ``inertia-lab topic hz
/clock`` subscribing -- started without ``ROS_AUTOMATIC_DISCOVERY_RANGE``, so that
:mod:`inertia_lab.ros.env` sets it. Meanwhile a packet socket (``AF_PACKET``, root only)
watches every interface: RTPS packets (UDP payload starting with ``RTPS``) to or from the
ports of the test's ``ROS_DOMAIN_ID`` (7400 + 250 × domain ... + 249, RTPS 9.6.1.1) must be
seen on ``lo`` (the capture works, the nodes talked) and never leaving on another interface.
The same run with the range widened to ``SUBNET`` must be seen leaving (Fast DDS then sends
its discovery multicast to 239.255.0.1): the check can fail.

What rmw_fastrtps does with LOCALHOST (Jazzy): no multicast locators, only localhost as
initial peer; its unicast sockets still bind to 0.0.0.0, so a check of bound addresses alone
would prove nothing -- hence the capture.
"""

from __future__ import annotations

import os
import signal
import socket
import struct
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_ETH_P_ALL = 0x0003
_PACKET_OUTGOING = 4
_IPV4, _IPV6, _UDP = 0x0800, 0x86DD, 17


def _interfaces_up() -> list[str]:
    up = []
    for _, name in socket.if_nameindex():
        state = Path(f'/sys/class/net/{name}/operstate')
        if name != 'lo' and state.is_file() and state.read_text().strip() in ('up', 'unknown'):
            up.append(name)
    return up


def _packet_socket() -> socket.socket:
    if os.geteuid() != 0:
        pytest.skip('capturing packets needs root (AF_PACKET); run the suite as root to check '
                    'that DDS stays on loopback')
    if not _interfaces_up():
        pytest.skip('no network interface but lo is up: nothing could leave this host')
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_DGRAM, socket.htons(_ETH_P_ALL))
    sock.settimeout(0.1)
    return sock


def _rtps_ports(packet: bytes, proto: int) -> tuple[str, int, int] | None:
    """(destination address, source port, destination port) of an RTPS-over-UDP packet."""
    if proto == _IPV4 and len(packet) >= 20 and packet[9] == _UDP:
        header, dst = (packet[0] & 0x0F) * 4, socket.inet_ntop(socket.AF_INET, packet[16:20])
    elif proto == _IPV6 and len(packet) >= 40 and packet[6] == _UDP:
        header, dst = 40, socket.inet_ntop(socket.AF_INET6, packet[24:40])
    else:
        return None
    udp = packet[header:]
    if len(udp) < 12 or udp[8:12] != b'RTPS':
        return None
    sport, dport = struct.unpack('!HH', udp[:4])
    return dst, sport, dport


def capture_lab_traffic(range_: str | None, seconds: float = 12.0
                        ) -> tuple[Counter[tuple[str, str, int]], str]:
    """Run lab_clock and ``topic hz /clock`` with ``ROS_AUTOMATIC_DISCOVERY_RANGE=range_``
    (None: unset, the lab's default applies) and count their RTPS packets per (interface,
    destination, port) (only outgoing ones off ``lo``); return the counts and hz's output."""
    sock = _packet_socket()
    domain = int(os.environ['ROS_DOMAIN_ID'])
    lo_port, hi_port = 7400 + 250 * domain, 7400 + 250 * domain + 249
    env = {k: v for k, v in os.environ.items()
           if k not in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_LOCALHOST_ONLY',
                        'ROS_STATIC_PEERS')}
    if range_ is not None:
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = range_
    clock = subprocess.Popen([sys.executable, '-m', 'inertia_lab.nodes.lab_clock'], cwd=ROOT,
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True, start_new_session=True)
    hz = subprocess.Popen([sys.executable, '-m', 'inertia_lab.cli.main', 'topic', 'hz', '/clock',
                           '--count', '200', '--duration', str(seconds - 2)], cwd=ROOT, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          start_new_session=True)
    counts: Counter[tuple[str, str, int]] = Counter()
    deadline = time.monotonic() + seconds
    try:
        while time.monotonic() < deadline and hz.poll() is None:
            try:
                packet, (ifname, proto, pkttype, *_) = sock.recvfrom(65535)
            except socket.timeout:
                continue
            found = _rtps_ports(packet, proto)
            if found is None or not (lo_port <= found[1] <= hi_port
                                     or lo_port <= found[2] <= hi_port):
                continue
            if ifname == 'lo' or pkttype == _PACKET_OUTGOING:
                counts[(ifname, found[0], found[2])] += 1
    finally:
        sock.close()
        for proc in (hz, clock):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        out = hz.communicate(timeout=20)[0]
        clock.communicate(timeout=20)
    return counts, out


def _off_loopback(counts: Counter[tuple[str, str, int]]) -> dict[tuple[str, str, int], int]:
    return {key: n for key, n in counts.items() if key[0] != 'lo'}


def test_with_the_defaults_no_dds_packet_leaves_the_loopback_interface() -> None:
    counts, out = capture_lab_traffic(None)
    assert 'average rate' in out, f'the nodes did not talk: {out}'
    on_lo = sum(n for key, n in counts.items() if key[0] == 'lo')
    assert on_lo > 0, f'no RTPS packet of the domain seen on lo: the capture is blind ({out})'
    assert not _off_loopback(counts), \
        f'DDS packets left the loopback interface: {_off_loopback(counts)}'


def test_a_widened_range_is_kept_and_its_discovery_is_seen_leaving() -> None:
    """The negative control: the same capture catches DDS traffic off loopback when there is
    some (and inertia_lab.ros.env leaves the user's SUBNET alone)."""
    counts, out = capture_lab_traffic('SUBNET')
    assert 'average rate' in out, f'the nodes did not talk: {out}'
    leaving = _off_loopback(counts)
    assert leaving, f'with SUBNET no RTPS packet was seen leaving: {dict(counts)}'
    assert any(dst.startswith('239.255.') for _, dst, _ in leaving), leaving
