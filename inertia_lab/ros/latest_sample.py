"""The newest sample of a fast stream, taken on demand: nothing runs per sample.

A node that needs only the latest value of a stream of thousands of messages per wall second
(``gear_select``'s interlock reads the sprocket speed when a gear is commanded) should not take
every one. :class:`LatestSample` puts the subscription (``LATEST_ONLY``: best effort, depth 1)
on a second node that no executor spins, so DDS keeps only the newest message, and
:meth:`LatestSample.take` takes it (``take_message``, as ``rclpy.wait_for_message`` does).
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node

from inertia_lab.ros.qos import LATEST_ONLY

__all__ = ['LatestSample']


class LatestSample:
    """The newest message of ``topic`` (type ``msg_type``) for ``node``, taken on demand.

    The topic name is resolved by ``node``, so that a remapping given to it still applies;
    the reader node (``<node>_<suffix>``) ignores the process-wide arguments (no second node
    named by ``__node:=``, no /clock subscription of its own).
    """

    def __init__(self, node: Node, msg_type: type, topic: str, suffix: str) -> None:
        self._reader = Node(f'{node.get_name()}_{suffix}', namespace=node.get_namespace(),
                            context=node.context, use_global_arguments=False,
                            enable_rosout=False, start_parameter_services=False)
        self._sub = self._reader.create_subscription(
            msg_type, node.resolve_topic_name(topic), lambda _msg: None, LATEST_ONLY)

    def take(self) -> Any:
        """The newest message not taken yet, or None (rclpy messages carry no type hints)."""
        taken = self._sub.handle.take_message(self._sub.msg_type, self._sub.raw)
        return None if taken is None else taken[0]

    def destroy(self) -> None:
        """Destroy the reader node."""
        self._reader.destroy_node()
