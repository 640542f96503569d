#!/usr/bin/env python3
"""Load benchmark: raise the encoder's and the IMU's rates until something gives.

Per stream and rate, these run as processes on lab time at speed 1 (``lab_clock``, held until
every subscription is visible): the simulator (``rs38_encoder`` with ``sample_rate_hz:=R``, or
``gx1_imu`` with ``sample_rate_hz:=R``), its estimator (``gravitational_estimator`` /
``pendulum_estimator``) and the ``recorder`` (that topic only); with ``--slow-subscriber`` also
a subscriber in this process whose callback sleeps ``--slow-ms`` per message (reliable,
depth 10: it must lose on its own side, not slow the simulator down). After ``--seconds`` of
lab time the clock is held, the simulator stopped (it prints what it published), the clock run
again until the estimator's ``/diagnostics`` counter and the recorder's received count stop
growing. Printed per rate: expected (R x lab seconds), published, received by the recorder and
by the estimator, and the slow subscriber's count; then, per stream, the highest rate with
nothing lost and, at the first rate that loses, who lost it.

ROS_DOMAIN_ID 97 (``--domain``), localhost discovery. Figures go to stdout.

Usage: python scripts/bench_load.py [--encoder-rates 1000,2000,4000,8000]
       [--imu-rates 100,200,500,1000] [--seconds 8] [--slow-subscriber] [--only encoder|imu]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PARAMS = ROOT / 'config' / 'lab.yaml'


@dataclass(frozen=True)
class Stream:
    """One instrument stream under load."""

    name: str
    simulator: str
    estimator: str
    topic: str
    counter: str          # key of the estimator's /diagnostics status counting messages


STREAMS = {
    'encoder': Stream('encoder', 'rs38_encoder', 'gravitational_estimator',
                      '/drive_wheel/joint_states', 'messages'),
    'imu': Stream('imu', 'gx1_imu', 'pendulum_estimator', '/pendulum/imu/data',
                  'imu_messages'),
}


@dataclass
class Step:
    """What one rate gave."""

    rate_hz: float
    expected: int
    published: int
    recorded: int
    estimated: int
    slow: int | None

    @property
    def lost(self) -> list[str]:
        """Who received fewer than were published (and a simulator short of the schedule)."""
        out = []
        if self.published < self.expected * 0.995:
            out.append(f'simulator published {self.published} of {self.expected} due')
        if self.recorded < self.published:
            out.append(f'recorder lost {self.published - self.recorded}')
        if self.estimated < self.published:
            out.append(f'estimator lost {self.published - self.estimated}')
        return out


def run_step(stream: Stream, rate_hz: float, seconds: float, slow_ms: float | None,
             work: Path) -> Step:
    """One rate of one stream (see the module docstring)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from inertia_lab.cli.launch import ProcessGroup
    from inertia_lab.cli.operator import operator_session
    from inertia_lab.cli.summary import published_counts
    from inertia_lab.ros.qos import STATUS
    from sensor_msgs.msg import Imu, JointState

    log_dir = work / f'{stream.name}_{rate_hz:g}_logs'
    bag = work / f'{stream.name}_{rate_hz:g}_bag'
    params = ['--ros-args', '--params-file', str(PARAMS), '-p', 'use_sim_time:=true']
    group = ProcessGroup(log_dir, os.environ)
    counter: list[int] = []
    slow: list[int] = [0]
    lock = threading.Lock()

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == stream.estimator:
                values = {kv.key: kv.value for kv in st.values}
                if stream.counter in values:
                    with lock:
                        counter.append(int(values[stream.counter]))

    def last() -> tuple[int | None, int]:
        with lock:
            return (counter[-1] if counter else None), slow[0]

    try:
        group.start('recorder', 'inertia_lab.nodes.recorder',
                    ['-o', str(bag), '--topics', stream.topic, '--ros-args', '-p',
                     'use_sim_time:=true'])
        group.start('lab_clock', 'inertia_lab.nodes.lab_clock',
                    ['--ros-args', '--params-file', str(PARAMS), '-p', 'speed_factor:=1.0',
                     '-p', 'start_paused:=true'])
        group.start(stream.simulator, f'inertia_lab.nodes.{stream.simulator}',
                    [*params, '-p', f'sample_rate_hz:={rate_hz!r}'])
        group.start(stream.estimator, f'inertia_lab.nodes.{stream.estimator}', params)
        with operator_session(use_sim_time=True, wall_timeout_s=60.0) as op:
            op.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, STATUS)
            if slow_ms is not None:
                def on_slow(_data: bytes) -> None:
                    time.sleep(slow_ms / 1000.0)
                    with lock:
                        slow[0] += 1
                msg_class = JointState if stream.name == 'encoder' else Imu
                op.create_subscription(msg_class, stream.topic,
                                       on_slow, QoSProfile(
                                           depth=10, reliability=ReliabilityPolicy.RELIABLE),
                                       raw=True)
            op.wait_for('the estimator and the recorder to subscribe', lambda: not (
                op.unsubscribed(stream.estimator, [stream.topic])
                or op.unmatched('recorder', {stream.topic: stream.simulator})))
            time.sleep(1.0)                   # graph visible; let the endpoints match
            ok, why = op.call_trigger('/lab_clock/start')
            if not ok:
                raise RuntimeError(f'lab_clock did not start: {why}')
            t0 = op.now_s()
            while op.now_s() - t0 < seconds:
                time.sleep(0.05)
            op.call_trigger('/lab_clock/pause')
            lab_s = op.now_s() - t0
            time.sleep(2.0)
            group.stop(stream.simulator)
            op.call_trigger('/lab_clock/start')
            deadline = time.monotonic() + 60.0
            stable_since, value = time.monotonic(), (last(), op.recorder_count(stream.topic))
            while time.monotonic() < deadline and time.monotonic() - stable_since < 3.0:
                time.sleep(0.3)
                now = (last(), op.recorder_count(stream.topic))
                if now != value:
                    stable_since, value = time.monotonic(), now
            (estimated, slow_count), recorded = value
            failed = [p.name for p in group.failed()]
            if failed:
                raise RuntimeError(f'node(s) died: {failed}')
    finally:
        group.stop_all(['recorder', stream.simulator, stream.estimator, 'lab_clock'])
    published = published_counts(log_dir).get(stream.topic, 0)
    return Step(rate_hz, round(rate_hz * lab_s), published, recorded, estimated or 0,
                slow_count if slow_ms is not None else None)


