"""Named QoS profiles of the lab (no bare depths)."""

from __future__ import annotations

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

__all__ = ['CLOCK', 'LATCHED', 'LATCHED_EVERY_CHANGE', 'LATEST_ONLY', 'PROFILES', 'SENSOR_STREAM',
           'STATUS', 'describe']

#: Instrument streams (encoder, IMU, pressure): reliable so that recording is lossless, with a
#: deep queue for the bursts of a faster-than-real-time session.
SENSOR_STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50000,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)

#: States and results a late subscriber must still get: reliable + transient-local.
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: A subscriber to a latched topic that must see every change, not only the newest (a
#: watcher that logs gear changes or runs while its executor may lag behind): compatible with
#: LATCHED publishers, with a queue deep enough for a burst of changes.
LATCHED_EVERY_CHANGE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                                  reliability=ReliabilityPolicy.RELIABLE,
                                  durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: Status streams (results per run, command results): reliable, volatile, moderate depth.
STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

#: An interlock that needs only the latest sample (gear_select watching the sprocket speed):
#: best effort, depth 1, so it never holds back or loads the stream it watches.
LATEST_ONLY = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)

#: /clock as rosgraph publishes it (reliable, volatile, shallow).
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)

#: Profiles by the names ``inertia_lab.topics`` uses.
PROFILES: dict[str, QoSProfile] = {'sensor': SENSOR_STREAM, 'latched': LATCHED,
                                   'status': STATUS, 'clock': CLOCK}


def describe(profile: QoSProfile) -> str:
    """One-line description, e.g. 'reliable, transient local, keep last 1'."""
    reliability = profile.reliability.name.lower().replace('_', ' ')
    durability = profile.durability.name.lower().replace('_', ' ')
    history = f'keep last {profile.depth}' if profile.history == HistoryPolicy.KEEP_LAST \
        else 'keep all'
    return f'{reliability}, {durability}, {history}'
