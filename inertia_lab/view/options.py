"""The view's command-line options, shared by ``inertia-lab view``, ``campaign --view``,
``bag play --view`` and the ``view`` node (pure: argparse only)."""

from __future__ import annotations

import argparse

from inertia_lab.view.bridge import DEFAULT_HOST, DEFAULT_PORT

__all__ = ['add_arguments', 'check_port', 'node_arguments']


def check_port(text: str) -> int:
    """``--view-port`` / ``--port``: an integer in [0, 65535] (0: any free port)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be an integer in [0, 65535], got {text!r}') \
            from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f'must be an integer in [0, 65535], got {text!r}')
    return value


def add_arguments(parser: argparse.ArgumentParser, prefix: str = '') -> None:
    """``--host`` and ``--port`` (with ``prefix``, e.g. ``view-``: ``--view-host``)."""
    parser.add_argument(f'--{prefix}host', default=DEFAULT_HOST,
                        help=f'address the view binds (default {DEFAULT_HOST}: this machine '
                             'only; 0.0.0.0 serves every lab topic to the network)')
    parser.add_argument(f'--{prefix}port', type=check_port, default=DEFAULT_PORT,
                        help=f'TCP port of the view (default {DEFAULT_PORT}; 0: any free one)')


def node_arguments(host: str, port: int) -> list[str]:
    """The ``view`` node's own arguments for ``host`` and ``port``."""
    return ['--host', host, '--port', str(port)]
