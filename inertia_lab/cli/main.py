"""The ``inertia-lab`` command: campaign, and (as they land) analyze, report, bag, topic."""

from __future__ import annotations

import argparse
import sys

from inertia_lab.cli import analyze, bagtools, campaign, report, topictools, view
from inertia_lab.cli.signals import exit_code
from inertia_lab.errors import InertiaLabError
from inertia_lab.params.argtypes import LabArgumentParser
from inertia_lab.ros.env import apply_ros_defaults

__all__ = ['build_parser', 'main']


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = LabArgumentParser(
        prog='inertia-lab', description='Emulated tracked-vehicle inertia test lab (ROS 2).')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    run = sub.add_parser('campaign', help='run the emulated test campaign (the main job)')
    campaign.add_arguments(run)
    run.set_defaults(func=campaign.main_campaign)
    ana = sub.add_parser('analyze', help='run the estimators offline over a recorded bag')
    analyze.add_arguments(ana)
    ana.set_defaults(func=analyze.main_analyze)
    rep = sub.add_parser('report', help='write a markdown report with figures of a bag')
    report.add_arguments(rep)
    rep.set_defaults(func=report.main_report)
    bag = sub.add_parser('bag', help='bag tools: info, play, record, recover (as ros2 bag)')
    bagtools.add_arguments(bag)
    top = sub.add_parser('topic', help='topic tools: list, echo, hz, bw, info (as ros2 topic)')
    topictools.add_arguments(top)
    watch = sub.add_parser('view', help='serve the lab live to Foxglove (a WebSocket server)')
    view.add_arguments(watch)
    watch.set_defaults(func=view.main_view)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point: parse, run, and turn lab errors into one ``ERROR:`` line and exit 1."""
    apply_ros_defaults()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except InertiaLabError as err:
        print(f'ERROR: {err}', file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:      # SIGINT, or SIGTERM in a campaign (cli.signals)
        print('interrupted; the bag was closed', file=sys.stderr)
        return exit_code(err)


if __name__ == '__main__':
    raise SystemExit(main())
