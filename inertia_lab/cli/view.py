"""``inertia-lab view``: the lab live in Foxglove (:mod:`inertia_lab.nodes.view`)."""

from __future__ import annotations

import argparse
import sys

from inertia_lab.view import options

__all__ = ['add_arguments', 'main_view']


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``inertia-lab view``."""
    options.add_arguments(parser)
    parser.add_argument('--use-sim-time', action='store_true',
                        help='log each message at lab time (/clock), as the campaign runs it')


def main_view(args: argparse.Namespace) -> int:
    """Serve the lab until Ctrl-C."""
    # here, not at the top: the node loads rclpy, which building the parser must not
    from inertia_lab.nodes.view import serve
    ros = ['--ros-args', '-p', 'use_sim_time:=true'] if args.use_sim_time else []
    return serve(args.host, args.port, [sys.argv[0], *ros])
