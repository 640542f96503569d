"""The live view: the lab's topics on a Foxglove WebSocket server (pure: no rclpy).

:mod:`~inertia_lab.view.typed` turns an estimate's key/value text into typed JSON;
:mod:`~inertia_lab.view.bridge` serves raw CDR channels and the typed ones. The node that feeds
them from the graph is :mod:`inertia_lab.nodes.view`.
"""
