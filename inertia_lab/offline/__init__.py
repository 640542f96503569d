"""Offline analysis of a recorded bag: the estimators' sessions fed from the bag.

``inertia-lab analyze``, the campaign's summary and ``inertia-lab report`` all read a bag
through this room, and feed the same sessions the live estimator nodes feed. It imports no
rclpy; ``cli`` and ``report`` sit above it.
"""