def bench(stream: Stream, rates: list[float], args: argparse.Namespace) -> None:
    """All rates of one stream, and the verdict."""
    print(f'{stream.name}: {stream.simulator} -> {stream.topic} -> {stream.estimator} + '
          f'recorder{" + slow subscriber" if args.slow_subscriber else ""}, '
          f'{args.seconds:g} lab s per rate at speed 1')
    print(f'{"rate Hz":>8} {"expected":>9} {"published":>10} {"recorder":>9} '
          f'{"estimator":>10} {"slow sub":>9}  lost')
    best, first_loss = 0.0, None
    with tempfile.TemporaryDirectory(prefix='bench_load_') as tmp:
        for rate in rates:
            step = run_step(stream, rate, args.seconds,
                            args.slow_ms if args.slow_subscriber else None, Path(tmp))
            lost = step.lost
            slow = '' if step.slow is None else str(step.slow)
            print(f'{rate:>8.0f} {step.expected:>9} {step.published:>10} {step.recorded:>9} '
                  f'{step.estimated:>10} {slow:>9}  {"; ".join(lost) or "none"}', flush=True)
            if lost and first_loss is None:
                first_loss = (rate, lost)
            if not lost and first_loss is None:
                best = rate
    verdict = (f'first loss at {first_loss[0]:.0f} Hz: {"; ".join(first_loss[1])}'
               if first_loss else 'nothing lost at any rate tried')
    print(f'{stream.name}: highest rate with nothing lost {best:.0f} Hz; {verdict}\n')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--encoder-rates', default='1000,2000,4000,8000')
    parser.add_argument('--imu-rates', default='100,200,500,1000')
    parser.add_argument('--seconds', type=float, default=8.0, help='lab seconds per rate')
    parser.add_argument('--slow-subscriber', action='store_true')
    parser.add_argument('--slow-ms', type=float, default=5.0)
    parser.add_argument('--domain', default='97')
    parser.add_argument('--only', choices=tuple(STREAMS), default=None)
    args = parser.parse_args()
    os.environ['ROS_DOMAIN_ID'] = args.domain
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    for name, stream in STREAMS.items():
        if args.only in (None, name):
            rates = [float(r) for r in getattr(args, f'{name}_rates').split(',')]
            bench(stream, rates, args)
    return 0


if __name__ == '__main__':
    sys.exit(main())
