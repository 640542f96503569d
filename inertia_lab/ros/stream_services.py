"""The two services a simulator offers about its sample streams, for a launcher.

``~/published_counts`` (std_srvs/Trigger): JSON map topic → messages published so far; the
campaign stops the node only once the recorder has received that many on each topic.

``~/matched_subscriptions`` (std_srvs/Trigger): JSON map topic → subscriptions the topic's
*writer* has matched. DDS matches the two sides of a topic independently: a recorder may
already count the publisher (its reader side) while the writer has not yet matched the
reader, and a reliable, volatile sample written in that window never reaches it (the first
half second of the starting run was lost so once). The campaign starts lab time only when
every writer has matched every subscription the graph shows on its topic.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from std_srvs.srv import Trigger

__all__ = ['add_stream_services']


def add_stream_services(node: Any, published: Mapping[str, int],
                        publishers: Mapping[str, Any]) -> None:
    """Create ``~/published_counts`` (from the live mapping ``published``, topic → count) and
    ``~/matched_subscriptions`` (from ``publishers``, topic → rclpy Publisher) on ``node``."""

    def counts(_req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        res.success, res.message = True, json.dumps(dict(published))
        return res

    def matched(_req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        res.success = True
        res.message = json.dumps({t: p.get_subscription_count() for t, p in publishers.items()})
        return res

    node.create_service(Trigger, '~/published_counts', counts)
    node.create_service(Trigger, '~/matched_subscriptions', matched)
