"""The topics ``bag play`` publishes: each with its output name and a QoS for what the bag's
publishers offered, and the waits around a playback. rclpy is imported inside the functions:
``inertia_lab.nodes.player`` (and so ``inertia-lab bag``) loads without ROS."""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from inertia_lab.ros.introspect import qos_from_bag

__all__ = ['STREAM_DEPTH', 'PlayTopic', 'offered_profile', 'select_topics', 'wait_acked',
           'wait_for_subscribers']

#: Depth of the publishers of volatile topics.
STREAM_DEPTH = 1000


@dataclass
class PlayTopic:
    """A topic of the bag to play (its publisher once playback starts)."""

    name: str          # in the bag
    out: str           # published as
    msgtype: str
    qos: Any
    latched: bool
    publisher: Any = None
    sent: int = 0


def offered_profile(offered: tuple[Any, ...]) -> Any:
    """One rclpy profile for a topic's offered QoS (several publishers: the weakest)."""
    if not offered:
        # rclpy here, not at the top: nodes.player is imported without ROS
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    # rclpy here, not at the top: nodes.player is imported without ROS
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    profiles = [qos_from_bag(q) for q in offered]
    best = profiles[0]
    if any(p.reliability == ReliabilityPolicy.BEST_EFFORT for p in profiles):
        best.reliability = ReliabilityPolicy.BEST_EFFORT
    if any(p.durability == DurabilityPolicy.VOLATILE for p in profiles):
        best.durability = DurabilityPolicy.VOLATILE
    if best.durability == DurabilityPolicy.TRANSIENT_LOCAL:
        best.depth = max(p.depth for p in profiles)
    else:
        best.depth = STREAM_DEPTH
    return best


def select_topics(info: Any, names: Iterable[str], remaps: dict[str, str]
                  ) -> dict[str, PlayTopic]:
    """The topics ``names`` of the bag (its ``info``) to play, with their output names (after
    ``remaps``) and QoS."""
    # rclpy here, not at the top: nodes.player is imported without ROS
    from rclpy.qos import DurabilityPolicy
    chosen: dict[str, PlayTopic] = {}
    for name in names:
        topic = info.topics[name]
        qos = offered_profile(topic.offered_qos)
        chosen[name] = PlayTopic(name, remaps.get(name, name), topic.type, qos,
                                 qos.durability == DurabilityPolicy.TRANSIENT_LOCAL)
    return chosen


def wait_for_subscribers(topics: dict[str, PlayTopic], timeout: float, clock: Any) -> None:
    """Wait until every topic has a subscriber (at most ``timeout`` s of wall time, and while
    ``clock``, the playback's :class:`~inertia_lab.bag.play_clock.PlayClock`, runs)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not clock.stopped:
        if all(t.publisher.get_subscription_count() > 0 for t in topics.values()):
            return
        time.sleep(0.02)


def wait_acked(topics: dict[str, PlayTopic]) -> None:
    """Let reliable subscribers get the last messages before the publishers go."""
    # rclpy here, not at the top: nodes.player is imported without ROS
    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy
    deadline = time.monotonic() + 5.0
    for topic in topics.values():
        if topic.qos.reliability != ReliabilityPolicy.RELIABLE or not topic.sent:
            continue
        left = deadline - time.monotonic()
        if left <= 0:
            return
        try:
            topic.publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # noqa: BLE001 - not supported by the rmw: best effort
            return
